"""The C text of one compiled-backend module: CasADi's generated code for every function of a
generated module, plus the batch wrapper that evaluates a function at N points (split over
threads for large batches). See :mod:`handsym.backend` for how it is compiled and cached.
"""

from __future__ import annotations

import importlib
import os
import re
import tempfile
from pathlib import Path

__all__ = ["WRAPPER_VERSION", "build_functions", "c_source", "soa_source"]

#: Bumped whenever the C wrapper below or the metadata format changes (part of the cache key).
WRAPPER_VERSION = 9


def build_functions(module: str) -> dict:
    """name -> casadi.Function with dense outputs (the C wrapper writes whole matrices)."""
    import casadi as ca

    mod = importlib.import_module(f"handsym._generated.{module}")
    out = {}
    for name in mod.FUNCTIONS:
        f = getattr(mod, f"build_{name}")()
        if not all(f.sparsity_out(i).is_dense() for i in range(f.n_out())):
            ins = f.sx_in() if f.is_a("SXFunction") else f.mx_in()
            f = ca.Function(name, ins, [ca.densify(o) for o in f.call(ins)],
                            f.name_in(), f.name_out())
        out[name] = f
    return out


# ---- the C wrapper ------------------------------------------------------------------------

_WRAPPER_HEAD = r"""
/* handsym batch wrapper (version %(version)d): evaluate a function at n points, inputs
   advanced by step[k] doubles per point (0: shared by every point), outputs packed. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

typedef int (*hs_fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);
/* a structure-of-arrays kernel printed by the derivation (generated/<module>_soa.c) */
typedef int (*hs_soa_fn)(const double* const*, double* const*, long long);
typedef struct {
  hs_fn f; int n_in, n_out; casadi_int sz_arg, sz_res, sz_iw, sz_w; const casadi_int* nnz_out;
  hs_soa_fn soa; casadi_int soa_in;  /* the SoA kernel (or 0) and its first input's size */
} hs_info;
/* Threads take chunks of points from a shared counter until none are left: on a machine
   whose cores are busy with other work, a fixed split would wait for the slowest half. */
#define HS_CHUNK 512
/* SoA kernels run on blocks of HS_BLOCK points, transposed into and out of the work array;
   a last, shorter block is padded with zeros, so that every point goes through the same
   (vector) instructions wherever it is in the batch. Batches below HS_SOA_MIN points, and
   batches where an input other than the first varies by point, take CasADi's code. */
#define HS_BLOCK 64
#define HS_SOA_MIN 16
#define HS_MAX_IO 16
static int hs_soa_enabled = 1;
CASADI_SYMBOL_EXPORT void handsym_set_soa(int on) { hs_soa_enabled = on; }
typedef struct {
  const hs_info* F; const casadi_real* const* in; const casadi_int* step;
  casadi_real* const* out; casadi_int n; casadi_int* next; int status, check;
} hs_job;

/* whether x[0..n) are all finite: x * 0 is 0 for finite x, NaN otherwise (four sums, so
   that the additions overlap) */
static int hs_finite(const casadi_real* x, casadi_int n) {
  double z0 = 0.0, z1 = 0.0, z2 = 0.0, z3 = 0.0;
  casadi_int j = 0;
  for (; j + 4 <= n; j += 4) {
    z0 += x[j] * 0.0; z1 += x[j + 1] * 0.0; z2 += x[j + 2] * 0.0; z3 += x[j + 3] * 0.0;
  }
  for (; j < n; ++j) z0 += x[j] * 0.0;
  return z0 + z1 + z2 + z3 == 0.0;
}

static casadi_int hs_soa_size(const hs_info* F) {
  casadi_int total = F->soa_in;
  for (int k = 0; k < F->n_out; ++k) total += F->nnz_out[k];
  return F->soa ? HS_BLOCK * total : 0;
}

static void* hs_alloc(const hs_info* F) {
  void* mem = malloc(F->sz_arg * sizeof(casadi_real*) + F->sz_res * sizeof(casadi_real*)
                     + (F->sz_iw + 1) * sizeof(casadi_int)
                     + (F->sz_w + 1 + hs_soa_size(F)) * sizeof(casadi_real));
  if (mem) memset(mem, 0, (F->sz_arg + F->sz_res) * sizeof(casadi_real*));
  return mem;
}

static int hs_range_points(const hs_info* F, void* mem, const casadi_real* const* in,
                           const casadi_int* step, casadi_real* const* out, casadi_int i0,
                           casadi_int i1) {
  const casadi_real** a = (const casadi_real**) mem;
  casadi_real** r = (casadi_real**) (a + F->sz_arg);
  casadi_int* iw = (casadi_int*) (r + F->sz_res);
  casadi_real* w = (casadi_real*) (iw + F->sz_iw + 1);
  for (casadi_int i = i0; i < i1; ++i) {
    for (int k = 0; k < F->n_in; ++k) a[k] = in[k] + i * step[k];
    for (int k = 0; k < F->n_out; ++k) r[k] = out[k] + i * F->nnz_out[k];
    if (F->f(a, r, iw, w, 0)) return 1;
  }
  return 0;
}

/* whether points [i0, i1) go through the SoA kernel */
static int hs_use_soa(const hs_info* F, const casadi_int* step, casadi_int n) {
  if (!F->soa || !hs_soa_enabled || n < HS_SOA_MIN || step[0] == 0) return 0;
  if (F->n_in > HS_MAX_IO || F->n_out > HS_MAX_IO) return 0;
  for (int k = 1; k < F->n_in; ++k) if (step[k]) return 0;
  return 1;
}

/* the kernel's own test of the angles (finite, within its range) stands for `check` until a
   block fails it */
static int hs_range_soa(const hs_info* F, void* mem, const casadi_real* const* in,
                        const casadi_int* step, casadi_real* const* out, casadi_int i0,
                        casadi_int i1, int check) {
  casadi_real* qs = (casadi_real*) ((casadi_int*) ((casadi_real**) mem + F->sz_arg + F->sz_res)
                                    + F->sz_iw + 1) + F->sz_w + 1;
  const double* a[HS_MAX_IO];
  double* r[HS_MAX_IO];
  const casadi_int m0 = F->soa_in, s0 = step[0];
  a[0] = qs;
  for (int k = 1; k < F->n_in; ++k) a[k] = in[k];
  casadi_real* at = qs + HS_BLOCK * m0;
  for (int k = 0; k < F->n_out; ++k) { r[k] = at; at += HS_BLOCK * F->nnz_out[k]; }
  for (casadi_int b = i0; b < i1; b += HS_BLOCK) {
    const casadi_int m = i1 - b < HS_BLOCK ? i1 - b : HS_BLOCK;
    const casadi_real* src = in[0] + b * s0;
    for (casadi_int i = 0; i < m; ++i)
      for (casadi_int j = 0; j < m0; ++j) qs[j * HS_BLOCK + i] = src[i * s0 + j];
    for (casadi_int j = 0; j < m0; ++j)
      for (casadi_int i = m; i < HS_BLOCK; ++i) qs[j * HS_BLOCK + i] = 0.0;
    if (F->soa(a, r, HS_BLOCK)) {  /* an angle the kernel does not take: CasADi's code */
      if (check && !hs_finite(src, m * s0)) return 3;
      if (hs_range_points(F, mem, in, step, out, b, b + m)) return 1;
      continue;
    }
    for (int k = 0; k < F->n_out; ++k) {
      const casadi_int nk = F->nnz_out[k];
      casadi_real* dst = out[k] + b * nk;
      for (casadi_int i = 0; i < m; ++i)
        for (casadi_int j = 0; j < nk; ++j) dst[i * nk + j] = r[k][j * HS_BLOCK + i];
    }
  }
  return 0;
}

/* check: 3 (and the points are left unevaluated) when the first input has a non-finite
   entry among these points */
static int hs_range(const hs_info* F, void* mem, const casadi_real* const* in,
                    const casadi_int* step, casadi_real* const* out, casadi_int i0,
                    casadi_int i1, int soa, int check) {
  if (soa) return hs_range_soa(F, mem, in, step, out, i0, i1, check);
  if (check && !hs_finite(in[0] + i0 * step[0], (i1 - i0) * step[0])) return 3;
  return hs_range_points(F, mem, in, step, out, i0, i1);
}

static int hs_run(const hs_info* F, const casadi_real* const* in, const casadi_int* step,
                  casadi_real* const* out, casadi_int i0, casadi_int i1, int check) {
  void* mem = hs_alloc(F);
  if (!mem) return 2;
  const int soa = hs_use_soa(F, step, i1 - i0);
  int status = 0;
  for (casadi_int b = i0; b < i1 && !status; b += HS_CHUNK)  /* checked while in cache */
    status = hs_range(F, mem, in, step, out, b, i1 - b < HS_CHUNK ? i1 : b + HS_CHUNK, soa,
                      check);
  free(mem);
  return status;
}

static void* hs_thread(void* p) {
  hs_job* j = (hs_job*) p;
  void* mem = hs_alloc(j->F);
  if (!mem) { j->status = 2; return 0; }
  const int soa = hs_use_soa(j->F, j->step, j->n);
  for (;;) {
    casadi_int i0 = __atomic_fetch_add(j->next, HS_CHUNK, __ATOMIC_RELAXED);
    if (i0 >= j->n) break;
    casadi_int i1 = i0 + HS_CHUNK < j->n ? i0 + HS_CHUNK : j->n;
    const int status = hs_range(j->F, mem, j->in, j->step, j->out, i0, i1, soa, j->check);
    if (status) { j->status = status; break; }
  }
  free(mem);
  return 0;
}

static casadi_int hs_offset = 16;
CASADI_SYMBOL_EXPORT void handsym_set_offset(casadi_int off) { hs_offset = off; }
/* The data pointer of a numpy array object at byte offset `off` (see _data_offset). */
CASADI_SYMBOL_EXPORT void* handsym_peek(const char* obj, casadi_int off) {
  return *(void* const*) (obj + off);
}
#define HS_PTR(p, off) ((off) ? *(void* const*) ((const char*) (p) + (off)) : (void*) (p))

#define HS_MAX_THREADS 64
static int hs_batch(const hs_info* F, const casadi_real* const* in, const casadi_int* step,
                    casadi_real* const* out, casadi_int n, int nthreads, int check) {
  if (nthreads > HS_MAX_THREADS) nthreads = HS_MAX_THREADS;
  if (nthreads <= 1 || n < 2 * HS_CHUNK) return hs_run(F, in, step, out, 0, n, check);
  hs_job jobs[HS_MAX_THREADS];
  pthread_t tid[HS_MAX_THREADS];
  int started[HS_MAX_THREADS];
  casadi_int next = 0;
  int status = 0;
  for (int t = 0; t < nthreads; ++t) {
    jobs[t].F = F; jobs[t].in = in; jobs[t].step = step; jobs[t].out = out;
    jobs[t].n = n; jobs[t].next = &next; jobs[t].status = 0; jobs[t].check = check;
  }
  for (int t = 1; t < nthreads; ++t)
    started[t] = pthread_create(&tid[t], 0, hs_thread, &jobs[t]) == 0;
  hs_thread(&jobs[0]);  /* the calling thread works too, until no chunk is left */
  for (int t = 1; t < nthreads; ++t) {
    if (started[t]) pthread_join(tid[t], 0);
    if (jobs[t].status) status = jobs[t].status;
  }
  return status ? status : jobs[0].status;
}
"""

