"""The compiled backend: the generated CasADi functions as C, compiled once, called on numpy memory.

For each generated module (``handsym._generated.<module>``) CasADi's code generator writes C for
all of the module's functions; a small wrapper written here loops over N postures in C (split
over the available cores for large batches, with pthreads). The system C compiler builds one
shared library per module on first use, and it is cached per user:

* cache folder: ``$HANDSYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/handsym``, else
  ``~/.cache/handsym``;
* cache key: SHA-256 of the generated module's source, the CasADi version, the wrapper's
  version, the compiler (path and ``--version``), the flags, the OS and the CPU architecture
  (a home folder shared by an x86-64 and an ARM machine). Anything that changes the machine
  code changes the key; a warm start neither builds the CasADi expressions nor compiles.
* one file lock per key (``fcntl.flock``): two processes starting together compile a library
  once, the second waits and loads it;
* pruning (:mod:`handsym.backend_cache`): after a compile, a module's entries unused for
  ``PRUNE_AFTER_DAYS`` days beyond the ``KEEP_PER_MODULE`` most recently used, and leftover
  build folders, are deleted;
* a library that is in the cache but does not load (damaged, truncated) is compiled again
  once; if that fails too, :class:`CompileError` (and ``"auto"`` falls back to the VM).

The compiler is ``$CC`` when set (it is then the only one tried), else the first of ``cc``,
``gcc``, ``clang`` on ``PATH``. Flags: ``$HANDSYM_CFLAGS`` (default ``-O2``). A module with
structure-of-arrays kernels printed by the derivation (``generated/<module>_soa.c``, e.g. the
whole hand's fingertips) gets them linked in, compiled as their own object with
``SOA_CFLAGS`` added; batches then run them (``$HANDSYM_SOA=0``: CasADi's code per point).
``$HANDSYM_NUM_THREADS`` caps the threads a batch uses (default: the cores this process may
run on); a value that is not a positive integer is a ``ValueError`` before any library is loaded.

Nothing here is public API: :mod:`handsym.functions` chooses between this backend and CasADi's
virtual machine and is what the rest of handsym calls.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from handsym.backend_c import WRAPPER_VERSION, build_functions, c_source, soa_source
from handsym.backend_cache import LOAD_ERRORS, cache_dir, load_or_build, prune
from handsym.cores import cores
from handsym.errors import HandsymError

__all__ = ["WRAPPER_VERSION", "DEFAULT_CFLAGS", "PARALLEL_MIN", "CompileError", "cache_dir",
           "num_threads", "Compiler", "find_compiler", "module_source", "cache_key", "c_source",
           "batch_size", "CompiledFunction", "CompiledModule", "load", "prune", "build_extension"]

DEFAULT_CFLAGS = "-O2"
#: Added after the flags for the derivation's structure-of-arrays kernels (their own object
#: file): -O3 vectorises their loops fully (-O2 reaches about 60 % of the speed), and
#: ``#pragma omp simd`` needs -fopenmp-simd (no OpenMP runtime).
SOA_CFLAGS = ("-O3", "-fopenmp-simd")
#: Batches at least this large are split over the threads (below it a thread costs more).
PARALLEL_MIN = 4096


class CompileError(HandsymError, RuntimeError):
    """The compiled backend cannot be had (no compiler, or the compiler failed)."""


def num_threads() -> int:
    """Threads of a large batch: ``$HANDSYM_NUM_THREADS``, else the cores this process may use."""
    return cores("HANDSYM_NUM_THREADS")


@dataclass(frozen=True)
class Compiler:
    command: tuple[str, ...]  #: the compiler and any arguments given in $CC
    version: str  #: first line of ``--version``
    flags: tuple[str, ...]

    @property
    def description(self) -> str:
        return f"{Path(self.command[0]).name} {' '.join(self.flags)}"


_compiler_lock = threading.Lock()
_compiler_memo: dict[tuple, Compiler] = {}


def find_compiler() -> Compiler:
    """The C compiler to use, or :class:`CompileError` saying why there is none."""
    cc_env = os.environ.get("CC")
    flags = tuple(shlex.split(os.environ.get("HANDSYM_CFLAGS", DEFAULT_CFLAGS)))
    memo_key = (cc_env, flags, os.environ.get("PATH"))
    with _compiler_lock:
        if memo_key in _compiler_memo:
            return _compiler_memo[memo_key]
    if cc_env:
        parts = shlex.split(cc_env)
        exe = shutil.which(parts[0]) if parts else None
        if exe is None:
            raise CompileError(f"the C compiler CC={cc_env!r} was not found")
        command = (exe, *parts[1:])
    else:
        exe = next((p for p in map(shutil.which, ("cc", "gcc", "clang")) if p), None)
        if exe is None:
            raise CompileError("no C compiler found (looked for cc, gcc, clang; set CC)")
        command = (exe,)
    try:
        run = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CompileError(f"the C compiler {command[0]} does not run: {exc}") from exc
    if run.returncode != 0:
        raise CompileError(f"the C compiler {command[0]} does not run: {run.stderr.strip()}")
    comp = Compiler(command, (run.stdout.splitlines() or [""])[0].strip(), flags)
    with _compiler_lock:
        _compiler_memo[memo_key] = comp
    return comp


def module_source(module: str) -> bytes:
    """The text of the generated module ``handsym._generated.<module>`` (what the key hashes)."""
    mod = importlib.import_module(f"handsym._generated.{module}")
    path = getattr(mod, "__file__", None)
    soa = soa_source(module)[0].encode()  # the SoA kernels compiled beside it
    if path and os.path.exists(path):
        return Path(path).read_bytes() + soa
    # e.g. imported from a zip: the serialized functions stand in for the text
    return b"".join(f.serialize().encode() for f in build_functions(module).values()) + soa


def cache_key(source: bytes, compiler: Compiler) -> str:
    import casadi

    h = hashlib.sha256()
    for part in (f"wrapper {WRAPPER_VERSION}", f"casadi {casadi.__version__}",
                 "cc " + " ".join(compiler.command), compiler.version,
                 "flags " + " ".join(compiler.flags), "soa " + " ".join(SOA_CFLAGS),
                 sys.platform,
                 "machine " + platform.machine()):
        h.update(part.encode() + b"\0")
    h.update(source)
    return h.hexdigest()[:20]


def _compile(module: str, compiler: Compiler, key: str, directory: Path,
             progress=None) -> None:
    """Generate, compile and store ``<module>-<key>.so`` and its ``.json`` in ``directory``."""
    progress = progress or _stderr
    t0 = time.perf_counter()
    functions = build_functions(module)
    soa_text, soa_names = soa_source(module)
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory, prefix=f".build-{module}-") as tmp:
        objects = []
        if soa_names:
            # the SoA kernels are an optimisation: a compiler that cannot build them (no
            # -fopenmp-simd, say) still gets CasADi's code
            soa_c, soa_o = Path(tmp, f"handsym_{module}_soa.c"), Path(tmp, "soa.o")
            soa_c.write_text(soa_text)
            run = _run([*compiler.command, *compiler.flags, *SOA_CFLAGS, "-fPIC", "-c",
                        str(soa_c), "-o", str(soa_o)], module)
            if run.returncode == 0:
                objects.append(str(soa_o))
            else:
                progress(f"handsym: the structure-of-arrays kernels of '{module}' do not "
                         f"compile ({run.stderr.strip().splitlines()[-1:]}); batches use "
                         "CasADi's code")
                soa_names = ()
        source, meta = c_source(module, functions, soa_names)
        c_file = Path(tmp, f"handsym_{module}.c")
        c_file.write_text(source)
        so_tmp = Path(tmp, "lib.so")
        cmd = [*compiler.command, *compiler.flags, "-fPIC", "-shared", "-pthread",
               str(c_file), *objects, "-o", str(so_tmp), "-lm"]
        run = _run(cmd, module)
        if run.returncode != 0:
            tail = "\n".join(run.stderr.strip().splitlines()[-5:])
            raise CompileError(f"compiling {module} failed ({' '.join(cmd)}):\n{tail}")
        meta_tmp = Path(tmp, "meta.json")
        meta_tmp.write_text(json.dumps({**meta, "key": key, "compiler": compiler.version,
                                        "flags": list(compiler.flags),
                                        "so_bytes": so_tmp.stat().st_size}, indent=1))
        # library first, metadata last: a reader that finds the .json finds a whole .so
        os.replace(so_tmp, directory / f"{module}-{key}.so")
        os.replace(meta_tmp, directory / f"{module}-{key}.json")
    progress(f"handsym: compiled the generated '{module}' functions ({len(functions)}) with "
             f"{compiler.description} in {time.perf_counter() - t0:.1f} s "
             f"(cached in {directory})")


def build_extension(directory: Path, module: str, key: str, source: str, compiler: Compiler,
                    includes, what: str, link=()) -> None:
    """Compile the C ``source`` of a CPython extension into ``<module>-<key>.so`` in
    ``directory`` and write its ``.json`` (``so_bytes``: what :func:`.backend_cache.load_or_build`
    checks), the library first, the record last. ``link``: libraries and linker flags after
    the output. Raises :class:`CompileError` naming ``what`` with the compiler's last lines."""
    so, meta = directory / f"{module}-{key}.so", directory / f"{module}-{key}.json"
    with tempfile.TemporaryDirectory(dir=directory, prefix=f".build-{module}-") as tmp:
        c_file, so_tmp = Path(tmp, f"handsym_{module}.c"), Path(tmp, "ext.so")
        c_file.write_text(source)
        cmd = [*compiler.command, *compiler.flags, "-fPIC", "-shared",
               *(f"-I{d}" for d in includes), str(c_file), "-o", str(so_tmp), *link]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            tail = "\n".join(run.stderr.strip().splitlines()[-3:])
            raise CompileError(f"compiling {what} failed: {tail}")
        meta_tmp = Path(tmp, "meta.json")
        meta_tmp.write_text(json.dumps({"key": key, "so_bytes": so_tmp.stat().st_size}))
        os.replace(so_tmp, so)  # library first, metadata last (a reader finds a whole .so)
        os.replace(meta_tmp, meta)


