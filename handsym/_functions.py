"""Load the generated CasADi functions (built once per process, then cached).

The runtime never calls SymPy: the generated modules build CasADi expression graphs directly.
"""

from __future__ import annotations

import importlib
from functools import cache

import casadi as ca


@cache
def _index() -> dict[str, object]:
    """Function name -> the generated module that builds it."""
    try:
        gen = importlib.import_module("handsym._generated")
    except ModuleNotFoundError as exc:  # e.g. running from a checkout that was never installed
        raise ModuleNotFoundError(
            "handsym's generated functions (handsym._generated) are not installed: install the "
            "package (`pip install -e .` in the repository) or run `python -m derive`") from exc
    index = {}
    for mod_name in gen.MODULES:
        mod = importlib.import_module(f"handsym._generated.{mod_name}")
        for name in mod.FUNCTIONS:
            index[name] = mod
    return index


def available() -> tuple[str, ...]:
    """Names of every generated function."""
    return tuple(sorted(_index()))


@cache
def function(name: str) -> ca.Function:
    """The generated CasADi function ``name`` (e.g. ``"index_jacobian"``)."""
    index = _index()
    if name not in index:
        raise KeyError(f"no generated function {name!r}; run `python -m derive`? "
                       f"available: {', '.join(sorted(index))}")
    return getattr(index[name], f"build_{name}")()
