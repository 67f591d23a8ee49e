"""Newton-Raphson (the least-squares core, :mod:`handsym.lsq`) run as compiled C, batched over
targets and threads.

The iteration is not written twice: CasADi's code generator prints the very function that
the Python path calls (:func:`handsym.ik.newton.newton_function`: ``lsq.CHUNK`` damped,
projected steps, with the closed-form ab/ad start where the finger has one), through the
compiled backend's :func:`handsym.backend_c.c_source`. The small C driver below adds what
:func:`handsym.lsq.solve` does in Python around it: chunk after chunk until the residual is at
most ``stop`` mm, the iteration limit is hit or the row stalls (``lsq.STALL_STEP``,
``lsq.STALL_GAIN``), and the retries of :func:`handsym.ik.solve.solve` (every retry start
where the first solve missed a target not provably out of reach, keeping the closest), each
target on its own, targets shared among threads (pthreads). So the compiled loop ends where
the Python one ends, up to rounding.

One shared library per (finger, coupled), compiled on first use with the backend's compiler
and flags and cached beside its libraries (``ik_<finger>[_coupled]-<key>``: same folder, lock
and pruning). The key hashes what the C text is made from: the generated ``fk`` and ``ik``
modules, the source of the core and of the IK modules that build the function, the
couplings, the driver, CasADi's version and the compiler (:func:`handsym.backend.cache_key`),
so a warm start neither builds the CasADi function nor compiles.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import subprocess
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from handsym import backend as _backend
from handsym import functions, lsq
from handsym.backend_c import c_source
from handsym.backend_cache import LOAD_ERRORS, load_or_build
from handsym.model import FINGERS

__all__ = ["NewtonKernel", "kernel", "PARALLEL_MIN"]

#: Batches of at least this many targets are shared among the threads.
PARALLEL_MIN = 48

_DRIVER = r"""
/* handsym compiled Newton driver: lsq.solve's loop around the generated chunk function. */
#include <math.h>
#define IK_M %(m)d          /* free joints */
#define IK_NX %(nx)d        /* the chunk function's packed input */
#define IK_NO %(no)d        /* its packed output: z, iterations, last step, point */
#define IK_ROW (IK_NX + 1)  /* a row given: the chunk input, then "may retry" (0/1) */
#define IK_OUT (IK_M + 6)   /* a row returned: z, iterations, distance, point, max-iterations */
#define IK_T (IK_M + 1)     /* where the target starts in the chunk input */
#define IK_STOP (IK_NX - 3)
#define IK_ROWS_PER_TAKE 4
#define IK_CHUNK %(chunk)d    /* iterations per stopping test (handsym.lsq.CHUNK) */

static const hs_info* const ik_F = &hs_info_%(fn)s;

/* Chunks from x (updated in place) until the row stops, as handsym.lsq.solve decides. */
static int ik_until_stopped(void* mem, casadi_real* x, casadi_real* o, double maxit,
                            double* dist) {
  const casadi_real** a = (const casadi_real**) mem;
  casadi_real** r = (casadi_real**) (a + ik_F->sz_arg);
  casadi_int* iw = (casadi_int*) (r + ik_F->sz_res);
  casadi_real* w = (casadi_real*) (iw + ik_F->sz_iw + 1);
  double d = INFINITY;
  a[0] = x; r[0] = o;
  for (;;) {
    /* one chunk: IK_CHUNK iterations, as the Python loop's unrolled function does them */
    double last = 0.0;
    for (int s = 0; s < IK_CHUNK; ++s) {
      if (ik_F->f(a, r, iw, w, 0)) return 1;
      int moved = o[IK_M] != x[IK_M];  /* else on the target: z stays for the chunk's rest */
      if (moved) last = o[IK_M + 1];  /* the size of the last step taken */
      for (int j = 0; j <= IK_M; ++j) x[j] = o[j];  /* z and the iterations so far */
      x[IK_NX - 1] = 0.0;  /* the start applies to the first iteration only */
      if (!moved) break;
    }
    double d_before = d;
    double e0 = o[IK_M + 2] - x[IK_T], e1 = o[IK_M + 3] - x[IK_T + 1],
           e2 = o[IK_M + 4] - x[IK_T + 2];
    d = sqrt(e0 * e0 + e1 * e1 + e2 * e2);
    if (!(d > x[IK_STOP] && o[IK_M] < maxit && last > %(stall_step)r
          && d < d_before * (1 - %(stall_gain)r))) break;
  }
  *dist = d;
  return 0;
}