def _run(cmd: list[str], module: str) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CompileError(f"compiling {module} failed: {exc}") from exc


def batch_size(name, input_names, input_sizes, arrays) -> tuple[int, bool]:
    """N (the common number of rows of the 2-D inputs; 1-row inputs are shared) and whether
    every input was 1-D. Raises ``ValueError`` naming the input whose shape is wrong."""
    n, single = 1, True
    for a, size, label in zip(arrays, input_sizes, input_names):
        if a.ndim == 2 and a.shape[1] == size and a.shape[0] > 0:
            single = False
            if a.shape[0] != 1:
                if n != 1 and n != a.shape[0]:
                    raise ValueError(f"{name}: input {label} has {a.shape[0]} rows, "
                                     f"another input has {n}")
                n = a.shape[0]
        elif a.shape != (size,):
            raise ValueError(f"{name}: input {label} must have shape ({size},) or (N, {size}), "
                             f"got {a.shape}")
    return n, single


class CompiledFunction:
    """One compiled function: batch evaluation on numpy memory.

    Call with one array per input, each (n_k,) (shared by every point) or (N, n_k) C-contiguous
    float64 (one row per point; other arrays are converted once). Returns one array per output,
    shape (N, rows, cols): a transposed view of a C-contiguous (N, cols, rows) buffer, which is
    CasADi's column-major layout; (rows, cols) when no input has N rows.
    """

    def __init__(self, name: str, meta: dict, lib: ctypes.CDLL, pylib: ctypes.PyDLL,
                 data_offset: int):
        self.name = name
        self.input_sizes = tuple(int(n) for _, n in meta["inputs"])
        self.input_names = tuple(str(s) for s, _ in meta["inputs"])
        self.output_names = tuple(str(s) for s, _, _ in meta["outputs"])
        self.output_shapes = tuple((int(r), int(c)) for _, r, c in meta["outputs"])
        self.n_in, self.n_out = len(self.input_sizes), len(self.output_shapes)
        argtypes = [ctypes.c_longlong, ctypes.c_int, ctypes.c_longlong]
        argtypes += [ctypes.c_void_p, ctypes.c_longlong] * self.n_in
        argtypes += [ctypes.c_void_p] * self.n_out
        # Batches release the GIL (CDLL); single points keep it (PyDLL: a cheaper call).
        self._batch = getattr(lib, f"handsym_batch_{name}")
        self._single = getattr(pylib, f"handsym_batch_{name}")
        for fn in (self._batch, self._single):
            fn.argtypes, fn.restype = argtypes, ctypes.c_int
        self._checked = getattr(lib, f"handsym_checked_{name}")
        self._checked.argtypes, self._checked.restype = argtypes, ctypes.c_int
        self._one = getattr(pylib, f"handsym_one_{name}")
        self._one.argtypes = [ctypes.c_void_p] * (self.n_in + self.n_out)
        self._one.restype = ctypes.c_int
        self._nthreads = num_threads()
        self._offset = data_offset
        self._fast = self._make_fast() if data_offset else None

    def _make_fast(self):
        """A call specialised to this function's arity for single points of the exact shapes:
        Python-level work is what a microsecond call is made of, so it is kept to a minimum."""
        xs = [f"x{k}" for k in range(self.n_in)]
        rs = [f"r{k}" for k in range(self.n_out)]
        cond = " and ".join(f"type(x{k}) is ndarray and x{k}.shape == {(n,)!r} and "
                            f"x{k}.dtype is F64 and x{k}.flags.c_contiguous"
                            for k, n in enumerate(self.input_sizes))
        src = [f"def fast({', '.join(x + '=None' for x in xs)}, *more):",
               f"    if not more and {cond}:"]
        src += [f"        r{k} = empty({(c, r)!r})" for k, (r, c) in enumerate(self.output_shapes)]
        args = ", ".join([f"id(x{k})" for k in range(self.n_in)]
                         + [f"id(r{k})" for k in range(self.n_out)])
        src += [f"        if one({args}):",
                "            raise RuntimeError(FAILED)",
                f"        return ({''.join(f'{r}.T, ' for r in rs)})",
                f"    return general(*(x for x in ({', '.join(xs)}, *more) if x is not None))"]
        env = {"ndarray": np.ndarray, "F64": np.dtype(np.float64), "empty": np.empty,
               "one": self._one, "general": self._general,
               "FAILED": f"the compiled {self.name} failed"}
        exec("\n".join(src), env)  # noqa: S102 - code built above from sizes only
        return env["fast"]

    def __call__(self, *inputs):
        if self._fast is not None and len(inputs) == self.n_in:
            return self._fast(*inputs)
        return self._general(*inputs)

    @property
    def call(self):
        """The cheapest callable with the same behaviour as calling this object."""
        return self._fast or self._general

    def checked_batch(self, x, *shared):
        """Outputs for the batch ``x`` (N, n_0) with every other input shared, as the call
        gives them, checking in C, while it evaluates, that every entry of ``x`` is finite;
        ``None`` when one is not, or when the inputs are not exactly C-contiguous float64
        arrays of those shapes (the caller then takes its general path, which explains).
        Needs no pass over ``x`` in Python: for large batches that pass costs a third of the
        compiled kernel's time."""
        if not (self._offset and type(x) is np.ndarray and x.ndim == 2 and x.dtype == np.float64
                and x.shape[1] == self.input_sizes[0] and x.shape[0] > 1
                and x.flags.c_contiguous and len(shared) == self.n_in - 1):
            return None
        for a, size in zip(shared, self.input_sizes[1:]):
            if not (type(a) is np.ndarray and a.shape == (size,) and a.dtype == np.float64
                    and a.flags.c_contiguous):
                return None
        n = x.shape[0]
        outs = [np.empty((n, c, r)) for r, c in self.output_shapes]
        args = [n, self._nthreads if n >= PARALLEL_MIN else 1, self._offset, id(x),
                self.input_sizes[0]]
        for a in shared:
            args += (id(a), 0)
        status = self._checked(*args, *map(id, outs))
        if status == 3:
            return None
        if status:
            raise RuntimeError(f"the compiled {self.name} failed")
        return tuple(o.transpose(0, 2, 1) for o in outs)

    def _general(self, *inputs):
        if len(inputs) != self.n_in:
            raise TypeError(f"{self.name} takes {self.n_in} inputs "
                            f"({', '.join(self.input_names)}), got {len(inputs)}")
        arrays = [x if (type(x) is np.ndarray and x.dtype == np.float64 and x.flags.c_contiguous)
                  else np.ascontiguousarray(x, dtype=np.float64) for x in inputs]
        arrays = [a.reshape(1) if a.ndim == 0 else a for a in arrays]  # a scalar for a 1x1 input
        n, single = batch_size(self.name, self.input_names, self.input_sizes, arrays)
        outs = [np.empty((n, c, r)) for r, c in self.output_shapes]
        if self._offset:  # the C side reads each array's data pointer from the object
            addr = id
        else:
            def addr(a):
                return a.ctypes.data
        args = [n, self._nthreads if n >= PARALLEL_MIN else 1, self._offset]
        for k, a in enumerate(arrays):
            args += (addr(a), self.input_sizes[k] if a.ndim == 2 and a.shape[0] > 1 else 0)
        args += [addr(o) for o in outs]
        if (self._single if n == 1 else self._batch)(*args):
            raise RuntimeError(f"the compiled {self.name} failed")
        if single:
            return tuple(o[0].T for o in outs)
        return tuple(o.transpose(0, 2, 1) for o in outs)


