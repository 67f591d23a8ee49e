/* The MuJoCo distance query's loop per posture (handsym.collision.query._MuJoCoPath.nearest,
   whose Python loop this mirrors step for step: see its docstring for the reasoning), in C.

   Per posture MuJoCo's own functions do the geometry (mj_kinematics, mj_collision of the
   bound geoms, mj_geomDistance of the pairs that can be nearest); this file only keeps the
   bookkeeping between them out of Python: about 24 us of a 45-90 us query was the Python loop.

   Compiled once per user by handsym.collision.compiled (the system C compiler, MuJoCo's
   headers and library from its wheel); without them the Python loop runs, the same answers.
   The GIL is held throughout: a state is one query's, like the Python object it belongs to. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define HS_SLACK 1e-9   /* m: _MJ_SLACK */
#define HS_AHEAD 0.02   /* m: _MJ_AHEAD */
#define HS_FAR 1e3      /* m: _MJ_FAR */
#define HS_NPALM 4      /* the ring and small CMC angles (_PALM_JOINTS) */

typedef struct { double lb; int k; } hs_cand;

typedef struct {
  PyObject *model, *data, *error;  /* kept alive; error: the class raised (InputError) */
  mjModel* m; mjData* d;
  int nq; int* qadr;               /* the hand's joints' qpos addresses, in JOINT_NAMES order */
  int npairs, npieces;
  int *pair_h, *pair_o;            /* pair k = shape * npieces + piece: (hand geom, piece geom) */
  int ngeom; int* code;            /* a contact's pair: code[g0] + code[g1] */
  int ncov; int* covers;           /* the bound geoms, and their bodies: the margin's */
  int nbody; int* bounds_body;
  double margin;
  int palm0; double palm_far;
  int pj[HS_NPALM];                /* the palm's angles' places in q */
  int has_box; double lo[HS_NPALM], hi[HS_NPALM];
  double* palm_static; double palm_static_min;   /* per piece (or NULL) */
  int few;
  double* lbs; double palm_min; int has_key; double key[HS_NPALM];
  int has_mesh_key; double mesh_key[HS_NPALM];
  int has_levers, nchain; int *chain_len, *chain_k; double* chain_r;  /* flattened chains */
  int nsite; int* sites;           /* the palm's moving vertices' sites */
  int nu; double* upT;             /* (3, nu) row-major: the directions u */
  double* palm_low;                /* (npieces, nu) row-major */
  double* palm_fixed;              /* (nu): the fixed vertices' support */
  double* sup;                     /* (nu) scratch */
  int nrun; int *run_site, *run_len, *run_vert;  /* the palm mesh's rows from the sites' */
  int npart; int *part_a, *part_b;  /* the pieces by part: [a, b) */
  int* seen; unsigned stamp;       /* pair k asked this posture: seen[k] == stamp */
  hs_cand* cands; int ncap;
  double fromto[6];
} hs_state;

static void hs_free(PyObject* capsule) {
  hs_state* s = (hs_state*) PyCapsule_GetPointer(capsule, "handsym_nearest");
  if (!s) return;
  Py_XDECREF(s->model); Py_XDECREF(s->data); Py_XDECREF(s->error);
  free(s->qadr); free(s->pair_h); free(s->pair_o); free(s->code); free(s->covers);
  free(s->bounds_body); free(s->palm_static); free(s->lbs); free(s->chain_len);
  free(s->chain_k); free(s->chain_r); free(s->sites); free(s->upT); free(s->palm_low);
  free(s->palm_fixed); free(s->sup); free(s->run_site); free(s->run_len); free(s->run_vert);
  free(s->part_a); free(s->part_b); free(s->seen); free(s->cands);
  free(s);
}

/* A copy of a buffer of n int32 (or float64) into malloc'd memory; n < 0: any length.
   Returns 0 and sets a Python error on failure. */
