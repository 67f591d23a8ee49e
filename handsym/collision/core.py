"""Colliders and their signed distances through coal (see :mod:`handsym.collision`):
:class:`Distance`, :class:`Collider`, the per-pair query (convex GJK/EPA, a mesh's BVH and its
own signed distance inside). Millimetres, one frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np

from handsym.errors import InputError

__all__ = ["Distance", "Collider"]


_REQUEST = coal.DistanceRequest()


@dataclass(frozen=True)
class Distance:
    """The signed distance between two shapes (mm) with witness points and normal.

    ``distance < 0`` is penetration. ``normal`` (3,) is a unit vector from a toward b.
    """

    shape_a: str
    shape_b: str
    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray


def _distance(shape_a, shape_b, distance, point_a, point_b, normal) -> Distance:
    """A :class:`Distance` made without the frozen dataclass's ``__init__`` (a guarded
    ``object.__setattr__`` per field, about half of a prepared query's bookkeeping after its
    C calls): the same fields, for :class:`HandObjectQuery`'s per-posture answer."""
    out = object.__new__(Distance)
    out.__dict__.update(shape_a=shape_a, shape_b=shape_b, distance=distance, point_a=point_a,
                        point_b=point_b, normal=normal)
    return out


@dataclass(frozen=True)
class _Piece:
    geometry: object  # a convex coal geometry, or the BVH of a mesh
    transform: object  # coal.Transform3s, world_T_piece
    center: np.ndarray  # (3,) world: centre of a ball bounding the piece
    radius: float  # of that ball (inf for a half-space)
    #: a hand shape's points (k, 3) and their radius: the shape is the points swept by that
    #: ball (a capsule's axis; the palm's vertices with radius 0, the hull's), for the depth
    #: into a mesh
    samples: tuple | None = None
    #: a mesh piece: (MeshSolid, world_R_local, world_t_local)
    mesh: tuple | None = None


@dataclass(frozen=True)
class _Shape:
    """A named shape: one convex piece, or several (a torus, a mesh's convex decomposition);
    its signed distance is the smallest over its pieces."""

    name: str
    pieces: tuple


class Collider:
    """Named, placed coal geometries in one frame (mm). See the module docstring."""

    def __init__(self, shapes):
        self._shapes = tuple(shapes)
        self._index = {s.name: k for k, s in enumerate(self._shapes)}
        self._pieces = [p for s in self._shapes for p in s.pieces]
        self._owner = np.array([k for k, s in enumerate(self._shapes) for _ in s.pieces])
        self._centers = np.array([p.center for p in self._pieces], dtype=float).reshape(-1, 3)
        self._radii = np.array([p.radius for p in self._pieces], dtype=float)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self._shapes)

    def _k(self, name) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise InputError(f"unknown shape {name!r}; valid: {', '.join(self.names)}") from None

    def _gaps(self, other: Collider) -> np.ndarray:
        """Lower bounds (Pa, Pb) of the distances between pieces: bounding balls' gaps."""
        d = self._centers[:, None, :] - other._centers[None, :, :]
        with np.errstate(invalid="ignore"):  # a half-space's infinite radius
            g = np.sqrt((d * d).sum(-1)) - self._radii[:, None] - other._radii[None, :]
        return np.where(np.isnan(g), -np.inf, g)

    def _pair_mask(self, other: Collider, pairs) -> np.ndarray:
        if pairs is None:
            return np.ones((len(self._pieces), len(other._pieces)), dtype=bool)
        allowed = np.zeros((len(self._shapes), len(other._shapes)), dtype=bool)
        for a, b in pairs:
            allowed[self._k(a), other._k(b)] = True
        return allowed[self._owner][:, other._owner]

    def distances(self, other: Collider, pairs=None) -> list[Distance]:
        """One :class:`Distance` per pair: every (shape of self, shape of other), or the
        ``pairs`` of names given, in that order."""
        if pairs is None:
            pairs = [(a.name, b.name) for a in self._shapes for b in other._shapes]
        gaps = self._gaps(other)
        start_a = np.searchsorted(self._owner, np.arange(len(self._shapes) + 1))
        start_b = np.searchsorted(other._owner, np.arange(len(other._shapes) + 1))
        out = []
        for a, b in pairs:
            ka, kb = self._k(a), other._k(b)
            ia, ib = range(start_a[ka], start_a[ka + 1]), range(start_b[kb], start_b[kb + 1])
            if len(ia) * len(ib) == 1:
                out.append(_witness(a, b, self._pieces[ia[0]], other._pieces[ib[0]]))
                continue
            g = gaps[ia.start:ia.stop, ib.start:ib.stop]
            best, best_d = None, np.inf
            for flat in np.argsort(g, axis=None):
                i, j = divmod(int(flat), g.shape[1])
                if g[i, j] >= best_d:
                    break
                d = _piece_distance(self._pieces[ia[i]], other._pieces[ib[j]])
                if d < best_d:
                    best, best_d = (ia[i], ib[j]), d
            out.append(_witness(a, b, self._pieces[best[0]], other._pieces[best[1]]))
        return out

    def smallest(self, other: Collider, pairs, offsets=None) -> float:
        """min over ``pairs`` of (signed distance + offset) in mm, without witness points:
        pairs whose bounding balls are farther apart than the best value so far are skipped
        (the fast path of a clearance test; ``offsets`` (len(pairs),) default 0)."""
        if not len(pairs):
            return np.inf
        off = np.zeros(len(pairs)) if offsets is None else np.asarray(offsets, dtype=float)
        gaps = self._gaps(other)
        start_a = np.searchsorted(self._owner, np.arange(len(self._shapes) + 1))
        start_b = np.searchsorted(other._owner, np.arange(len(other._shapes) + 1))
        spans = [(range(start_a[self._k(a)], start_a[self._k(a) + 1]),
                  range(start_b[other._k(b)], start_b[other._k(b) + 1])) for a, b in pairs]
        lb = np.array([gaps[ia.start:ia.stop, ib.start:ib.stop].min() for ia, ib in spans]) + off
        best = np.inf
        for k in np.argsort(lb):
            if lb[k] >= best:
                break
            ia, ib = spans[k]
            for i in ia:
                for j in ib:
                    if gaps[i, j] + off[k] < best:
                        best = min(best, _piece_distance(self._pieces[i], other._pieces[j])
                                   + off[k])
        return float(best)

    def closest(self, other: Collider, pairs=None) -> Distance:
        """The pair with the smallest signed distance (the deepest penetration if any).

        Faster than ``min(distances(...))``: pieces whose bounding balls are farther apart
        than the best distance found are skipped."""
        gaps = np.where(self._pair_mask(other, pairs), self._gaps(other), np.inf)
        nb = gaps.shape[1]
        best, best_d = None, np.inf
        for flat in np.argsort(gaps, axis=None):
            i, j = divmod(int(flat), nb)
            if gaps[i, j] >= best_d:
                break
            d = _piece_distance(self._pieces[i], other._pieces[j])
            if d < best_d:
                best, best_d = (i, j), d
        if best is None:
            raise InputError("no pair of shapes to compare")
        i, j = best
        return _witness(self._shapes[self._owner[i]].name, other._shapes[other._owner[j]].name,
                        self._pieces[i], other._pieces[j])


