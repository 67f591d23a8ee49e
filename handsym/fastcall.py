"""One-posture calls in well under a microsecond: a small CPython extension calling the
compiled kernels directly.

A microsecond call is made of Python-level work (ctypes argument conversion, allocating the
output, checking the input), not of the kernel (about 0.35 µs for the whole hand). This module
compiles, once per user and Python, a generic extension (``METH_FASTCALL``, numpy's C API)
that holds a compiled function's C entry point (the very code :mod:`handsym.backend` loaded,
so the numbers are bit-identical) and, in one C call, checks the input (exactly an ndarray,
float64, native byte order, C-contiguous, the right length, every entry finite), allocates the
output and runs the kernel.

Anything else (a list, a batch, a NaN, a wrong shape) makes the entry return ``None``: the
caller then takes the general path, which converts or raises the usual clear error. So the
fast entry changes no behaviour, only the time. Without Python or numpy headers, or a
compiler, or with ``HANDSYM_FASTCALL=0``, :func:`entry` returns ``None`` and callers use the
ctypes path of :mod:`handsym.backend`.

Cache: ``fastcall-<key>`` beside the backend's libraries (same folder, lock and pruning); the
key hashes this C text, the Python ABI, numpy's version, the compiler, flags and machine.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.machinery
import importlib.util
import json
import os
import platform
import subprocess
import sys
import sysconfig
import threading
from pathlib import Path

import numpy as np

from handsym import backend as _backend
from handsym.backend_cache import key_lock

__all__ = ["entry", "batch_entry", "available"]

_SOURCE = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <stdlib.h>

typedef long long hs_int;  /* casadi_int */
typedef int (*hs_fn)(const double**, double**, hs_int*, double*, int);
#define HS_MAX 8

typedef struct {
  hs_fn f;
  int n_in, n_out, out_index, transpose, n_check;
  npy_intp dims[2];                 /* the returned array's shape */
  hs_int size[HS_MAX];              /* each input's length ... */
  hs_int full[HS_MAX], offset[HS_MAX]; /* ... or a `full` one read from `offset` (0: none) */
  int check[HS_MAX];                /* inputs checked for finiteness */
  hs_int nnz_out[HS_MAX];
  const double** arg; double** res; hs_int* iw; double* w; double* scratch;
  PyObject* owner;                  /* keeps the loaded library alive */
} hs_kernel;

static void hs_free(PyObject* capsule) {
  hs_kernel* k = (hs_kernel*) PyCapsule_GetPointer(capsule, NULL);
  if (!k) return;
  Py_XDECREF(k->owner);
  free(k->arg); free(k->res); free(k->iw); free(k->w); free(k->scratch);
  free(k);
}

/* The call: None when an input is not exactly what the kernel takes (the caller then takes
   the general path, which converts or explains). The GIL is held throughout, so the kernel's
   work arrays can be its own. */
static PyObject* hs_call(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  hs_kernel* k = (hs_kernel*) PyCapsule_GetPointer(self, NULL);
  if (!k) return NULL;
  if (nargs != k->n_in) Py_RETURN_NONE;
  const double* in[HS_MAX];
  for (int i = 0; i < k->n_in; ++i) {
    PyObject* o = args[i];
    if (!PyArray_CheckExact(o)) Py_RETURN_NONE;
    PyArrayObject* a = (PyArrayObject*) o;
    if (PyArray_NDIM(a) != 1 || PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a)
        || !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a)) Py_RETURN_NONE;
    npy_intp n = PyArray_DIM(a, 0);
    const double* data = (const double*) PyArray_DATA(a);
    if (n == k->size[i]) in[i] = data;
    else if (k->full[i] && n == k->full[i]) in[i] = data + k->offset[i];
    else Py_RETURN_NONE;
    if (k->check[i]) {
      /* x * 0 is 0 for finite x, NaN otherwise: one sum tells whether every entry is finite */
      double z = 0.0;
      for (npy_intp j = 0; j < n; ++j) z += data[j] * 0.0;
      if (z != 0.0) Py_RETURN_NONE;
    }
  }
  PyObject* out = PyArray_EMPTY(2, k->dims, NPY_DOUBLE, k->transpose ? 0 : 1);
  if (!out) return NULL;
  /* only now into the shared work arrays: allocating may run Python code (a finalizer) that
     calls this kernel again */
  for (int i = 0; i < k->n_in; ++i) k->arg[i] = in[i];
  k->res[k->out_index] = (double*) PyArray_DATA((PyArrayObject*) out);
  if (k->f(k->arg, k->res, k->iw, k->w, 0)) {
    Py_DECREF(out);
    PyErr_SetString(PyExc_RuntimeError, "a compiled handsym kernel failed");
    return NULL;
  }
  return out;
}

static PyMethodDef hs_call_def = {"handsym_fast_entry", (PyCFunction)(void(*)(void)) hs_call,
                                  METH_FASTCALL, "a compiled handsym kernel (see fastcall.py)"};

static int hs_ints(PyObject* seq, hs_int* out, int n) {
  if (!PyTuple_Check(seq) || PyTuple_GET_SIZE(seq) != n) return -1;
  for (int i = 0; i < n; ++i) {
    out[i] = PyLong_AsLongLong(PyTuple_GET_ITEM(seq, i));
    if (out[i] == -1 && PyErr_Occurred()) return -1;
  }
  return 0;
}

/* make(fn_address, sizes, fulls, offsets, checks, nnz_out, out_index, rows, cols, transpose,
        sz_arg, sz_res, sz_iw, sz_w, owner) -> the entry */
static PyObject* hs_make(PyObject* mod, PyObject* args) {
  unsigned long long addr; PyObject *sizes, *fulls, *offsets, *checks, *nnz, *owner;
  int out_index, transpose; long long rows, cols, sz_arg, sz_res, sz_iw, sz_w;
  if (!PyArg_ParseTuple(args, "KOOOOOiLLpLLLLO", &addr, &sizes, &fulls, &offsets, &checks,
                        &nnz, &out_index, &rows, &cols, &transpose, &sz_arg, &sz_res, &sz_iw,
                        &sz_w, &owner)) return NULL;
  if (!PyTuple_Check(sizes) || !PyTuple_Check(nnz)) {
    PyErr_SetString(PyExc_TypeError, "sizes and nnz_out must be tuples"); return NULL;
  }
  int n_in = (int) PyTuple_GET_SIZE(sizes), n_out = (int) PyTuple_GET_SIZE(nnz);
  if (n_in > HS_MAX || n_out > HS_MAX || out_index < 0 || out_index >= n_out
      || sz_arg < n_in || sz_res < n_out) {
    PyErr_SetString(PyExc_ValueError, "bad kernel description"); return NULL;
  }
  hs_kernel* k = (hs_kernel*) calloc(1, sizeof(hs_kernel));
  if (!k) return PyErr_NoMemory();
  hs_int chk[HS_MAX];
  k->f = (hs_fn) (uintptr_t) addr; k->n_in = n_in; k->n_out = n_out;
  k->out_index = out_index; k->transpose = transpose;
  k->dims[0] = transpose ? cols : rows; k->dims[1] = transpose ? rows : cols;
  if (hs_ints(sizes, k->size, n_in) || hs_ints(fulls, k->full, n_in)
      || hs_ints(offsets, k->offset, n_in) || hs_ints(checks, chk, n_in)
      || hs_ints(nnz, k->nnz_out, n_out)) {
    free(k);
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "bad kernel description");
    return NULL;
  }
  hs_int total = 0;
  for (int i = 0; i < n_in; ++i) k->check[i] = chk[i] != 0;
  for (int i = 0; i < n_out; ++i) if (i != out_index) total += k->nnz_out[i];
  k->arg = (const double**) calloc(sz_arg, sizeof(double*));
  k->res = (double**) calloc(sz_res, sizeof(double*));
  k->iw = (hs_int*) calloc(sz_iw + 1, sizeof(hs_int));
  k->w = (double*) calloc(sz_w + 1, sizeof(double));
  k->scratch = (double*) calloc(total + 1, sizeof(double));  /* the outputs not returned */
  if (!k->arg || !k->res || !k->iw || !k->w || !k->scratch) {
    free(k->arg); free(k->res); free(k->iw); free(k->w); free(k->scratch); free(k);
    return PyErr_NoMemory();
  }
  for (int i = 0, at = 0; i < n_out; ++i)
    if (i != out_index) { k->res[i] = k->scratch + at; at += (int) k->nnz_out[i]; }
  Py_INCREF(owner); k->owner = owner;
  PyObject* capsule = PyCapsule_New(k, NULL, hs_free);
  if (!capsule) { Py_DECREF(owner); free(k); return NULL; }
  PyObject* fn = PyCFunction_New(&hs_call_def, capsule);
  Py_DECREF(capsule);
  return fn;
}

static PyMethodDef hs_methods[] = {
  {"make", hs_make, METH_VARARGS, "make a fast entry for one compiled kernel"},
  {NULL, NULL, 0, NULL}};
static struct PyModuleDef hs_module = {PyModuleDef_HEAD_INIT, "handsym_fastcall",
                                       "handsym's fast one-posture entries", -1, hs_methods};
PyMODINIT_FUNC PyInit_handsym_fastcall(void) {
  import_array();
  return PyModule_Create(&hs_module);
}
"""