static int hs_take(PyObject* obj, int is_double, Py_ssize_t want, void** out, int* n,
                   const char* name) {
  Py_buffer view;
  if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return 0;
  const char* fmt = view.format ? view.format : "B";
  int ok = is_double ? (strcmp(fmt, "d") == 0) : (strcmp(fmt, "i") == 0);
  Py_ssize_t items = view.len / (is_double ? (Py_ssize_t) sizeof(double) : (Py_ssize_t) sizeof(int));
  if (!ok || (want >= 0 && items != want)) {
    PyErr_Format(PyExc_ValueError, "%s: expected %zd %s, got format %s and %zd items", name,
                 want, is_double ? "float64" : "int32", fmt, items);
    PyBuffer_Release(&view);
    return 0;
  }
  size_t bytes = (size_t) view.len;
  *out = malloc(bytes ? bytes : 1);
  if (!*out) { PyBuffer_Release(&view); PyErr_NoMemory(); return 0; }
  memcpy(*out, view.buf, bytes);
  if (n) *n = (int) items;
  PyBuffer_Release(&view);
  return 1;
}

static void hs_set_margin_raw(hs_state* s, double margin) {
  s->margin = margin;
  for (int i = 0; i < s->ncov; i++) s->m->geom_margin[s->covers[i]] = margin;
  for (int i = 0; i < s->nbody; i++) s->m->body_margin[s->bounds_body[i]] = margin;
}

static int hs_set_margin(hs_state* s, double margin) {
  if (margin > 10.0) {
    PyErr_SetString(s->error, "no hand-object pair within 10 m");
    return 0;
  }
  hs_set_margin_raw(s, margin);
  return 1;
}

static int hs_in_box(const hs_state* s, const double* key) {
  if (!s->has_box) return 0;
  for (int i = 0; i < HS_NPALM; i++)
    if (!(s->lo[i] <= key[i] && key[i] <= s->hi[i])) return 0;
  return 1;
}

static int hs_same(const double* a, const double* b) {
  for (int i = 0; i < HS_NPALM; i++) if (a[i] != b[i]) return 0;
  return 1;
}

/* _palm_near: the palm may be nearer than best at key, from the bounds made at s->key */
static int hs_palm_near(const hs_state* s, const double* key, double best) {
  if (!s->has_key || !s->has_levers) return 1;
  double moved = 0.0;
  for (int c = 0, j = 0; c < s->nchain; c++) {
    double x = 0.0;
    for (int e = 0; e < s->chain_len[c]; e++, j++)
      x += s->chain_r[j] * fabs(key[s->chain_k[j]] - s->key[s->chain_k[j]]);
    if (x > moved) moved = x;
  }
  return s->palm_min - moved < best;
}

/* _palm: the palm's lower bound per piece into s->lbs (after mj_kinematics) */
static void hs_palm(hs_state* s, int inside) {
  int np = s->npieces, nu = s->nu;
  if (s->few) {
    for (int p = 0; p < np; p++) s->lbs[p] = inside ? s->palm_static[p] : -INFINITY;
    return;
  }
  const mjtNum* X = s->d->site_xpos;
  for (int u = 0; u < nu; u++) s->sup[u] = s->palm_fixed[u];
  for (int i = 0; i < s->nsite; i++) {
    const mjtNum* x = X + 3 * s->sites[i];
    for (int u = 0; u < nu; u++) {
      double v = x[0] * s->upT[u] + x[1] * s->upT[nu + u] + x[2] * s->upT[2 * nu + u];
      if (v > s->sup[u]) s->sup[u] = v;
    }
  }
  for (int p = 0; p < np; p++) {
    const double* low = s->palm_low + (size_t) p * nu;
    double g = -INFINITY;
    for (int u = 0; u < nu; u++) {
      double x = low[u] - s->sup[u];
      if (x > g) g = x;
    }
    if (inside && s->palm_static && s->palm_static[p] > g) g = s->palm_static[p];
    s->lbs[p] = g;
  }
}