class CompiledModule:
    """The loaded library of one generated module."""

    def __init__(self, module: str, path: Path, meta: dict):
        self.module, self.path, self.meta = module, path, meta
        self._lib = ctypes.CDLL(str(path))
        self._pylib = ctypes.PyDLL(str(path))
        offset = _data_offset(self._pylib)
        self._pylib.handsym_set_offset.argtypes = [ctypes.c_longlong]
        self._pylib.handsym_set_offset(offset)
        self.functions = {name: CompiledFunction(name, m, self._lib, self._pylib, offset)
                          for name, m in meta["functions"].items()}
        self._pylib.handsym_set_soa.argtypes = [ctypes.c_int]
        self.set_soa(os.environ.get("HANDSYM_SOA", "1") != "0")

    @property
    def soa_functions(self) -> tuple[str, ...]:
        """The functions whose batches run the derivation's structure-of-arrays kernels."""
        return tuple(n for n, m in self.meta["functions"].items() if m.get("soa"))

    def set_soa(self, on: bool) -> None:
        """Batches through the structure-of-arrays kernels (``True``, the default unless
        ``$HANDSYM_SOA=0``) or through CasADi's code one point at a time (benchmarks, tests)."""
        self._pylib.handsym_set_soa(int(bool(on)))

    def casadi_function(self, name: str):
        """The compiled ``name`` as a ``casadi.Function`` (``casadi.external``)."""
        import casadi as ca

        ext = ca.external(name, str(self.path))
        # through an MX function every input reaches the library as a buffer, never as a
        # null pointer (see backend_c.c_source: the compiled code reads its inputs unconditionally)
        ins = ext.mx_in()
        return ca.Function(name, ins, ext.call(ins), ext.name_in(), ext.name_out())