_MODULE = "fastcall"
_lock = threading.Lock()
_ext: list = []  # [the loaded extension module or None]
_entries: dict[tuple, object] = {}


def _key(compiler: _backend.Compiler, includes: list[str]) -> str:
    h = hashlib.sha256()
    for part in (_SOURCE, sys.version, sysconfig.get_config_var("EXT_SUFFIX") or "",
                 f"numpy {np.__version__}", " ".join(includes),
                 "cc " + " ".join(compiler.command), compiler.version,
                 "flags " + " ".join(compiler.flags), sys.platform, platform.machine()):
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:20]


def _includes() -> list[str]:
    return [sysconfig.get_paths()["include"], np.get_include()]


def _build(directory: Path, key: str, compiler: _backend.Compiler, includes) -> None:
    _backend.build_extension(directory, _MODULE, key, _SOURCE, compiler, includes,
                             "the fast entries")


def _load_extension():
    """The compiled extension module, or None (why not is not an error: callers fall back)."""
    if os.environ.get("HANDSYM_FASTCALL", "1") == "0":
        return None
    try:
        includes = _includes()
        if not all(Path(d, h).exists() for d, h in zip(includes, ("Python.h",
                                                                    "numpy/arrayobject.h"))):
            return None
        compiler = _backend.find_compiler()
        key = _key(compiler, includes)
        directory = _backend.cache_dir()
        directory.mkdir(parents=True, exist_ok=True)
        so, meta = directory / f"{_MODULE}-{key}.so", directory / f"{_MODULE}-{key}.json"
        with key_lock(directory, _MODULE, key):
            built = False
            if not (so.exists() and meta.exists()
                    and json.loads(meta.read_text())["so_bytes"] == so.stat().st_size):
                _build(directory, key, compiler, includes)
                built = True
            loader = importlib.machinery.ExtensionFileLoader("handsym_fastcall", str(so))
            spec = importlib.util.spec_from_file_location("handsym_fastcall", so, loader=loader)
            mod = importlib.util.module_from_spec(spec)
            loader.exec_module(mod)
        if built:
            _backend.prune(directory, _MODULE, keep=key)
        return mod
    except (_backend.CompileError, OSError, ImportError, ValueError, KeyError,
            subprocess.TimeoutExpired):
        return None