static double hs_min(const double* x, int n) {
  double v = INFINITY;
  for (int i = 0; i < n; i++) if (x[i] < v) v = x[i];
  return v;
}

/* _palm_mesh: the palm's moving vertices (its sites) into its mesh (float32) */
static void hs_palm_mesh(hs_state* s) {
  const mjtNum* X = s->d->site_xpos;
  float* V = s->m->mesh_vert;
  for (int r = 0; r < s->nrun; r++)
    for (int i = 0; i < s->run_len[r]; i++)
      for (int c = 0; c < 3; c++)
        V[3 * (s->run_vert[r] + i) + c] = (float) X[3 * (s->run_site[r] + i) + c];
  memcpy(s->mesh_key, s->key, sizeof s->key);
  s->has_mesh_key = 1;
}

static int hs_cmp(const void* a, const void* b) {
  const hs_cand *x = (const hs_cand*) a, *y = (const hs_cand*) b;
  if (x->lb < y->lb) return -1;
  if (x->lb > y->lb) return 1;
  return (x->k > y->k) - (x->k < y->k);
}

static int hs_push(hs_state* s, int* n, double lb, int k) {
  if (*n >= s->ncap) {
    int cap = 2 * s->ncap + 64;
    hs_cand* c = (hs_cand*) realloc(s->cands, sizeof(hs_cand) * (size_t) cap);
    if (!c) { PyErr_NoMemory(); return 0; }
    s->cands = c; s->ncap = cap;
  }
  s->cands[*n].lb = lb; s->cands[*n].k = k; (*n)++;
  return 1;
}

/* nearest(state, q, witness): q (25,) float64 C-contiguous (the caller checked it). Returns
   the best distance (m) without witness; (best m, pair k, ax, ay, az, bx, by, bz) with it,
   the points in the model's frame (m). */
