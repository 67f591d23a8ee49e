"""handsym's own exceptions: one base, :class:`HandsymError`, under every error handsym raises
on purpose.

Each class also subclasses the built-in type that code raised before it existed (``ValueError``
for bad input, ``RuntimeError`` for a computation that cannot be done, ``OSError`` for files), so
``except ValueError`` keeps working. Catch :class:`HandsymError` to catch "handsym refused this",
as the command line does (one line on stderr, exit 2, no traceback).

This module imports nothing: every layer (``derive/``, the runtime, the CLI) may use it.

Errors defined elsewhere, re-based on :class:`HandsymError`:

* ``handsym.grasp.ObjectFileError`` (``ValueError``): a malformed object file;
* ``handsym.grasp.GraspError`` (``ValueError``): a grasp that cannot be made as asked;
* ``handsym.backend.CompileError`` (``RuntimeError``): the compiled backend cannot be had.
"""

from __future__ import annotations

__all__ = ["HandsymError", "InputError", "ModelError", "OutputPathError", "SolverError",
           "TranslationError"]


class HandsymError(Exception):
    """Base of every exception handsym raises on purpose."""


class InputError(HandsymError, ValueError):
    """Bad input: a wrong shape, a NaN, a negative length, an unknown name. The message names
    the parameter and what was expected."""


class ModelError(InputError):
    """A :class:`handsym.model.HandModel` that is not a valid hand (shapes, non-finite
    numbers, a lower limit not below the upper one), or a result derived for another model."""


class OutputPathError(InputError):
    """A file that cannot be written where it was asked (a folder, a missing parent folder, no
    permission, an unknown format). The message names the exact path."""


class SolverError(HandsymError, RuntimeError):
    """A numerical step that could not be carried out (e.g. a singular system): raised instead
    of returning NaN that a caller could read as "no solution"."""


class TranslationError(HandsymError, ValueError):
    """The code printer met an expression it cannot translate faithfully (``derive``)."""
