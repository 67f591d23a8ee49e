"""The MuJoCo distance query's per-posture loop in C (``_nearest.c``), compiled once per user.

:class:`handsym.collision.query._MuJoCoPath` asks MuJoCo's ``mj_kinematics``,
``mj_collision`` and ``mj_geomDistance`` per posture; between those calls its Python loop
(contacts read, bounds sorted, the palm's bounds kept) cost about half of a 45-90 µs query.
``_nearest.c`` is that loop step for step (same pairs asked, in the same order, with the same
caps), a CPython extension linked against the MuJoCo library the ``mujoco`` wheel ships (its
headers are in the wheel too), called on the ``MjModel``/``MjData`` the Python side built.

:func:`extension` returns the loaded module, or ``None`` when it cannot be had (no compiler,
no Python or MuJoCo headers, no MuJoCo library file, ``HANDSYM_FASTCALL=0``, a failed
compile): the query then runs its Python loop, the same answers
(``tests/test_collision_query.py`` compares the two). Cache: ``nearest-<key>`` beside the
backend's libraries (:mod:`handsym.backend_cache`: folder, lock, pruning); the key hashes the
C text, Python's ABI, MuJoCo's version and files, the compiler, its flags and the machine.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import subprocess
import sys
import sysconfig
import threading
from importlib import resources
from pathlib import Path

from handsym import backend as _backend
from handsym.backend_cache import LOAD_ERRORS, load_or_build

__all__ = ["extension"]

_MODULE = "nearest"
_lock = threading.Lock()
_ext: list = []  # [the loaded module or None]


def _source() -> str:
    return resources.files("handsym.collision").joinpath("_nearest.c").read_text()


def _mujoco_files() -> tuple[str, str, Path]:
    """(MuJoCo's version, its include folder, its shared library) from the wheel; OSError
    when a file is missing."""
    import mujoco

    root = Path(mujoco.__file__).parent
    include = root / "include"
    if not (include / "mujoco" / "mujoco.h").exists():
        raise OSError(f"no MuJoCo headers in {include}")
    libs = sorted(p for p in root.glob("libmujoco.so*") if p.is_file())
    libs += sorted(p for p in root.glob("libmujoco*.dylib") if p.is_file())
    if not libs:
        raise OSError(f"no MuJoCo library in {root}")
    return mujoco.__version__, str(include), libs[0]


def _key(source: str, compiler: _backend.Compiler, version: str, include: str, lib: Path) -> str:
    h = hashlib.sha256()
    for part in (source, sys.version, sysconfig.get_config_var("EXT_SUFFIX") or "",
                 f"mujoco {version}", include, str(lib), str(lib.stat().st_size),
                 "cc " + " ".join(compiler.command), compiler.version,
                 "flags " + " ".join(compiler.flags), sys.platform, platform.machine()):
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:20]


def _build(directory: Path, key: str, source: str, compiler: _backend.Compiler,
           includes: list[str], lib: Path) -> None:
    # the wheel's library by its path, found again at run time by its folder (the process
    # has it loaded already, by the same name: one MuJoCo)
    _backend.build_extension(directory, _MODULE, key, source, compiler, includes,
                             "the distance query's loop",
                             link=(str(lib), f"-Wl,-rpath,{lib.parent}"))


def _open(so: Path, info: dict):
    loader = importlib.machinery.ExtensionFileLoader("handsym_nearest", str(so))
    spec = importlib.util.spec_from_file_location("handsym_nearest", so, loader=loader)
    mod = importlib.util.module_from_spec(spec)
    try:
        loader.exec_module(mod)
    except ImportError as exc:  # a damaged library: load_or_build compiles it again
        raise OSError(str(exc)) from exc
    return mod


def _load():
    if os.environ.get("HANDSYM_FASTCALL", "1") == "0":
        return None
    try:
        source = _source()
        version, include, lib = _mujoco_files()
        includes = [sysconfig.get_paths()["include"], include]
        if not Path(includes[0], "Python.h").exists():
            return None
        compiler = _backend.find_compiler()
        key = _key(source, compiler, version, include, lib)
        directory = _backend.cache_dir()
        return load_or_build(directory, _MODULE, key,
                             lambda: _build(directory, key, source, compiler, includes, lib),
                             _open)
    except (_backend.CompileError, ImportError, subprocess.TimeoutExpired, *LOAD_ERRORS):
        return None


def extension():
    """The compiled loop's module (``make``, ``nearest``), or None: the Python loop runs."""
    with _lock:
        if not _ext:
            _ext.append(_load())
        return _ext[0]


def _reset() -> None:
    """Forget the module (tests change the environment)."""
    with _lock:
        _ext.clear()
