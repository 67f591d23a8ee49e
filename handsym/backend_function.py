"""A CasADi function built at run time, compiled into the backend's cache and loaded back as a
``casadi.external``: the least-squares iterations (:func:`handsym.lsq.build`) the grasp
planner's pad IK and the workspace's closest-point solve call thousands of times per plan.

CasADi's virtual machine costs about 1 ms per mapped call of such an iteration (nine rows of
the index pad's 12 874 instructions); the same function as C costs about 0.13 ms and gives the
same floats (CasADi's C does the VM's operations in the VM's order). The compile (about 2.5 s
at ``-O2``) is paid once per machine:

* cache key: SHA-256 of the function's serialization (its whole expression graph: any change
  of the iteration, the generated kinematics it calls, or CasADi changes it) with
  :func:`handsym.backend.cache_key` (compiler, flags, CasADi's version, OS and architecture);
* the backend's cache folder, file lock per key and pruning (:mod:`handsym.backend_cache`),
  entries ``fn_<name>-<key>.so`` / ``.json``; a library whose size is not the one written is
  compiled again once;
* ``backend``: ``"vm"`` returns the function itself; ``"auto"`` (the default,
  ``$HANDSYM_BACKEND``) falls back to it with one warning per function when no compiler works;
  ``"compiled"`` raises :class:`~handsym.backend.CompileError`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import threading
import time
import warnings
from pathlib import Path

import casadi as ca

from handsym import backend as _backend
from handsym import backend_cache, functions

__all__ = ["compiled"]

_lock = threading.Lock()
_memo: dict[tuple, ca.Function] = {}
_warned: set[str] = set()


def _reset() -> None:
    with _lock:
        _memo.clear()
        _warned.clear()


functions.RESET_HOOKS.append(_reset)  # tests that change the compiler or the cache folder


def compiled(F: ca.Function, backend: str | None = None) -> ca.Function:
    """``F`` as compiled C (``casadi.external``, same inputs and outputs), or ``F`` itself on
    the virtual machine (see the module docstring for ``backend``)."""
    backend = functions.check_backend(backend)
    if backend == "vm":
        return F
    digest = hashlib.sha256(F.serialize().encode()).hexdigest()
    memo_key = (F.name(), digest, str(backend_cache.cache_dir()))
    with _lock:
        out = _memo.get(memo_key)
    if out is None:
        try:
            compiler = _backend.find_compiler()
            key = _backend.cache_key(f"function {F.name()} {digest}".encode(), compiler)
            out = _load(F, f"fn_{F.name()}", key, compiler, backend_cache.cache_dir())
        except _backend.CompileError as exc:
            out = exc
        with _lock:
            out = _memo.setdefault(memo_key, out)
    if not isinstance(out, Exception):
        return out
    if backend == "compiled":
        raise out
    if F.name() not in _warned:
        _warned.add(F.name())
        warnings.warn(f"handsym: compiled backend unavailable ({out}); {F.name()} runs in "
                      "CasADi's virtual machine", RuntimeWarning, stacklevel=2)
    return F


def _load(F, module: str, key: str, compiler, directory: Path) -> ca.Function:
    try:
        return backend_cache.load_or_build(
            directory, module, key, lambda: _compile(F, module, key, compiler, directory),
            lambda so, info: ca.external(F.name(), str(so)), _backend._stderr)
    except backend_cache.LOAD_ERRORS as exc:
        # unwritable cache folder, a library the loader refuses, damaged metadata
        raise _backend.CompileError(f"cannot build or load the compiled {F.name()} in "
                                    f"{directory}: {exc}") from exc


def _compile(F, module: str, key: str, compiler, directory: Path) -> None:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(dir=directory, prefix=f".build-{module}-") as tmp:
        cg = ca.CodeGenerator(f"{module}.c", {"with_header": False})
        cg.add(F)
        cg.generate(tmp + os.sep)
        so_tmp = Path(tmp, "lib.so")
        cmd = [*compiler.command, *compiler.flags, "-fPIC", "-shared",
               str(Path(tmp, f"{module}.c")), "-o", str(so_tmp), "-lm"]
        run = _backend._run(cmd, module)
        if run.returncode != 0:
            tail = "\n".join(run.stderr.strip().splitlines()[-5:])
            raise _backend.CompileError(f"compiling {F.name()} failed ({' '.join(cmd)}):\n{tail}")
        meta_tmp = Path(tmp, "meta.json")
        meta_tmp.write_text(json.dumps({"key": key, "function": F.name(),
                                        "compiler": compiler.version,
                                        "so_bytes": so_tmp.stat().st_size}))
        os.replace(so_tmp, directory / f"{module}-{key}.so")  # library first, metadata last
        os.replace(meta_tmp, directory / f"{module}-{key}.json")
    _backend._stderr(f"handsym: compiled {F.name()} with {compiler.description} in "
                     f"{time.perf_counter() - t0:.1f} s (cached in {directory})")