def _data_offset(pylib: ctypes.PyDLL) -> int:
    """Where a numpy array object keeps its data pointer, found and checked on this Python.

    Passing ``id(array)`` and letting C read the pointer at this offset (the ``data`` field
    after ``PyObject_HEAD`` in numpy's ``PyArrayObject``) costs nothing, while asking numpy
    for ``array.ctypes.data`` costs about a microsecond. Returns 0 (use ``ctypes.data``) if no
    offset gives the right pointer for every probe.
    """
    peek = pylib.handsym_peek
    peek.argtypes, peek.restype = [ctypes.c_void_p, ctypes.c_longlong], ctypes.c_void_p
    probes = [np.empty(3), np.zeros((4, 5)), np.ones(7)[2:], np.empty((2, 3)).T]
    for offset in (16, 8, 24, 32, 40, 48):
        if all(peek(id(a), offset) == a.ctypes.data for a in probes):
            return offset
    return 0


_load_lock = threading.Lock()


def load(module: str, progress=None) -> CompiledModule:
    """The compiled library of ``module``, compiling it first if the cache has none.

    Raises :class:`CompileError` when there is no working compiler, and ``ValueError`` naming
    ``$HANDSYM_NUM_THREADS`` when it is not a positive integer.
    """
    # a bad thread count is the user's error, said first: read inside the loader it looked like
    # a library that does not load, which was compiled again (seconds) and then left for the VM
    num_threads()
    compiler = find_compiler()
    key = cache_key(module_source(module), compiler)
    return _load(module, key, compiler, cache_dir(), progress)


@cache
def _load_cached(module: str, key: str, directory: Path) -> CompiledModule:
    """The library of a cache entry whose size :func:`backend_cache.load_or_build` checked
    (one load per process: ``dlopen`` goes by the path)."""
    meta = json.loads((directory / f"{module}-{key}.json").read_text())
    return CompiledModule(module, directory / f"{module}-{key}.so", meta)


def _load(module, key, compiler, directory, progress) -> CompiledModule:
    with _load_lock:
        try:
            return load_or_build(
                directory, module, key,
                lambda: _compile(module, compiler, key, directory, progress),
                lambda so, info: _load_cached(module, key, directory), progress or _stderr)
        except LOAD_ERRORS as exc:
            # unwritable cache folder, a library the loader refuses, damaged metadata
            raise CompileError(f"cannot build or load the compiled {module!r} functions in "
                               f"{directory}: {exc}") from exc


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