static PyObject* hs_nearest(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) { PyErr_SetString(PyExc_TypeError, "nearest(state, q, witness)"); return NULL; }
  hs_state* s = (hs_state*) PyCapsule_GetPointer(args[0], "handsym_nearest");
  if (!s) return NULL;
  int witness = PyObject_IsTrue(args[2]);
  if (witness < 0) return NULL;
  Py_buffer view;
  if (PyObject_GetBuffer(args[1], &view, PyBUF_C_CONTIGUOUS) < 0) return NULL;
  if (view.len != (Py_ssize_t) (sizeof(double) * (size_t) s->nq)) {
    PyBuffer_Release(&view);
    PyErr_Format(PyExc_ValueError, "q: expected %d float64", s->nq);
    return NULL;
  }
  const double* q = (const double*) view.buf;
  for (int j = 0; j < s->nq; j++)
    if (!isfinite(q[j])) {  /* MuJoCo would place the body at NaN and answer something */
      PyBuffer_Release(&view);
      PyErr_Format(s->error, "q must be finite; non-finite value at joint %d", j);
      return NULL;
    }
  mjModel* m = s->m; mjData* d = s->d;
  for (int j = 0; j < s->nq; j++) d->qpos[s->qadr[j]] = q[j];
  double key[HS_NPALM];
  for (int i = 0; i < HS_NPALM; i++) key[i] = q[s->pj[i]];
  PyBuffer_Release(&view);

  mj_kinematics(m, d);
  mjtNum* ft = witness ? s->fromto : NULL;
  double best = HS_FAR;
  int best_k = -1;
  if (++s->stamp == 0) {  /* wrapped: forget every mark */
    memset(s->seen, 0, sizeof(int) * (size_t) s->npairs);
    s->stamp = 1;
  }
  unsigned stamp = s->stamp;
  for (;;) {
    mj_collision(m, d);
    int nc = 0;
    int ncon = d->ncon;
    if (ncon) {
      const mjContact* c = d->contact;
      int i = 0;
      for (int j = 1; j < ncon; j++) if (c[j].dist < c[i].dist) i = j;
      int k = s->code[c[i].geom[0]] + s->code[c[i].geom[1]];
      if ((unsigned) s->seen[k] != stamp) {
        s->seen[k] = (int) stamp;
        double x = mj_geomDistance(m, d, s->pair_h[k], s->pair_o[k], best, ft);
        if (x < best) { best = x; best_k = k; }
      }
      double below = best + HS_SLACK;
      for (int j = 0; j < ncon; j++)
        if (c[j].dist < below &&
            !hs_push(s, &nc, c[j].dist, s->code[c[j].geom[0]] + s->code[c[j].geom[1]]))
          return NULL;
    }
    if (s->palm_far < best) {  /* the palm may be nearer: its bounds per piece */
      int inside = hs_in_box(s, key);
      if (inside && s->palm_static_min >= best) {
        /* farther than best at every posture of the box */
      } else if (!(s->has_key && hs_same(key, s->key)) && hs_palm_near(s, key, best)) {
        hs_palm(s, inside);
        memcpy(s->key, key, sizeof key);
        s->has_key = 1;
        s->palm_min = hs_min(s->lbs, s->npieces);
      }
      if (s->has_key && hs_same(key, s->key) && s->palm_min < best) {
        for (int p = 0; p < s->npart; p++) {
          int a = s->part_a[p], b = s->part_b[p];
          if (hs_min(s->lbs + a, b - a) < best)
            for (int j = a; j < b; j++)
              if (s->lbs[j] < best && !hs_push(s, &nc, s->lbs[j], s->palm0 + j)) return NULL;
        }
      }
    }
    if (nc > 1) qsort(s->cands, (size_t) nc, sizeof(hs_cand), hs_cmp);
    for (int j = 0; j < nc; j++) {
      double lb = s->cands[j].lb;
      int k = s->cands[j].k;
      if (lb - HS_SLACK >= best) break;  /* no pair farther by bound can be nearer */
      if ((unsigned) s->seen[k] == stamp) continue;
      s->seen[k] = (int) stamp;
      double cap, x;
      if (k >= s->palm0) {
        if (!(s->has_mesh_key && hs_same(s->mesh_key, s->key))) hs_palm_mesh(s);
        cap = best + HS_AHEAD;
        x = mj_geomDistance(m, d, s->pair_h[k], s->pair_o[k], cap, NULL);
        if (x > s->lbs[k - s->palm0]) {
          s->lbs[k - s->palm0] = x;
          s->palm_min = hs_min(s->lbs, s->npieces);
        }
      } else {
        cap = best;
        x = mj_geomDistance(m, d, s->pair_h[k], s->pair_o[k], cap, NULL);
      }
      if (x < best) {
        best = witness ? mj_geomDistance(m, d, s->pair_h[k], s->pair_o[k], cap, ft) : x;
        best_k = k;
      }
    }
    if (best <= s->margin) break;  /* every pair not asked is bounded beyond it */
    if (!hs_set_margin(s, best_k >= 0 ? best : 2.0 * s->margin)) return NULL;
  }
  double margin = best + 0.005 > 0.002 ? best + 0.005 : 0.002;
  if (!(0.8 * s->margin <= margin && margin <= 1.25 * s->margin))
    if (!hs_set_margin(s, margin)) return NULL;
  if (!witness) return PyFloat_FromDouble(best);
  const double* f = s->fromto;
  return Py_BuildValue("(di dddddd)", best, best_k, f[0], f[1], f[2], f[3], f[4], f[5]);
}

/* make(model, data, model_address, data_address, error, qadr, pair_h, pair_o, code, covers,
        bounds_body, margin, palm0, palm_far, pj, box, palm_static, few, levers, sites, upT,
        palm_low, palm_fixed, runs, parts) -> state
   int32 and float64 buffers, copied; box: None or (lo, hi) float64 (4,); palm_static: None
   or float64 (npieces,); levers: None or (chain_len, chain_k, chain_r); runs: (site, len,
   vert) int32; parts: (a, b) int32. */