static int ik_row(void* mem, const casadi_real* row, const casadi_real* S, casadi_int ns,
                  double tol, double maxit, casadi_real* out) {
  casadi_real x[IK_NX], o[IK_NO], best[IK_NO];
  double d, its, best_d = INFINITY;
  for (int j = 0; j < IK_NX; ++j) x[j] = row[j];
  if (ik_until_stopped(mem, x, o, maxit, &d)) return 1;
  its = o[IK_M];
  if (d > tol && row[IK_NX] != 0.0 && ns > 0) {
    /* every retry start from iteration 0 without the closed-form start; keep the closest */
    for (casadi_int s = 0; s < ns; ++s) {
      casadi_real xs[IK_NX], os[IK_NO];
      double ds;
      for (int j = 0; j < IK_NX; ++j) xs[j] = row[j];
      for (int j = 0; j < IK_M; ++j) xs[j] = S[s * IK_M + j];
      xs[IK_M] = 0.0; xs[IK_NX - 1] = 0.0;
      if (ik_until_stopped(mem, xs, os, maxit, &ds)) return 1;
      its += os[IK_M];
      if (ds < best_d) { best_d = ds; for (int j = 0; j < IK_NO; ++j) best[j] = os[j]; }
    }
    if (best_d < d) { d = best_d; for (int j = 0; j < IK_NO; ++j) o[j] = best[j]; }
  }
  for (int j = 0; j < IK_M; ++j) out[j] = o[j];
  out[IK_M] = its;
  out[IK_M + 1] = d;
  for (int j = 0; j < 3; ++j) out[IK_M + 2 + j] = o[IK_M + 2 + j];
  out[IK_M + 5] = (d > row[IK_STOP] && o[IK_M] >= maxit) ? 1.0 : 0.0;
  return 0;
}

typedef struct {
  const casadi_real* X; const casadi_real* S; casadi_int ns; double tol, maxit;
  casadi_real* out; casadi_int n; casadi_int* next; int status;
} ik_job;

static void* ik_thread(void* p) {
  ik_job* j = (ik_job*) p;
  void* mem = hs_alloc(ik_F);
  if (!mem) { j->status = 2; return 0; }
  for (;;) {
    casadi_int i0 = __atomic_fetch_add(j->next, IK_ROWS_PER_TAKE, __ATOMIC_RELAXED);
    if (i0 >= j->n) break;
    casadi_int i1 = i0 + IK_ROWS_PER_TAKE < j->n ? i0 + IK_ROWS_PER_TAKE : j->n;
    for (casadi_int i = i0; i < i1; ++i)
      if (ik_row(mem, j->X + i * IK_ROW, j->S, j->ns, j->tol, j->maxit, j->out + i * IK_OUT)) {
        j->status = 1; free(mem); return 0;
      }
  }
  free(mem);
  return 0;
}

/* n rows of X (n, IK_ROW) -> out (n, IK_OUT); retry starts S (ns, IK_M); arrays are numpy
   array objects when off > 0 (their data pointer at that offset), else data pointers. */