def available() -> bool:
    """Whether the fast entries work here (compiled extension loaded)."""
    with _lock:
        if not _ext:
            _ext.append(_load_extension())
        return _ext[0] is not None


def entry(name: str, backend: str | None = None, *, output: int = 0, transpose: bool = False,
          full: tuple[int, int] | None = None, check: tuple[int, ...] = (0,)):
    """A fast callable ``f(x0, x1, ...)`` for one point of the compiled function ``name``, or
    ``None`` when there is none (the VM backend, no compiler or headers).

    ``f`` returns output ``output`` as a new (rows, cols) array (Fortran order: CasADi's
    layout), or its transpose (cols, rows) C-ordered when ``transpose``; or ``None`` when an
    input is not a C-contiguous float64 1-D ndarray of the function's input length, or has a
    non-finite entry among the inputs ``check``. ``full = (length, offset)``: input 0 may
    also have that length and is then read from ``offset`` (a finger's angles inside all 25).
    """
    from handsym import functions

    k = (name, backend, output, transpose, full, check)
    if k in _entries:
        return _entries[k]
    fn = None
    if functions.check_backend(backend) != "vm" and available():
        f = functions.evaluator(name, backend)
        if isinstance(f, _backend.CompiledFunction):
            lib = functions._compiled_module(functions._module_of(name))
            addr = ctypes.cast(getattr(lib._lib, name), ctypes.c_void_p).value
            work = getattr(lib._lib, f"{name}_work")
            sz = [ctypes.c_longlong() for _ in range(4)]
            work.argtypes = [ctypes.POINTER(ctypes.c_longlong)] * 4
            work.restype = ctypes.c_int
            if work(*sz) == 0:
                fulls, offsets = [0] * f.n_in, [0] * f.n_in
                if full is not None:
                    fulls[0], offsets[0] = full
                rows, cols = f.output_shapes[output]
                fn = _ext[0].make(addr, f.input_sizes, tuple(fulls), tuple(offsets),
                                  tuple(int(i in check) for i in range(f.n_in)),
                                  tuple(r * c for r, c in f.output_shapes), output, rows,
                                  cols, transpose, *(s.value for s in sz), lib)
    _entries[k] = fn
    return fn


def batch_entry(name: str, backend: str | None = None):
    """``f(X, *shared)``: the compiled ``name`` for a batch X (N, n_0) of float64 rows, its
    other inputs shared, checking in C that X is finite
    (:meth:`~handsym.backend.CompiledFunction.checked_batch`); ``None`` from ``f`` means: take
    the general path. ``None`` instead of ``f`` on the VM backend."""
    from handsym import functions

    if functions.check_backend(backend) == "vm":
        return None
    f = functions.evaluator(name, backend)
    return f.checked_batch if isinstance(f, _backend.CompiledFunction) else None


def _reset() -> None:
    """Forget the extension and the entries (tests change the environment)."""
    with _lock:
        _ext.clear()
        _entries.clear()


def _forget_entries() -> None:
    # the entries point into libraries that handsym.functions has just forgotten
    with _lock:
        _entries.clear()


def _register_reset() -> None:
    from handsym import functions

    functions.RESET_HOOKS.append(_forget_entries)


_register_reset()