_FUNCTORS: dict = {}


def _functor(g1, g2):
    key = (id(g1), id(g2))
    f = _FUNCTORS.get(key)
    if f is None or f[0] is not g1 or f[1] is not g2:
        if len(_FUNCTORS) > 8192:
            _FUNCTORS.clear()
        f = _FUNCTORS[key] = (g1, g2, coal.ComputeDistance(g1, g2))
    return f[2]


_RESULT = coal.DistanceResult()


def _piece_distance(a: _Piece, b: _Piece) -> float:
    if a.mesh is not None or b.mesh is not None:
        return _query(a, b)[0]
    _RESULT.clear()
    return _functor(a.geometry, b.geometry)(a.transform, b.transform, _REQUEST, _RESULT)


def _witness(na, nb, a: _Piece, b: _Piece) -> Distance:
    d, p1, p2, n = _query(a, b)
    return Distance(na, nb, float(d), p1, p2, n)


def _query(a: _Piece, b: _Piece):
    """Signed distance, witness points and normal (a toward b) of two pieces."""
    if a.mesh is not None and b.mesh is None:
        d, p2, p1, n = _query(b, a)
        return d, p1, p2, -n
    res = coal.DistanceResult()
    d = _functor(a.geometry, b.geometry)(a.transform, b.transform, _REQUEST, res)
    p1, p2, n = np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()), \
        np.array(res.normal)
    if b.mesh is None:
        return d, p1, p2, n
    if a.samples is None:
        raise InputError("a mesh's signed distance is measured to the hand's shapes and to "
                         "spheres only (their points and radius say how deep they are in it)")
    # A BVH is a surface to coal: clear of it, coal's distance is exact, but whether a is
    # outside or inside, and how deep it is once the surfaces cross, the mesh's own signed
    # distance says (exact: see MeshSolid.signed_distance).
    solid, R, t = b.mesh
    if d > 0:  # apart: outside (the usual case, one face normal tells) or wholly inside
        face_n = R @ solid.surface.face_normals[res.b2]
        if (p1 - p2) @ face_n > -0.5 * d or solid._local_sdf(((p1 - t) @ R)[None])[0] >= 0:
            return d, p1, p2, n
    pts, r = a.samples
    if r == 0.0:  # the palm: its vertices and the midpoints between them
        pts = _palm_samples(pts)
    sdf, face, _ = solid._distance.query((pts - t) @ R)
    sdf = np.minimum(sdf, r + 10.0)  # only the deepest point counts
    k = int(np.argmin(sdf))
    outward = R @ solid._distance.face_normals[face[k]]  # the face nearest a's deepest point
    depth = float(sdf[k] - r)
    if d > 0:  # wholly inside (no surface crossing): at least that deep
        depth = min(depth, -d)
    return depth, pts[k] - r * outward, pts[k] - sdf[k] * outward, -outward


def _transform(R, t):
    return coal.Transform3s(np.ascontiguousarray(R, dtype=float),
                            np.ascontiguousarray(t, dtype=float))


_IDENTITY = coal.Transform3s()
_PAIRS: dict = {}


def _palm_samples(verts: np.ndarray) -> np.ndarray:
    """The palm's vertices and the midpoints of every pair of them (points of the hull,
    spaced about half a vertex spacing), for its depth into a mesh."""
    ij = _PAIRS.get(len(verts))
    if ij is None:
        ij = _PAIRS[len(verts)] = np.triu_indices(len(verts), 1)
    return np.concatenate([verts, (verts[ij[0]] + verts[ij[1]]) / 2])