CASADI_SYMBOL_EXPORT int handsym_ik_%(fn)s(casadi_int n, int nthreads, casadi_int off,
    const void* X, const void* S, casadi_int ns, double tol, double maxit, void* out) {
  ik_job jobs[HS_MAX_THREADS];
  pthread_t tid[HS_MAX_THREADS];
  int started[HS_MAX_THREADS];
  casadi_int next = 0;
  int status = 0;
  if (nthreads > HS_MAX_THREADS) nthreads = HS_MAX_THREADS;
  if (nthreads < 1 || n < 2 * IK_ROWS_PER_TAKE) nthreads = 1;
  for (int t = 0; t < nthreads; ++t) {
    jobs[t].X = (const casadi_real*) HS_PTR(X, off);
    jobs[t].S = ns ? (const casadi_real*) HS_PTR(S, off) : 0;
    jobs[t].ns = ns; jobs[t].tol = tol; jobs[t].maxit = maxit;
    jobs[t].out = (casadi_real*) HS_PTR(out, off); jobs[t].n = n; jobs[t].next = &next;
    jobs[t].status = 0;
  }
  for (int t = 1; t < nthreads; ++t)
    started[t] = pthread_create(&tid[t], 0, ik_thread, &jobs[t]) == 0;
  ik_thread(&jobs[0]);
  for (int t = 1; t < nthreads; ++t) {
    if (started[t]) pthread_join(tid[t], 0);
    if (jobs[t].status) status = jobs[t].status;
  }
  return status ? status : jobs[0].status;
}
"""

_HERE = Path(__file__).resolve().parent
#: The Python sources the C text is made from (besides the generated modules).
_SOURCES = (_HERE.parent / "lsq.py", _HERE / "newton.py", _HERE / "closed_form.py",
            _HERE / "reduction.py", Path(__file__).resolve())


class NewtonKernel:
    """The compiled Newton loop of one (finger, coupled): see :meth:`run`."""

    def __init__(self, finger: str, coupled: bool, path: Path, m: int, n_params: int):
        self.finger, self.coupled, self.path = finger, coupled, path
        self.m, self.n_params = m, n_params
        self.nx = m + 1 + 3 + n_params + 2 * m + 3
        self._lib = ctypes.CDLL(str(path))  # releases the GIL: batches
        self._pylib = ctypes.PyDLL(str(path))  # keeps it: one target, a cheaper call
        self._off = _backend._data_offset(self._pylib)
        name = f"handsym_ik_{_function_name(finger, coupled)}"
        argtypes = [ctypes.c_longlong, ctypes.c_int, ctypes.c_longlong, ctypes.c_void_p,
                    ctypes.c_void_p, ctypes.c_longlong, ctypes.c_double, ctypes.c_double,
                    ctypes.c_void_p]
        self._batch, self._single = getattr(self._lib, name), getattr(self._pylib, name)
        for fn in (self._batch, self._single):
            fn.argtypes, fn.restype = argtypes, ctypes.c_int
        self._threads = _backend.num_threads()
        self._no_starts = np.zeros((1, m))

    def rows(self, T, Z0, lo, hi, p, stop: float, far: float, use_start: bool = False,
             retry=None) -> np.ndarray:
        """The packed input (k, nx + 1) of :meth:`run_rows` (see :meth:`run`)."""
        k, m = len(Z0), self.m
        X = np.empty((k, self.nx + 1))
        X[:, :m] = Z0
        X[:, m] = 0.0
        X[:, m + 1:m + 4] = T
        j = m + 4 + self.n_params
        X[:, m + 4:j] = p
        X[:, j:j + m] = lo
        X[:, j + m:j + 2 * m] = hi
        X[:, -4:-1] = stop, far, float(use_start)
        X[:, -1] = 0.0 if retry is None else retry
        return X

    def run_rows(self, X: np.ndarray, starts: np.ndarray | None = None, tol: float = np.inf,
                 max_iterations: int = lsq.MAX_ITERATIONS) -> np.ndarray:
        """The loop on packed rows X (from :meth:`rows`); returns (k, m + 6): z, iterations,
        distance (mm), point (3, mm), 1.0 where the iteration limit stopped a row short of
        ``stop``."""
        if not (type(X) is np.ndarray and X.dtype == np.float64 and X.flags.c_contiguous
                and X.ndim == 2 and X.shape[1] == self.nx + 1):  # C reads the memory as is
            raise ValueError(f"X must be a C-contiguous float64 (k, {self.nx + 1}) array")
        k = len(X)
        out = np.empty((k, self.m + 6))
        if starts is None:
            S, ns = self._no_starts, 0
        else:
            S = starts if (type(starts) is np.ndarray and starts.dtype == np.float64
                           and starts.flags.c_contiguous) else np.ascontiguousarray(starts, float)
            if S.ndim != 2 or S.shape[1] != self.m:
                raise ValueError(f"starts must be (s, {self.m}) free-joint vectors")
            ns = len(S)
        off = self._off
        args = (id(X), id(S), ns, tol, float(max_iterations), id(out)) if off else (
            X.ctypes.data, S.ctypes.data, ns, tol, float(max_iterations), out.ctypes.data)
        if k == 1:
            status = self._single(1, 1, off, *args)
        else:
            status = self._batch(k, self._threads if k >= PARALLEL_MIN else 1, off, *args)
        if status:
            raise RuntimeError(f"the compiled {self.finger} Newton loop failed ({status})")
        return out

    def run(self, T, Z0, lo, hi, p, stop: float, far: float, use_start: bool = False,
            starts: np.ndarray | None = None, retry=None, tol: float = np.inf,
            max_iterations: int = lsq.MAX_ITERATIONS) -> lsq.LSQResult:
        """:func:`handsym.lsq.solve` of the finger's Newton function on targets T (k, 3) from
        Z0 (k, m) (``lo``, ``hi`` (m,) or (k, m) rad; ``p`` the finger's parameters), and
        then, where a row ends farther than ``tol`` mm from its target and ``retry`` (k,) is
        true, the same from every row of ``starts`` (s, m), keeping the closest (its
        iterations counted)."""
        out = self.run_rows(self.rows(T, Z0, lo, hi, p, stop, far, use_start, retry), starts,
                            tol, max_iterations)
        m = self.m
        return lsq.LSQResult(out[:, :m], out[:, m].astype(int), out[:, m + 1],
                             out[:, m + 2:m + 5], out[:, m + 5] != 0.0)


def _function_name(finger: str, coupled: bool) -> str:
    return f"{finger}_newton{'_coupled' if coupled else ''}"


def _key(finger: str, coupled: bool, compiler) -> str:
    from handsym.ik.reduction import reduction

    red = reduction(finger, coupled)
    h = hashlib.sha256()
    for part in (_DRIVER.encode(), _backend.module_source("fk"), _backend.module_source("ik"),
                 *(p.read_bytes() for p in _SOURCES), red.E.tobytes(), red.c.tobytes(),
                 f"{finger} {coupled} chunk {lsq.CHUNK}".encode()):
        h.update(hashlib.sha256(part).digest())
    return _backend.cache_key(h.hexdigest().encode(), compiler)


def _compile(finger: str, coupled: bool, compiler, module: str, key: str,
             directory: Path) -> None:
    from handsym.ik.newton import newton_function

    t0 = time.perf_counter()
    F = newton_function(finger, coupled, steps=1)  # the loop is in C: 1/CHUNK of the code
    name = _function_name(finger, coupled)
    text, _ = c_source(module, {name: F})
    m = (F.nnz_in(0) - 7 - len(FINGERS[finger].parameters)) // 3
    text += _DRIVER % {"m": m, "nx": F.nnz_in(0), "no": F.nnz_out(0), "fn": name,
                       "stall_step": lsq.STALL_STEP, "stall_gain": lsq.STALL_GAIN,
                       "chunk": lsq.CHUNK}
    with tempfile.TemporaryDirectory(dir=directory, prefix=f".build-{module}-") as tmp:
        c_file, so_tmp = Path(tmp, f"handsym_{module}.c"), Path(tmp, "lib.so")
        c_file.write_text(text)
        cmd = [*compiler.command, *compiler.flags, "-fPIC", "-shared", "-pthread",
               str(c_file), "-o", str(so_tmp), "-lm"]
        try:
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise _backend.CompileError(f"compiling the {finger} Newton loop failed: {exc}") \
                from exc
        if run.returncode != 0:
            tail = "\n".join(run.stderr.strip().splitlines()[-5:])
            raise _backend.CompileError(f"compiling the {finger} Newton loop failed:\n{tail}")
        meta_tmp = Path(tmp, "meta.json")
        meta_tmp.write_text(json.dumps({"key": key, "m": m, "so_bytes": so_tmp.stat().st_size}))
        os.replace(so_tmp, directory / f"{module}-{key}.so")  # library first, metadata last
        os.replace(meta_tmp, directory / f"{module}-{key}.json")
    _backend._stderr(f"handsym: compiled the {finger}{' (coupled)' if coupled else ''} "
                     f"Newton loop with {compiler.description} in "
                     f"{time.perf_counter() - t0:.1f} s (cached in {directory})")


def _load(finger: str, coupled: bool) -> NewtonKernel:
    _backend.num_threads()  # a bad $HANDSYM_NUM_THREADS first (see backend.load), no recompile
    compiler = _backend.find_compiler()
    module = f"ik_{finger}{'_coupled' if coupled else ''}"
    key = _key(finger, coupled, compiler)
    directory = _backend.cache_dir()
    try:
        return load_or_build(
            directory, module, key,
            lambda: _compile(finger, coupled, compiler, module, key, directory),
            lambda so, info: NewtonKernel(finger, coupled, so, info["m"],
                                          len(FINGERS[finger].parameters)),
            _backend._stderr)
    except LOAD_ERRORS as exc:
        raise _backend.CompileError(f"cannot build or load the compiled {finger} Newton loop "
                                    f"in {directory}: {exc}") from exc


_lock = threading.Lock()
_kernels: dict[tuple, object] = {}  # (finger, coupled) -> NewtonKernel or the CompileError
_warned: list = []


def kernel(finger: str, coupled: bool, backend: str | None = None) -> NewtonKernel | None:
    """The compiled Newton loop of (finger, coupled), or None for ``backend="vm"`` and, with
    ``"auto"``, when there is no working compiler (one warning). ``"compiled"`` raises
    :class:`~handsym.backend.CompileError` then."""
    backend = functions.check_backend(backend)
    if backend == "vm":
        return None
    k = (finger, bool(coupled))
    kern = _kernels.get(k)
    if kern is None:
        with _lock:
            kern = _kernels.get(k)
            if kern is None:
                try:
                    kern = _load(finger, bool(coupled))
                except _backend.CompileError as exc:
                    kern = exc
                _kernels[k] = kern
    if isinstance(kern, Exception):
        if backend == "compiled":
            raise kern
        if not _warned:
            _warned.append(True)
            warnings.warn(f"handsym: compiled Newton loop unavailable ({kern}); using the "
                          "CasADi path", RuntimeWarning, stacklevel=3)
        return None
    return kern


def _reset() -> None:
    with _lock:
        _kernels.clear()
        _warned.clear()


functions.RESET_HOOKS.append(_reset)