#: The two batch entries of a function, one text: ``check`` 1 (``handsym_checked_<name>``)
#: returns 3 when the first input has a non-finite entry, 0 (``handsym_batch_<name>``) does not.
_BATCH_ENTRY = r"""CASADI_SYMBOL_EXPORT int handsym_%(entry)s_%(name)s(casadi_int n, int nthreads,
    casadi_int off, %(params)s) {
  const casadi_real* in[%(n_in)d] = {%(ins)s};
  const casadi_int step[%(n_in)d] = {%(steps)s};
  casadi_real* out[%(n_out)d] = {%(outs)s};
  return hs_batch(&hs_info_%(name)s, in, step, out, n, nthreads, %(check)d);
}"""

_WRAPPER_FUNC = r"""
static const casadi_int hs_nnz_%(name)s[%(n_out)d] = {%(nnz)s};
%(soa_decl)sstatic const hs_info hs_info_%(name)s = {%(name)s, %(n_in)d, %(n_out)d,
  %(sz_arg)d, %(sz_res)d, %(sz_iw)d, %(sz_w)d, hs_nnz_%(name)s, %(soa)s, %(soa_in)d};
%(batch)s
/* the same, but returns 3 when the first input has a non-finite entry */
%(checked)s
/* one point, arguments are numpy array objects (data pointer at hs_offset): the fewer the
   arguments, the cheaper the ctypes call */
CASADI_SYMBOL_EXPORT int handsym_one_%(name)s(%(one_params)s) {
  const casadi_real* arg[%(sz_arg)d] = {%(one_ins)s};
  casadi_real* res[%(sz_res)d] = {%(one_outs)s};
%(one_work)s
}
"""