static PyObject* hs_make(PyObject* self, PyObject* args) {
  PyObject *model, *data, *error, *qadr, *ph, *po, *code, *covers, *bodies, *pj, *box, *stat,
      *levers, *sites, *upT, *low, *fixed, *runs, *parts;
  unsigned long long maddr, daddr;
  double margin, palm_far;
  int palm0, few;
  if (!PyArg_ParseTuple(args, "OOKKOOOOOOOdidOOOpOOOOOOO", &model, &data, &maddr, &daddr,
                        &error, &qadr, &ph, &po, &code, &covers, &bodies, &margin, &palm0,
                        &palm_far, &pj, &box, &stat, &few, &levers, &sites, &upT, &low, &fixed,
                        &runs, &parts))
    return NULL;
  hs_state* s = (hs_state*) calloc(1, sizeof(hs_state));
  if (!s) return PyErr_NoMemory();
  PyObject* capsule = PyCapsule_New(s, "handsym_nearest", hs_free);
  if (!capsule) { free(s); return NULL; }
  Py_INCREF(model); s->model = model;
  Py_INCREF(data); s->data = data;
  Py_INCREF(error); s->error = error;
  s->m = (mjModel*) (uintptr_t) maddr;
  s->d = (mjData*) (uintptr_t) daddr;
  int n, npj;
  int* pjv = NULL;
  if (!hs_take(qadr, 0, -1, (void**) &s->qadr, &s->nq, "qadr")
      || !hs_take(ph, 0, -1, (void**) &s->pair_h, &s->npairs, "pair_h")
      || !hs_take(po, 0, s->npairs, (void**) &s->pair_o, NULL, "pair_o")
      || !hs_take(code, 0, -1, (void**) &s->code, &s->ngeom, "code")
      || !hs_take(covers, 0, -1, (void**) &s->covers, &s->ncov, "covers")
      || !hs_take(bodies, 0, -1, (void**) &s->bounds_body, &s->nbody, "bounds_body")
      || !hs_take(pj, 0, HS_NPALM, (void**) &pjv, &npj, "pj"))
    goto fail;
  memcpy(s->pj, pjv, sizeof s->pj);
  free(pjv);
  if (s->ngeom != s->m->ngeom) {
    PyErr_SetString(PyExc_ValueError, "code: one entry per geom of the model expected");
    goto fail;
  }
  s->npieces = s->ncov;
  s->palm0 = palm0;
  s->palm_far = palm_far;
  s->few = few;
  if (box != Py_None) {
    double *lo = NULL, *hi = NULL;
    if (!PyTuple_Check(box) || PyTuple_GET_SIZE(box) != 2) {
      PyErr_SetString(PyExc_ValueError, "box: None or (lo, hi)");
      goto fail;
    }
    if (!hs_take(PyTuple_GET_ITEM(box, 0), 1, HS_NPALM, (void**) &lo, &n, "box lo")
        || !hs_take(PyTuple_GET_ITEM(box, 1), 1, HS_NPALM, (void**) &hi, &n, "box hi")) {
      free(lo); free(hi); goto fail;
    }
    memcpy(s->lo, lo, sizeof s->lo); memcpy(s->hi, hi, sizeof s->hi);
    free(lo); free(hi);
    s->has_box = 1;
  }
  s->palm_static_min = -INFINITY;
  if (stat != Py_None) {
    if (!hs_take(stat, 1, s->npieces, (void**) &s->palm_static, NULL, "palm_static")) goto fail;
    s->palm_static_min = hs_min(s->palm_static, s->npieces);
  }
  if (s->has_box && !s->palm_static) {
    PyErr_SetString(PyExc_ValueError, "palm_static: needed with a box");
    goto fail;
  }
  if (levers != Py_None) {
    int total;
    if (!PyTuple_Check(levers) || PyTuple_GET_SIZE(levers) != 3) {
      PyErr_SetString(PyExc_ValueError, "levers: None or (chain_len, chain_k, chain_r)");
      goto fail;
    }
    if (!hs_take(PyTuple_GET_ITEM(levers, 0), 0, -1, (void**) &s->chain_len, &s->nchain,
                 "chain_len")
        || !hs_take(PyTuple_GET_ITEM(levers, 1), 0, -1, (void**) &s->chain_k, &total, "chain_k")
        || !hs_take(PyTuple_GET_ITEM(levers, 2), 1, total, (void**) &s->chain_r, NULL,
                    "chain_r"))
      goto fail;
    int sum = 0;
    for (int c = 0; c < s->nchain; c++) sum += s->chain_len[c];
    for (int j = 0; j < total; j++)
      if (s->chain_k[j] < 0 || s->chain_k[j] >= HS_NPALM) sum = -1;
    if (sum != total) {
      PyErr_SetString(PyExc_ValueError, "levers: chain lengths and angles disagree");
      goto fail;
    }
    s->has_levers = 1;
  }
  int nup;
  if (!hs_take(sites, 0, -1, (void**) &s->sites, &s->nsite, "sites")
      || !hs_take(upT, 1, -1, (void**) &s->upT, &nup, "upT"))
    goto fail;
  s->nu = nup / 3;
  if (!hs_take(low, 1, (Py_ssize_t) s->npieces * s->nu, (void**) &s->palm_low, NULL, "palm_low")
      || !hs_take(fixed, 1, s->nu, (void**) &s->palm_fixed, NULL, "palm_fixed"))
    goto fail;
  if (!PyTuple_Check(runs) || PyTuple_GET_SIZE(runs) != 3 || !PyTuple_Check(parts)
      || PyTuple_GET_SIZE(parts) != 2) {
    PyErr_SetString(PyExc_ValueError, "runs: (site, len, vert); parts: (a, b)");
    goto fail;
  }
  if (!hs_take(PyTuple_GET_ITEM(runs, 0), 0, -1, (void**) &s->run_site, &s->nrun, "run_site")
      || !hs_take(PyTuple_GET_ITEM(runs, 1), 0, s->nrun, (void**) &s->run_len, NULL, "run_len")
      || !hs_take(PyTuple_GET_ITEM(runs, 2), 0, s->nrun, (void**) &s->run_vert, NULL,
                  "run_vert")
      || !hs_take(PyTuple_GET_ITEM(parts, 0), 0, -1, (void**) &s->part_a, &s->npart, "part_a")
      || !hs_take(PyTuple_GET_ITEM(parts, 1), 0, s->npart, (void**) &s->part_b, NULL, "part_b"))
    goto fail;
  for (int j = 0; j < s->npairs; j++)
    if (s->pair_h[j] < 0 || s->pair_h[j] >= s->m->ngeom || s->pair_o[j] < 0
        || s->pair_o[j] >= s->m->ngeom) {
      PyErr_SetString(PyExc_ValueError, "pairs: geom ids of the model expected");
      goto fail;
    }
  s->lbs = (double*) calloc((size_t) s->npieces + 1, sizeof(double));
  s->sup = (double*) calloc((size_t) s->nu + 1, sizeof(double));
  s->seen = (int*) calloc((size_t) s->npairs + 1, sizeof(int));
  if (!s->lbs || !s->sup || !s->seen) { PyErr_NoMemory(); goto fail; }
  hs_set_margin_raw(s, margin);
  return capsule;
fail:
  Py_DECREF(capsule);
  return NULL;
}

static PyMethodDef hs_methods[] = {
    {"make", (PyCFunction) hs_make, METH_VARARGS, "the query's state"},
    {"nearest", (PyCFunction) (void (*)(void)) hs_nearest, METH_FASTCALL,
     "nearest(state, q, witness)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef hs_module = {PyModuleDef_HEAD_INIT, "handsym_nearest", NULL, -1,
                                       hs_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_handsym_nearest(void) { return PyModule_Create(&hs_module); }
