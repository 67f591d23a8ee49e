"""Derivation steps. Each step module has ``NAME`` and ``files() -> {path: text}``.

Paths are relative to ``generated/``. Steps are listed in :data:`STEPS` in the order they run.
"""

from derive.steps import fk, ik, workspace

STEPS = (fk, ik, workspace)