_NULL_CHECKED_INPUT = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")


def soa_source(module: str) -> tuple[str, tuple[str, ...]]:
    """The structure-of-arrays kernels the derivation printed for ``module``
    (``generated/<module>_soa.c``, see ``derive/soa.py``): their C text and the functions
    that have one; ``("", ())`` when the module has none."""
    mod = importlib.import_module(f"handsym._generated.{module}")
    names = tuple(getattr(mod, "SOA_KERNELS", ()))
    if not names:
        return "", ()
    from importlib.resources import files

    return files("handsym._generated").joinpath(f"{module}_soa.c").read_text(), names


def c_source(module: str, functions: dict, soa: tuple[str, ...] = ()) -> tuple[str, dict]:
    """The C text of one module (CasADi's code + the wrapper) and its metadata; ``soa``: the
    functions whose structure-of-arrays kernel (``<name>_soa``) is linked in beside it."""
    import casadi as ca

    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"handsym_{module}.c", {"with_header": False})
        for f in functions.values():
            cg.add(f)
        cg.generate(tmp + os.sep)
        text = Path(tmp, f"handsym_{module}.c").read_text()
    # CasADi reads each input as `arg[i] ? arg[i][j] : 0` (a null input means zeros). The
    # wrapper always passes every input, and without the branches the compiler pairs each
    # sin(x) with its cos(x) into one sincos call (30 instead of 55 for the whole hand).
    # casadi_function() wraps the library so that CasADi too passes every input.
    text = _NULL_CHECKED_INPUT.sub(r"arg[\1][\2]", text)
    parts = [text, _WRAPPER_HEAD % {"version": WRAPPER_VERSION}]
    meta = {"module": module, "wrapper_version": WRAPPER_VERSION, "functions": {}}
    for name, f in functions.items():
        n_in, n_out = f.n_in(), f.n_out()
        params = [f"const void* a{k}, casadi_int s{k}" for k in range(n_in)]
        params += [f"void* r{k}" for k in range(n_out)]
        batch = {"name": name, "n_in": n_in, "n_out": n_out, "params": ", ".join(params),
                 "ins": ", ".join(f"HS_PTR(a{k}, off)" for k in range(n_in)),
                 "steps": ", ".join(f"s{k}" for k in range(n_in)),
                 "outs": ", ".join(f"HS_PTR(r{k}, off)" for k in range(n_out))}
        parts.append(_WRAPPER_FUNC % {
            "name": name, "n_in": n_in, "n_out": n_out,
            "batch": _BATCH_ENTRY % {**batch, "entry": "batch", "check": 0},
            "checked": _BATCH_ENTRY % {**batch, "entry": "checked", "check": 1},
            "soa_decl": (f"int {name}_soa(const double* const*, double* const*, long long);\n"
                         if name in soa else ""),
            "soa": f"{name}_soa" if name in soa else "0",
            "soa_in": f.nnz_in(0) if name in soa else 0,
            "nnz": ", ".join(str(f.nnz_out(k)) for k in range(n_out)),
            "sz_arg": f.sz_arg(), "sz_res": f.sz_res(), "sz_iw": f.sz_iw(), "sz_w": f.sz_w(),
            "one_params": ", ".join([f"const void* a{k}" for k in range(n_in)]
                                    + [f"void* r{k}" for k in range(n_out)]),
            "one_ins": ", ".join(f"HS_PTR(a{k}, hs_offset)" for k in range(n_in)),
            "one_outs": ", ".join(f"HS_PTR(r{k}, hs_offset)" for k in range(n_out)),
            "one_work": (f"  casadi_int iw[{f.sz_iw() + 1}];\n  casadi_real w[{f.sz_w() + 1}];\n"
                         f"  return {name}(arg, res, iw, w, 0);"
                         if f.sz_w() + f.sz_iw() < 32768 else  # else: heap work arrays
                         f"  const casadi_int step[{n_in}] = {{0}};\n"
                         f"  return hs_run(&hs_info_{name}, arg, step, res, 0, 1, 0);"),
        })
        meta["functions"][name] = {
            "inputs": [[f.name_in(k), f.nnz_in(k)] for k in range(n_in)],
            "outputs": [[f.name_out(k), f.size1_out(k), f.size2_out(k)] for k in range(n_out)],
            "soa": name in soa,
        }
    return "\n".join(parts), meta
