"""One hand against one object, prepared once and queried per posture (see
:mod:`handsym.collision`): the nearest pair from one MuJoCo model of the body and the object
(objects of primitives), or from coal per body shape (every object, meshes included).

``engine="mujoco"`` (the default for objects of primitives): one MuJoCo model of the hand's
exported body (:func:`handsym.export.mjcf`: the same capsules and palm) and the object's pieces;
per posture ``mj_kinematics`` places the body, ``mj_collision`` of the capsules against geoms
that contain the pieces gives lower bounds of the pairs' distances in C, and
``mj_geomDistance`` measures only the pairs whose bound is below the best so far, nearest
bound first, each capped at that best (:class:`_MuJoCoPath`); 20-30 times faster than coal's
path below, 40-100 times with the loop between those calls compiled (``_nearest.c``, by
:mod:`handsym.collision.compiled`; its Python loop, the same answers to the bit, where no C
compiler is). It equals the per-pair path to ~6e-5 mm, shape names included
(``tests/test_collision_query.py``, the palm and the fixed metacarpals nearest too).

``engine="coal"`` (and every mesh part): the coal collision objects of the body's capsules and
palm and coal's broadphase manager (``DynamicAABBTreeCollisionManager``) over the object's
pieces are built once; per posture the capsule end points come from the generated frames in one
pass, and coal is asked only about the shapes that can be nearest.

The answer equals :meth:`Collider.closest` of ``hand_collider(hand, q)`` against
``object_collider(obj, pose)`` (``tests/test_collision_query.py``: over random postures, to
1e-3 mm, EPA's tolerance): shapes are taken in order of a lower bound of their distance (each
capsule's axis segment to each piece's bounding ball, and to a mesh piece the mesh's signed
distance at the axis samples; the palm's bounding ball). When a bound
is negative, every shape is placed and collided with the object in one broadphase call whose
contacts carry coal's EPA depths, the deepest of which is the answer (its shape found among the
overlapping ones); when all are apart, each candidate shape is one broadphase distance call
over the object's pieces, until the next bound exceeds the best. A mesh part goes through the
per-pair path (its own signed distance decides inside; a BVH is a surface). coal's
manager-against-manager *distance* with the default callback was tried for the clear case and
missed the nearest pair (9.57 mm found, 0.11 mm true, on the ball at HL 190), so it is not used.
"""

from __future__ import annotations

import math
import operator
from typing import TYPE_CHECKING

import coal
import numpy as np

from handsym import body as _body
from handsym import functions
from handsym.arrays import FINGER_SLICES, as_rigid_transform
from handsym.collision.core import (
    Collider,
    Distance,
    _distance,
    _Piece,
    _piece_distance,
    _Shape,
    _transform,
)
from handsym.collision.hand import _AXIS_STEPS, _hand_capsules, _palm_convex
from handsym.collision.objects import object_collider
from handsym.errors import InputError
from handsym.model import FINGER_NAMES, FINGERS, JOINT_NAMES

if TYPE_CHECKING:
    from handsym.hand import Hand

__all__ = ["HandObjectQuery", "ENGINES"]

#: ``HandObjectQuery(engine=...)``: "mujoco" (primitives: one MuJoCo model of the hand's body
#: and the object), "coal" (the per-shape path, and every mesh), "auto" (mujoco unless a part
#: is a mesh)
ENGINES = ("auto", "mujoco", "coal")

#: the joints that move the palm's hull in the wrist frame (the ring and small CMC: the arch)
_PALM_JOINTS = np.array([k for k, n in enumerate(JOINT_NAMES)
                         if n.startswith(("ring_cmc", "small_cmc"))])


def _rows():
    """Per capsule of :func:`handsym.body.shape_names`: (frame index of p0, of p1) into the
    stacked frames of all fingers, or (-1, base index) for a fixed metacarpal."""
    out, start = [], 0
    for f in FINGER_NAMES:
        if f in _body.FIXED_METACARPALS:
            out.append((-1, start))
        for k, row in enumerate(FINGERS[f].dh, start=1):
            if row.a is not None:
                out.append((start + k - 1, start + k))
        start += len(FINGERS[f].dh) + 1
    return np.array(out)


_ROWS = _rows()
#: where the per-pair path samples a capsule's axis, as fractions from p0 to p1
_AXIS_FRACTIONS = (_AXIS_STEPS + 1.0) / 2.0
_Q_SHAPE = (len(JOINT_NAMES),)
#: q -> the palm's joint angles as a tuple (a dictionary key, without numpy's indexing)
_PALM_ANGLES = operator.itemgetter(*_PALM_JOINTS.tolist())
_MIRROR = np.array([-1.0, 1.0, 1.0])
#: mm: how near the per-pair depth of a shape must be to the deepest contact's to be it
_MATCH = 1e-3


class _Rotations:
    """``R[k]``: the rotation (3, 3) taking z to capsule k's axis ``d[k]`` (length
    ``length[k]``) or its opposite (a capsule is symmetric end to end), computed when asked
    (a query needs the few capsules near the object): the rotation about z x d (Rodrigues),
    regular while d's z component is >= 0."""

    __slots__ = ("_d", "_length", "_done")

    def __init__(self, d, length):
        self._d, self._length, self._done = d, length, {}

    def __getitem__(self, k):
        R = self._done.get(k)
        if R is None:
            x, y, z = (self._d[k] / self._length[k]).tolist()
            if z < 0.0:
                x, y, z = -x, -y, -z
            vx, vy, c = -y, x, z
            f = 1.0 / (1.0 + c)
            R = self._done[k] = np.array([[1.0 - f * vy * vy, f * vx * vy, vy],
                                          [f * vx * vy, 1.0 - f * vx * vx, -vx],
                                          [-vy, vx, c]])
        return R

    def all(self) -> np.ndarray:
        """Every rotation (n, 3, 3) at once (the same formula, vectorised)."""
        z = self._d / self._length[:, None]
        z = z * np.where(z[:, 2:] < 0.0, -1.0, 1.0)
        vx, vy, c = -z[:, 1], z[:, 0], z[:, 2]
        f = 1.0 / (1.0 + c)
        fxy = f * vx * vy
        return np.stack([1.0 - f * vy * vy, fxy, vy, fxy, 1.0 - f * vx * vx, -vx, -vy, vx, c],
                        axis=1).reshape(-1, 3, 3)


class HandObjectQuery:
    """The nearest pair (signed distance, witness points, normal) between ``hand``'s body and
    ``obj`` per posture, with the colliders built once (mm, the hand's world frame; the object
    placed by ``pose``, ``world_T_object``, default the identity).

    ``query.closest(q)`` (q (25,) rad) returns the :class:`Distance` that
    ``hand_collider(hand, q).closest(object_collider(obj, pose))`` returns (shape names, the
    distance to 1e-6 mm). The hand's wrist pose is read when the query is built."""

    def __init__(self, hand: Hand, obj, pose=None, engine: str = "auto"):
        if engine not in ENGINES:
            raise InputError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
        self._hand = hand
        self._target = object_collider(obj, pose)
        self._mesh = any(p.mesh is not None for p in self._target._pieces)
        if self._mesh and engine == "mujoco":
            raise InputError("engine='mujoco' takes primitives only: a mesh part's inside is "
                             "its own signed distance (engine='coal')")
        kinds = {part.shape.kind for part in obj.parts.values()}
        if engine == "mujoco" and not kinds <= _MJ_KINDS:
            raise InputError(f"engine='mujoco' has no geometry for {sorted(kinds - _MJ_KINDS)}")
        self.engine = "mujoco" if engine == "mujoco" or (engine == "auto" and
                                                         kinds <= _MJ_KINDS) else "coal"
        self._caps = _hand_capsules(hand)
        self._half = np.array([c.halfLength for c in self._caps])
        self._radius = np.array([c.radius for c in self._caps])
        self._names = _body.shape_names()
        self._shape_names = list(self._names) + ["palm"]  # by the query's shape index
        W = np.asarray(hand.wrist_pose, dtype=float)
        self._W = W
        self._palm_T = _transform(W[:3, :3], W[:3, 3])
        self._params = [hand.model.parameters[f] for f in FINGER_NAMES]
        # the fixed metacarpals' end points (wrist frame): their base frames do not move
        frames = hand.frames(hand.neutral_posture)
        p0, p1, _ = _body.segment_arrays(hand.model, frames)
        # rows of the stacked world positions (the frames' origins, then the fixed
        # metacarpals' two ends) each capsule runs between
        K = int(_ROWS.max()) + 1
        fixed = [k for k, (i0, _) in enumerate(_ROWS) if i0 < 0]
        W3, w = W[:3, :3], W[:3, 3]
        self._fixed_world = np.array([x @ W3.T + w for k in fixed for x in (p0[k], p1[k])])
        self._i0, self._i1 = _ROWS[:, 0].copy(), _ROWS[:, 1].copy()
        for j, k in enumerate(fixed):
            self._i0[k], self._i1[k] = K + 2 * j, K + 2 * j + 1
        self._length = 2.0 * self._half
        self._reach = self._half + self._radius
        self._hand_objs = [coal.CollisionObject(c, _transform(np.eye(3), np.zeros(3)))
                           for c in self._caps]
        self._palm_key = None
        self._palm_obj = coal.CollisionObject(self._palm_geometry(hand.neutral_posture),
                                              self._palm_T)
        self._palm_set = self._palm_key
        self._hands = coal.DynamicAABBTreeCollisionManager()
        for o in self._hand_objs + [self._palm_obj]:
            o.computeAABB()
            self._hands.registerObject(o)
        self._hands.setup()
        self._objects = coal.DynamicAABBTreeCollisionManager()
        self._object_objs = [coal.CollisionObject(p.geometry, p.transform)
                             for p in self._target._pieces]
        for o in self._object_objs:
            o.computeAABB()
            self._objects.registerObject(o)
        self._objects.setup()
        # mesh pieces (index, (MeshSolid, world_R_local, world_t_local)) and, per capsule,
        # half its axis samples' spacing, its radius and a rounding slack (mm)
        self._meshes = [(j, p.mesh) for j, p in enumerate(self._target._pieces)
                        if p.mesh is not None]
        self._mesh_slack = self._half / (len(_AXIS_STEPS) - 1) + self._radius + 1e-6
        self._mj = None
        if self.engine == "mujoco":
            W_obj = np.eye(4) if pose is None else np.asarray(as_rigid_transform(pose, "pose"))
            self._mj = _MuJoCoPath(hand, obj, W_obj, self._palm_world, self._target)

    def _palm_world(self, q):
        """The palm's hull vertices (k, 3) mm, world, of posture ``q``."""
        frames = self._hand.frames(q)
        p0, p1, nrm = _body.segment_arrays(self._hand.model, frames)
        verts = _body.palm_vertices(self._hand.model, p0, p1, nrm, frames["thumb"][0, :3, 3])
        return verts @ self._W[:3, :3].T + self._W[:3, 3]

    def _palm_geometry(self, q):
        """The palm's hull of posture ``q`` and its world vertices, centre, bounding radius
        and lower bound of its distance to the object, rebuilt only when the ring or small
        CMC angles change (the index and middle metacarpals are fixed)."""
        key = np.asarray(q, dtype=float)[_PALM_JOINTS].tobytes()
        if key != self._palm_key:
            frames = self._hand.frames(q)
            p0, p1, nrm = _body.segment_arrays(self._hand.model, frames)
            verts = _body.palm_vertices(self._hand.model, p0, p1, nrm, frames["thumb"][0, :3, 3])
            verts = verts @ self._W[:3, :3].T + self._W[:3, 3]
            c = verts.mean(0)
            r = float(np.linalg.norm(verts - c, axis=1).max())
            t = self._target
            with np.errstate(invalid="ignore"):
                self._palm_gaps = np.linalg.norm(t._centers - c, axis=1) - r - t._radii
            lb = float(self._palm_gaps.min())
            self._palm_key = key
            self._palm_cv = _palm_convex((verts - self._W[:3, 3]) @ self._W[:3, :3])
            self._palm = (verts, c, r, lb)
        return self._palm_cv

    def _segments(self, q):
        """Capsule end points p0, p1 (n, 3) of posture ``q`` in the world frame."""
        F = [functions.evaluate(f"{f}_frames", q[FINGER_SLICES[f]], p)[0]
             for f, p in zip(FINGER_NAMES, self._params)]
        # each (4, 4k), column-major 4x4 blocks side by side: the origins are the columns
        # 4j + 3 of rows 0..2
        pos = np.concatenate([M[:3, 3::4] for M in F], axis=1).T
        if self._hand.side == "left":
            pos = pos * _MIRROR
        P = np.concatenate([pos @ self._W[:3, :3].T + self._W[:3, 3], self._fixed_world])
        return P[self._i0], P[self._i1]

    def _pose(self, q):
        """Capsule rotations R (``R[k]``, 3 × 3), centres (n, 3), the lower bounds (n, m) of each
        capsule's distance to each object piece (bounding balls) and the palm's bound."""
        q = np.asarray(q, dtype=float)
        if q.shape != (len(JOINT_NAMES),):
            raise InputError(f"q must have shape ({len(JOINT_NAMES)},), got {q.shape}")
        if not math.isfinite(q.sum()):
            raise InputError(f"q must be finite; non-finite value at joint "
                             f"{int(np.flatnonzero(~np.isfinite(q))[0])}")
        p0, p1 = self._segments(q)
        R = _Rotations(p1 - p0, self._length)
        mid = (p0 + p1) / 2
        t = self._target
        # each capsule's axis segment to each piece's bounding ball: a lower bound of their
        # distance, tighter than the capsule's own bounding ball for a long phalanx
        d = p1 - p0
        g = t._centers[None] - p0[:, None, :]  # (n, m, 3)
        s = np.clip((g * d[:, None, :]).sum(-1) / (self._length ** 2)[:, None], 0.0, 1.0)
        g -= s[..., None] * d[:, None, :]
        gaps = np.sqrt((g * g).sum(-1)) - self._radius[:, None] - t._radii[None]
        for j, (solid, Rm, tm) in self._meshes:
            # a mesh piece: its own signed distance at each capsule's axis samples (those the
            # per-pair path takes inside, one query for all), less half their spacing (any
            # axis point is within it of one; the distance is 1-Lipschitz) and the radius:
            # the pair's value either way (clear: the surface's distance; crossing: the
            # deepest sample's, core._query)
            pts = p0[:, None, :] + _AXIS_FRACTIONS[:, None] * d[:, None, :]
            sdf = solid._distance.query((pts.reshape(-1, 3) - tm) @ Rm)[0]
            lb = sdf.reshape(len(p0), -1).min(1) - self._mesh_slack
            np.maximum(gaps[:, j], lb, out=gaps[:, j])
        self._palm_geometry(q)
        return R, mid, gaps

    def _piece(self, k, R, mid) -> _Piece:
        """Body shape k (the palm for k == n) as a placed piece of the per-pair path."""
        if k == len(self._caps):
            verts, c, r, _ = self._palm
            return _Piece(self._palm_cv, self._palm_T, c, r, samples=(verts, 0.0))
        cap = self._caps[k]
        axes = mid[k] + (_AXIS_STEPS * self._half[k])[:, None] * R[k][:, 2]
        return _Piece(cap, _transform(R[k], mid[k]), mid[k], self._reach[k],
                      samples=(axes, cap.radius))

    def _depth(self, k, R, mid, gaps) -> float:
        """Body shape k's signed distance to the object by the per-pair path (coal per
        piece; a mesh's own signed distance inside), pieces nearest by bound first."""
        a = self._piece(k, R, mid)
        t = self._target
        g = self._palm_gaps if k == len(self._caps) else gaps[k]
        best = np.inf
        for j in np.argsort(g):
            if g[j] >= best:
                break
            best = min(best, _piece_distance(a, t._pieces[j]))
        return float(best)

    def _nearest(self, q, collide: bool = True, shape: bool = True):
        """(signed distance, body shape index, pose) of the nearest body shape."""
        R, mid, gaps = self._pose(q)
        lb = gaps.min(axis=1)
        n = len(self._caps)
        best, best_k = np.inf, None
        deepest = None
        if collide and not self._mesh and (lb.min() < 0.0 or self._palm[3] < 0.0):
            deepest = self._collide(R, mid)  # one C++ call: every overlapping pair's depth
            if deepest is not None and not shape:
                return deepest, None, (R, mid)
            if deepest is not None:
                # which shape it is, nearest bound first (the per-pair EPA agrees with the
                # contact's to ~1e-5 mm)
                best = deepest + _MATCH
        for k in np.argsort(np.append(lb, self._palm[3])):
            if (self._palm[3] if k == n else lb[k]) >= best:
                break  # no farther shape can be nearer
            if deepest is not None:
                d = self._depth(k, R, mid, gaps)
                if d <= best:
                    return float(d), int(k), (R, mid)
                continue
            if self._mesh:  # the mesh's own signed distance decides inside (per pair)
                d = self._depth(k, R, mid, gaps)
            else:
                if k == n:
                    o = self._palm_obj
                    if self._palm_set != self._palm_key:
                        o.setCollisionGeometry(self._palm_cv, True)
                        self._palm_set = self._palm_key
                else:
                    o = self._hand_objs[k]
                    o.setTransform(coal.Transform3s(R[k], mid[k]))
                o.computeAABB()
                cb = coal.DistanceCallBackDefault()
                self._objects.distance(o, cb)  # one C++ call over the object's pieces
                d = cb.data.result.min_distance
                if d <= 0.0:  # overlapping: coal's callback stops at 0; the depth per pair
                    d = self._depth(k, R, mid, gaps)
            if d < best:
                best, best_k = float(d), int(k)
        if deepest is not None:  # no shape matched the contact's depth: search them all
            return self._nearest(q, collide=False)
        return best, best_k, (R, mid)

    def _collide(self, R, mid) -> float | None:
        """Every body shape placed and collided with the object in one call of coal's
        broadphase (contacts with their EPA depths): the deepest's signed distance (mm,
        negative), or None when nothing overlaps."""
        for o, Rk, mk in zip(self._hand_objs, R.all(), mid):
            o.setTransform(coal.Transform3s(Rk, mk))
            o.computeAABB()
        if self._palm_set != self._palm_key:
            self._palm_obj.setCollisionGeometry(self._palm_cv, True)
            self._palm_set = self._palm_key
        self._palm_obj.computeAABB()
        self._hands.update()
        cb = coal.CollisionCallBackDefault()
        cb.data.request.num_max_contacts = 100000
        cb.data.request.enable_contact = True
        self._hands.collide(self._objects, cb)
        contacts = cb.data.result.getContacts()
        if not contacts:
            return None
        return float(min(c.penetration_depth for c in contacts))

    def _piece_name(self, k) -> str:
        return "palm" if k == len(self._caps) else self._names[k]

    def _q(self, q) -> np.ndarray:
        if type(q) is np.ndarray and q.shape == _Q_SHAPE and q.dtype == np.float64:
            return q
        q = np.asarray(q, dtype=float)
        if q.shape != (len(JOINT_NAMES),):
            raise InputError(f"q must have shape ({len(JOINT_NAMES)},), got {q.shape}")
        return q

    def distance(self, q) -> float:
        """The signed distance (mm) of the nearest pair at posture ``q`` (25,) rad (no witness
        points)."""
        if self._mj is not None:
            return self._mj.distance(self._q(q))
        return self._nearest(q, shape=False)[0]

    def closest(self, q) -> Distance:
        """The nearest (or deepest) pair of body shape and object part at posture ``q``, with
        witness points and normal (MuJoCo's contact; with ``engine="coal"``, of the per-pair
        path on the nearest body shape)."""
        if self._mj is not None:
            d, k, part, pa, pb, n = self._mj.nearest(self._q(q), True)
            if n is not None:
                return _distance(self._shape_names[k], part, d, pa, pb, n)
            # touching (the witness points coincide): the normal of the per-pair path
            R, mid, _ = self._pose(q)
            shape = _Shape(self._piece_name(k), (self._piece(k, R, mid),))
            got = Collider([shape]).closest(self._target, [(shape.name, part)])
            return _distance(shape.name, part, d, pa, pb, got.normal)
        _, k, (R, mid) = self._nearest(q)
        shape = _Shape(self._piece_name(k), (self._piece(k, R, mid),))
        return Collider([shape]).closest(self._target)


#: the part kinds the MuJoCo path models (a torus by its convex pieces)
_MJ_KINDS = {"sphere", "cylinder", "box", "torus"}
#: the MuJoCo path's GJK/EPA tolerance (m) and iterations for every distance it measures:
#: far below the 1e-3 mm the query promises (MuJoCo's defaults, 1e-6 m and 35, leave EPA
#: short of converging on some deep capsule-cylinder overlaps, mm off)
_MJ_TOLERANCE, _MJ_ITERATIONS = 1e-12, 200
#: m: a lower bound is lowered by this against its own rounding
_MJ_SLACK = 1e-9
#: m: the cap of the first mj_geomDistance of a query (beyond any hand–object distance)
_MJ_FAR = 1e3
#: objects of at most this many pieces: the palm asked of each without its bounds
_MJ_FEW = 3
#: m: how far beyond the best so far the palm's distance is measured (its bound for the
#: postures near: the planner's come in small steps)
_MJ_AHEAD = 0.02
#: rad: the palm's bounds for every posture (:meth:`_MuJoCoPath._palm_sweep`) hold with the
#: ring and small CMC up to this far outside their limits; the grid of each pair of angles
_MJ_WIDEN, _MJ_SWEEP = math.radians(15.0), 17
#: m: the first margin of the bounds' collision (then the last distance + 5 mm, >= 2 mm)
_MJ_MARGIN = 0.02


def _enclosing_cover(pts):
    """A bound geom containing the points (k, 3) m, hence their hull: ``("sphere", centre,
    radius)`` or ``("capsule", p0, p1, radius)`` (m), the smaller in volume of a ball about
    their centroid and the capsule along each of their principal axes (the radius their
    largest distance from its line, the segment as short as keeps every point inside): a
    tighter bound geom gives tighter lower bounds and fewer pairs asked (a 15 deg piece of
    the mug's handle, 7 mm along the arc and 12 mm across, is a ball; a piece of its thin rim
    a capsule along the arc)."""
    c = pts.mean(0)
    r = float(np.sqrt(((pts - c) ** 2).sum(1)).max())
    best = (4.0 / 3.0 * np.pi * r ** 3, ("sphere", c, r))
    for a in np.linalg.eigh(np.cov((pts - c).T))[1].T:
        t = (pts - c) @ a
        off = pts - c - t[:, None] * a
        rho = np.sqrt((off * off).sum(1))
        r = float(rho.max())
        # a point at t along the axis and rho off it is inside while the segment reaches
        # within sqrt(r^2 - rho^2) of t
        reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        t0, t1 = float((t + reach).min()), float((t - reach).max())
        if t1 - t0 < 1e-9:  # one point of the axis serves (MuJoCo takes no shorter capsule)
            x = float(np.clip(0.0, t1, t0)) if t1 < t0 else (t0 + t1) / 2
            cover = ("sphere", c + x * a, r)
            t0 = t1 = x
        else:
            cover = ("capsule", c + t0 * a, c + t1 * a, r)
        volume = np.pi * r * r * (t1 - t0) + 4.0 / 3.0 * np.pi * r ** 3
        if volume < best[0]:
            best = (volume, cover)
    return best[1]


class _MuJoCoPath:
    """The hand's exported MJCF (:func:`handsym.export.mjcf`: the same capsules and palm) and
    the object's pieces (its primitives; a torus's convex pieces as convex meshes, the hulls
    coal takes) in one MuJoCo model. Every distance is MuJoCo's ``mj_geomDistance`` (closed
    forms for a capsule against a sphere, a box or a capsule; GJK/EPA at a tight tolerance
    for a cylinder and a mesh: the palm, a torus piece), asked only of the pairs whose lower
    bound is below the best distance so far, nearest bound first, each capped at that best
    (GJK stops once a pair is farther).

    The bounds: each piece has a *bound* geom containing it (itself for a sphere or a box,
    the capsule around a cylinder, the smaller of a ball and a capsule around a torus
    piece's vertices: :func:`_enclosing_cover`), in one body per part with a free joint that
    never moves (MuJoCo collides no two bodies welded to the world: without it the wrist's
    palm and the index and middle metacarpals would be skipped). Per posture
    ``mj_kinematics`` places the body and ``mj_collision`` of the capsules against the bound
    geoms (closed forms in C; the object itself is out of it) returns every pair within a
    margin with its distance, a lower bound of the pair's. The palm against each piece: a
    bound for every posture whose ring and small CMC lie in a box about their limits
    (:meth:`_palm_sweep`, computed once: the palm is skipped when it exceeds the best pair);
    else the largest gap along its hull's face normals and the direction from its centre to
    the piece's (at the neutral posture; any direction bounds) between the piece's extent
    and the palm's vertices (none against at most 3 pieces: GJK directly), kept for the next
    postures less how far its vertices can have moved since (and raised to its exact
    distance where that was measured). The palm's hull follows the ring and small CMC: the
    vertices fixed in those two metacarpals (MuJoCo sites) are copied into its mesh before
    its exact distance is asked, its hull graph dropped so that MuJoCo's support function
    takes every vertex, its geom's frame the model's (the model's origin at the palm's
    centre: the world moved, the answers moved back) so that the copy needs no product.
    Witness points are asked only of a pair found nearest (the call repeated): asked of
    every pair they cost more than the repeats. Metres inside, mm out.

    The loop of :meth:`nearest` runs in C where it compiles (``_c``, the state
    :meth:`_compiled` makes: ``_nearest.c`` takes these same arrays and keeps the bounds, the
    palm's angles and the margin itself); else in Python, step for step the same."""

    def __init__(self, hand, obj, W_obj, palm_vertices, target):
        """``palm_vertices(q)``: the palm's hull vertices (k, 3) mm, world, of posture q;
        ``target``: the object's :class:`Collider` (world, mm), its pieces in this order."""
        import xml.etree.ElementTree as ET

        import mujoco
        from scipy.spatial import ConvexHull

        from handsym.export import mjcf, quaternion

        self._mj = mujoco
        # the model's origin at the palm's centre (m, world; the model is the world moved by
        # minus it, the answers moved back): the palm's mesh, in float32, rounds to ~3e-9 m
        # wherever the hand is (its frame is made the model's below)
        q0 = hand.neutral_posture
        V = palm_vertices(q0) * 1e-3  # (k, 3) m, world
        self._origin = V.mean(0)
        self._origin_xyz = tuple(self._origin.tolist())
        V = V - self._origin
        shift = np.eye(4)
        shift[:3, 3] = -1000.0 * self._origin
        W_obj = shift @ W_obj
        root = ET.fromstring(mjcf(hand.model, shift @ np.asarray(hand.wrist_pose, dtype=float)))
        capsules = set(_body.shape_names())
        for g in root.find("worldbody").iter("geom"):
            if g.get("name") not in capsules:  # the knuckles' balls, the palm (bound apart)
                g.set("contype", "0")
                g.set("conaffinity", "0")
        asset, world = root.find("asset"), root.find("worldbody")
        body = ET.SubElement(world, "body", name="handsym_object")
        # the bound geoms in one body per part, each with a free joint: MuJoCo's broadphase
        # skips a body whose box is away from a phalanx's instead of testing each of its
        # geoms (the mug's rim, far from most of the hand: 3.5 us less; one body per piece
        # or per 3-12 pieces was no faster)
        nbounds = 0
        self._parts = []
        for name, part in obj.parts.items():
            s = part.shape
            R = W_obj[:3, :3] @ s.rotation
            t = (W_obj[:3, :3] @ s.center + W_obj[:3, 3]) / 1000.0
            at = {"pos": " ".join(map(repr, t.tolist())),
                  "quat": " ".join(repr(float(x)) for x in quaternion(R)),
                  "contype": "0", "conaffinity": "0", "group": "3"}
            if s.kind == "sphere":
                specs = [{"type": "sphere", "size": repr(float(s.radius) / 1000.0)}]
                cover = [dict(specs[0], **at)]
            elif s.kind == "cylinder":
                rho, eta = float(s.radius) / 1000.0, float(s.height) / 2000.0
                specs = [{"type": "cylinder", "size": f"{rho!r} {eta!r}"}]
                a = R[:, 2] * eta
                cover = [{"type": "capsule", "size": repr(rho),
                          "fromto": " ".join(map(repr, np.r_[t - a, t + a].tolist()))}]
            elif s.kind == "box":
                specs = [{"type": "box", "size": " ".join(
                    repr(float(e) / 2000.0) for e in s.extent)}]
                cover = [dict(specs[0], **at)]
            elif s.kind == "torus":
                specs, cover = [], []
                for i, pts in enumerate(s.convex_pieces()):
                    mesh = f"handsym_{name}_{i}"
                    local = np.asarray(pts, dtype=float) / 1000.0
                    ET.SubElement(asset, "mesh", name=mesh, vertex=" ".join(
                        map(repr, local.ravel().tolist())))
                    specs.append({"type": "mesh", "mesh": mesh})
                    kind, *ends, r = _enclosing_cover(local @ R.T + t)
                    if kind == "sphere":
                        cover.append({"type": "sphere", "size": repr(r + _MJ_SLACK),
                                      "pos": " ".join(map(repr, ends[0].tolist()))})
                    else:
                        cover.append({"type": "capsule", "size": repr(r + _MJ_SLACK),
                                      "fromto": " ".join(map(repr, np.r_[ends[0], ends[1]]
                                                             .tolist()))})
            else:
                raise InputError(f"no MuJoCo geometry for a {s.kind!r} part")
            bounds = ET.SubElement(world, "body", name=f"handsym_bounds_{nbounds}")
            ET.SubElement(bounds, "freejoint", name=f"handsym_bounds_{nbounds}")
            nbounds += 1
            for spec, c in zip(specs, cover):
                k = len(self._parts)
                ET.SubElement(body, "geom", name=f"handsym_{name}_{k}", **spec, **at)
                c = {key: v for key, v in c.items()
                     if key not in ("contype", "conaffinity", "group")}
                ET.SubElement(bounds, "geom", name=f"handsym_bound_{k}", contype="1",
                              conaffinity="2", group="4", **c)
                self._parts.append(name)
        self._palm_sites(root, mujoco, V, q0)
        m = self._m = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
        d = self._d = mujoco.MjData(m)
        m.opt.ccd_tolerance, m.opt.ccd_iterations = _MJ_TOLERANCE, _MJ_ITERATIONS
        # no midphase: the bounds' bodies have few geoms, and their trees' pruning costs more
        # than it saves (the same contacts)
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE
        gid = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i): i for i in range(m.ngeom)}
        npieces = len(self._parts)
        objects = [gid[f"handsym_{n}_{k}"] for k, n in enumerate(self._parts)]
        covers = np.array([gid[f"handsym_bound_{k}"] for k in range(npieces)])
        # the body's geoms by the query's shape index (capsules as shape_names, the palm)
        hand_geoms = [gid[n] for n in _body.shape_names()] + [gid["palm"]]
        # every (shape, piece) pair by its flat index shape * npieces + piece
        self._pairs = [(int(h), int(o)) for h in hand_geoms for o in objects]
        self._npieces = npieces
        # a contact's (geom, geom), either order -> its pair code[g0] + code[g1]: a capsule's
        # shape index * npieces, a bound geom's piece (only those two collide)
        code = np.zeros(m.ngeom, dtype=int)
        code[hand_geoms[:-1]] = np.arange(len(hand_geoms) - 1) * npieces
        code[covers] = np.arange(npieces)
        self._code = code.tolist()
        self._covers = covers
        # the margin in use, on the bound geoms and on their body (MuJoCo's midphase prunes
        # the body's tree of geoms by the body's margin, compiled as the largest of its
        # geoms')
        self._margins, self._body_margin = m.geom_margin, m.body_margin
        self._bounds_body = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"handsym_bounds_{i}")
                             for i in range(nbounds)]
        qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]
                         for n in JOINT_NAMES])
        # the hand's joints come first, in order (the bound geoms' free joint after them)
        self._q = d.qpos[:len(qadr)] if np.array_equal(qadr, np.arange(len(qadr))) else None
        self._qadr, self._qpos = qadr, d.qpos
        self._qpos[qadr] = q0
        mujoco.mj_kinematics(m, d)

        # the palm: its hull graph dropped, so that MuJoCo's support function takes every
        # vertex and they can be rewritten; its moving vertices last (see _palm_sites)
        palm = gid["palm"]
        mesh = m.geom_dataid[palm]
        m.mesh_graphadr[mesh] = -1
        va, nv = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        if nv != len(V):
            raise RuntimeError(f"MuJoCo kept {nv} of the palm's vertices")
        gx, gR = d.geom_xpos[palm], d.geom_xmat[palm].reshape(3, 3)
        nm = len(self._site_names)
        self._sites = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)
                                for n in self._site_names])
        self._site_xpos, self._mesh_vert = d.site_xpos, m.mesh_vert
        Vg = (V[self._palm_order] - gx) @ gR  # the palm's frame, MuJoCo's order
        if not np.allclose(m.mesh_vert[va:va + nv - nm], Vg[:nv - nm], atol=1e-7):
            raise RuntimeError("MuJoCo reordered or moved the palm's vertices")
        # the palm geom's frame made the model's (its body, the wrist, is welded): its mesh's
        # vertices are then the sites' positions, written per posture without a product (two
        # numpy calls fewer, ~6 us after MuJoCo's calls); its bounding ball and box, which
        # nothing asked here reads, kept valid for any vertex within 0.1 m
        b = m.geom_bodyid[palm]
        bR, bx = d.xmat[b].reshape(3, 3), d.xpos[b]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(bR.T).ravel())
        m.geom_pos[palm], m.geom_quat[palm] = -bR.T @ bx, quat
        m.geom_sameframe[palm] = 0  # else mj_kinematics places it at its body's frame
        m.mesh_vert[va:va + nv] = V[self._palm_order]
        m.geom_rbound[palm] = float(np.linalg.norm(V, axis=1).max()) + 0.1
        m.geom_aabb[palm] = np.r_[(V.min(0) + V.max(0)) / 2, (V.max(0) - V.min(0)) / 2 + 0.1]
        mujoco.mj_kinematics(m, d)
        if (np.abs(d.geom_xpos[palm]).max() > 1e-12
                or np.abs(d.geom_xmat[palm] - np.eye(3).ravel()).max() > 1e-12):
            raise RuntimeError("the palm geom's frame is not the model's")

        # the palm against each piece: the gap along each face normal u of its hull, the
        # piece's least u.x less the palm's support max u.v (any u bounds), and along the
        # direction from the palm's centre to each piece's (a cylinder's nearest side may
        # face no face normal: the mug's body was bounded at -1 to -12 mm, 9.5 mm away)
        hull = ConvexHull(V)
        toward = np.array([d.geom_xpos[o] for o in objects]) - V.mean(0)
        Up = np.vstack([np.unique(np.round(hull.equations[:, :3], 9), axis=0), toward])
        Up /= np.linalg.norm(Up, axis=1, keepdims=True)
        low = []
        for o in objects:
            kind = m.geom_type[o]
            c, Rm, size = d.geom_xpos[o], d.geom_xmat[o].reshape(3, 3), m.geom_size[o]
            if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                low.append(Up @ c - size[0])
            elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
                ua = Up @ Rm[:, 2]
                low.append(Up @ c - size[1] * np.abs(ua)
                           - size[0] * np.sqrt(np.maximum(1.0 - ua ** 2, 0.0)))
            elif kind == mujoco.mjtGeom.mjGEOM_BOX:
                low.append(Up @ c - np.abs(Up @ Rm) @ size[:3])
            else:
                mid = m.geom_dataid[o]
                a, n = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
                pts = np.asarray(m.mesh_vert[a:a + n], dtype=float) @ Rm.T + c
                low.append((pts @ Up.T).min(0))
        # one product per posture: the moving vertices (world, MuJoCo's sites, read as one
        # slice of site_xpos: rows of other sites between them are dropped below) into the
        # palm geom's frame (its mesh) and along each u (the palm's support), into a buffer
        UpT = Up.T
        self._palm_A = np.hstack([np.eye(3), UpT])  # (3, 3 + k)
        s0, s1 = int(self._sites.min()), int(self._sites.max()) + 1
        self._site_span = slice(s0, s1)
        self._palm_X = np.zeros((s1 - s0, 3 + len(Up)))
        # the rows of the span that are no palm vertex (other sites): their support replaced
        # by the fixed vertices' (which the palm's support includes anyway)
        self._palm_other = [i - s0 for i in range(s0, s1) if i not in set(self._sites.tolist())]
        self._palm_fixed = (V[self._palm_order[:nv - nm]] @ UpT).max(0)
        if self._palm_other:
            self._palm_X[self._palm_other, 3:] = self._palm_fixed
        else:  # one more row carries the fixed vertices' support
            self._palm_X = np.vstack([self._palm_X, np.r_[np.zeros(3), self._palm_fixed]])
        self._palm_Xm = self._palm_X[:s1 - s0]  # the product's rows (a C-contiguous view)
        self._palm_U = self._palm_X[:, 3:]
        self._few = npieces <= _MJ_FEW
        # the mesh rows written from the sites' rows, as runs of consecutive sites
        runs, va_m = [], va + nv - nm
        for j, site in enumerate(self._sites.tolist()):
            if runs and site == runs[-1][1] + s0 and va_m + j == runs[-1][3]:
                runs[-1][1] += 1
                runs[-1][3] += 1
            else:
                runs.append([site - s0, site - s0 + 1, va_m + j, va_m + j + 1])
        self._palm_runs = [(slice(a + s0, b + s0), slice(c, e)) for a, b, c, e in runs]
        self._palm_low = np.array(low) - _MJ_SLACK  # (pieces, k)
        self._palm_gap = np.empty_like(self._palm_low)
        self._palm_ks = list(range(len(hand_geoms[:-1]) * npieces,
                                   len(hand_geoms) * npieces))
        # the CMC angles of the palm's bounds, and of the vertices in its mesh
        self._palm_key = self._mesh_key = None
        self._palm_lbs = None
        # the pieces by part, as index ranges (a torus's many pieces: one test first)
        starts = [j for j in range(npieces) if j == 0 or self._parts[j] != self._parts[j - 1]]
        self._palm_parts = list(zip(starts, starts[1:] + [npieces]))
        self._palm_far = self._palm_reach(m, d, V, objects)
        self._palm_levers = self._palm_lever_arms(m, d, V)
        self._palm_box, self._palm_static = self._palm_sweep(hand, m, d, V, target)
        self._palm_static_min = min(self._palm_static) if self._palm_static else -np.inf
        self._fromto = np.zeros(6)  # mj_geomDistance's witness points
        self._kinematics, self._collision = mujoco.mj_kinematics, mujoco.mj_collision
        self._distance = mujoco.mj_geomDistance
        self._set_margin(_MJ_MARGIN)
        self._c = self._compiled(m, d)

    def _compiled(self, m, d):
        """The state of the loop in C (:mod:`handsym.collision.compiled`) for this model, or
        None (no compiler: the Python loop of :meth:`nearest`). Made before any query: from
        then on the margin lives in it (set ``_c`` to None only before the first query)."""
        from handsym.collision import compiled

        ext = compiled.extension()
        if ext is None or not hasattr(m, "_address"):  # (an older binding: no raw pointer)
            return None
        i32 = lambda x: np.ascontiguousarray(x, dtype=np.int32)  # noqa: E731
        f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
        box = None if self._palm_box is None else tuple(f64(b) for b in self._palm_box)
        static = f64(self._palm_static) if len(self._palm_static) else None
        levers = None
        if self._palm_levers is not None:
            levers = (i32([len(c) for c in self._palm_levers]),
                      i32([k for c in self._palm_levers for k, _ in c]),
                      f64([r for c in self._palm_levers for _, r in c]))
        runs = tuple(i32(x) for x in zip(*[(r.start, r.stop - r.start, v.start)
                                             for r, v in self._palm_runs])) \
            if self._palm_runs else (i32([]), i32([]), i32([]))
        h, o = zip(*self._pairs)
        state = ext.make(m, d, m._address, d._address, InputError, i32(self._qadr), i32(h),
                         i32(o), i32(self._code), i32(self._covers), i32(self._bounds_body),
                         float(self._margin), int(self._palm_ks[0]), float(self._palm_far),
                         i32(_PALM_JOINTS), box, static, bool(self._few), levers,
                         i32(self._sites), f64(self._palm_A[:, 3:]), f64(self._palm_low),
                         f64(self._palm_fixed), runs,
                         tuple(i32(x) for x in zip(*self._palm_parts)))
        self._c_nearest = ext.nearest
        return state

    def distance(self, q) -> float:
        """The nearest pair's signed distance (mm) at ``q`` (25,) float64 (checked)."""
        if self._c is not None:
            return 1000.0 * self._c_nearest(self._c, q, False)
        return self.nearest(q, False)[0]

    def _palm_sites(self, root, mujoco, V, q0):
        """Into the MJCF ``root``: a site at each palm vertex fixed in a moving metacarpal
        (the ring's and the small's turn with their CMC joints; the wrist and the index
        and middle bases do not), so that mj_kinematics places them; the palm mesh's
        vertices reordered, those last. ``V`` (k, 3) m world at ``q0``."""
        import xml.etree.ElementTree as ET

        m = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
        d = mujoco.MjData(m)
        for j, name in enumerate(JOINT_NAMES):
            d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q0[j]
        mujoco.mj_kinematics(m, d)
        body = {f: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{f}_metacarpal")
                for f in ("ring", "small")}
        for f in ("index", "middle"):  # their metacarpal capsules sit in fixed bases
            b = m.geom_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{f}_metacarpal")]
            if self._moves_in(m, b):
                raise RuntimeError(f"the {f} metacarpal moves: its palm vertices would too")
        moving, self._site_names = [], []
        # body.palm_vertices: 8 rows of index, middle, ring, small in turn, then the thumb's 2
        for k, f in ((2, "ring"), (3, "small")):
            b = body[f]
            el = root.find(f".//body[@name='{f}_metacarpal']")
            R, x = d.xmat[b].reshape(3, 3), d.xpos[b]
            for i in range(k, 32, 4):
                name = f"handsym_palm_{i}"
                ET.SubElement(el, "site", name=name, size="0.001",
                              pos=" ".join(map(repr, ((V[i] - x) @ R).tolist())))
                moving.append(i)
                self._site_names.append(name)
        order = [i for i in range(len(V)) if i not in moving] + moving
        mesh = root.find("asset/mesh[@name='palm']")
        local = np.array(mesh.get("vertex").split(), dtype=float).reshape(-1, 3)
        mesh.set("vertex", " ".join(map(repr, local[order].ravel().tolist())))
        self._palm_order = np.array(order)

    @staticmethod
    def _moves_in(m, b) -> bool:
        """Whether body ``b`` of ``m`` turns with a joint (it or a parent has one)."""
        while b > 0:
            if m.body_jntnum[b]:
                return True
            b = m.body_parentid[b]
        return False

    def _set_margin(self, margin):
        if margin > 10.0:
            raise InputError("no hand-object pair within 10 m")
        self._margin = margin
        self._margins[self._covers] = margin
        self._body_margin[self._bounds_body] = margin

    def _palm_reach(self, m, d, V, objects) -> float:
        """m: a lower bound of the palm's distance to the object in any posture: each
        moving vertex is within |v - p1| + |p1 - p2| + |p2 - c| of the fixed vertices'
        centre c, p1, p2 the anchors of the hinges it turns about (each distance is fixed
        in one body), against each piece's bounding ball. -inf if a joint is not a hinge."""
        mujoco = self._mj
        nm = len(self._sites)
        order = self._palm_order
        fixed, moving = V[order[:-nm]], V[order[-nm:]]
        c = fixed.mean(0)
        reach = float(np.linalg.norm(fixed - c, axis=1).max())
        for v, site in zip(moving, self._sites):
            b, p, r = m.site_bodyid[site], v, 0.0
            while b > 0:
                for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                    if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                        return -np.inf
                    r += float(np.linalg.norm(p - d.xanchor[j]))
                    p = d.xanchor[j]
                b = m.body_parentid[b]
            reach = max(reach, r + float(np.linalg.norm(p - c)))
        gaps = [np.linalg.norm(d.geom_xpos[o] - c) - m.geom_rbound[o] for o in objects]
        return float(min(gaps)) - reach - _MJ_SLACK

    def _palm_lever_arms(self, m, d, V):
        """Per chain of hinges the palm's moving vertices turn about: [(k, r)], k the
        joint's place in the palm's angles (``_PALM_ANGLES``), r (m) a bound of a vertex's
        distance from the joint's anchor (|v - p1| + |p1 - p2| ..., each fixed in one body):
        a change of the angles by dk moves each vertex at most sum(r |dk|) (a chord is
        shorter than its arc). None if a joint on the way is not one of those hinges."""
        mujoco = self._mj
        place = {JOINT_NAMES[j]: i for i, j in enumerate(_PALM_JOINTS.tolist())}
        nm = len(self._sites)
        chains = {}
        for v, site in zip(V[self._palm_order[-nm:]], self._sites):
            b, p, r, arm = m.site_bodyid[site], v, 0.0, []
            while b > 0:
                for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                    name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
                    if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or name not in place:
                        return None
                    r += float(np.linalg.norm(p - d.xanchor[j]))
                    p = d.xanchor[j]
                    arm.append((place[name], r))
                b = m.body_parentid[b]
            ks = tuple(k for k, _ in arm)
            old = chains.get(ks, [0.0] * len(ks))
            chains[ks] = [max(a, r) for a, (_, r) in zip(old, arm)]
        return [list(zip(ks, rs)) for ks, rs in chains.items()]

    def _palm_sweep(self, hand, m, d, V, target):
        """The palm's lower bound (m) against each piece for every posture whose ring and
        small CMC angles lie in a box (the joint limits widened by ``_MJ_WIDEN``: a solver's
        steps, postures perturbed about a grasp at the limits): ``(lo, hi), [bound per
        piece]``, or ``None, []`` when a palm vertex turns about other than two of those
        hinges. The palm at those angles lies in the hull of its fixed vertices and each
        moving vertex at a grid of its two angles, grown by the grid's interpolation error
        (a vertex at lever r from a hinge has |d2p/dt2| <= r: on any direction the bilinear
        interpolant of a cell's corners, in their hull, is off by at most (r1 h1^2 + r2 h2^2)
        / 8 for steps h1, h2); coal's distance of that hull to each piece, less it."""
        mujoco = self._mj
        levers = self._palm_levers
        if levers is None or any(len(chain) != 2 for chain in levers) or len(_PALM_JOINTS) != 4:
            return None, []
        limits = np.asarray(hand.joint_limits, dtype=float)[_PALM_JOINTS]
        lo, hi = limits[:, 0] - _MJ_WIDEN, limits[:, 1] + _MJ_WIDEN
        steps = np.linspace(0.0, 1.0, _MJ_SWEEP)
        qpos = d.qpos.copy()
        nm = len(self._sites)
        pts, grow = [V[self._palm_order[:-nm]]], 0.0
        for chain in levers:
            (k1, r1), (k2, r2) = chain
            h1, h2 = (hi[k1] - lo[k1]) / (_MJ_SWEEP - 1), (hi[k2] - lo[k2]) / (_MJ_SWEEP - 1)
            grow = max(grow, (r1 * h1 * h1 + r2 * h2 * h2) / 8.0)
            # the chain's vertices: the sites whose lever arms run through its hinges
            sites = self._chain_sites(m, chain)
            a1, a2 = (self._qadr[_PALM_JOINTS[k]] for k in (k1, k2))
            for t1 in steps:
                for t2 in steps:
                    d.qpos[a1] = lo[k1] + t1 * (hi[k1] - lo[k1])
                    d.qpos[a2] = lo[k2] + t2 * (hi[k2] - lo[k2])
                    mujoco.mj_kinematics(m, d)
                    pts.append(d.site_xpos[sites].copy())
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        hull = _Piece(_palm_convex((np.concatenate(pts) + self._origin) * 1000.0),
                      _transform(np.eye(3), np.zeros(3)), np.zeros(3), np.inf)
        if len(target._pieces) != self._npieces:
            raise RuntimeError("the object's pieces differ between coal and MuJoCo")
        # coal's distance to 1e-6 mm (its GJK/EPA tolerance): lowered by 1e-3 mm against it
        low = [(_piece_distance(hull, p) - 1e-3) / 1000.0 - grow - _MJ_SLACK
               for p in target._pieces]
        return (tuple(lo.tolist()), tuple(hi.tolist())), low

    def _chain_sites(self, m, chain):
        """The palm's sites that turn about the hinges of ``chain`` (:meth:`_palm_lever_arms`)."""
        mujoco = self._mj
        place = {JOINT_NAMES[j]: i for i, j in enumerate(_PALM_JOINTS.tolist())}
        want = {k for k, _ in chain}
        out = []
        for site in self._sites.tolist():
            b, ks = m.site_bodyid[site], set()
            while b > 0:
                for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                    ks.add(place.get(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)))
                b = m.body_parentid[b]
            if ks == want:
                out.append(site)
        return out

    def _palm_near(self, key, best) -> bool:
        """Whether the palm may be nearer than ``best`` (m) at the angles ``key``, from its
        bounds at the last angles they were made for: each less the farthest its vertices
        have moved since (:meth:`_palm_lever_arms`). Else the bounds are kept."""
        ref = self._palm_key
        if ref is None or self._palm_levers is None:
            return True
        moved = 0.0
        for chain in self._palm_levers:
            x = 0.0
            for k, r in chain:
                x += r * abs(key[k] - ref[k])
            if x > moved:
                moved = x
        return self._palm_min - moved < best

    def _in_box(self, key) -> bool:
        """Whether the palm's angles ``key`` lie in the box of its bounds for every posture
        (:meth:`_palm_sweep`)."""
        box = self._palm_box
        if box is None:
            return False
        (l0, l1, l2, l3), (h0, h1, h2, h3) = box  # the four angles of _PALM_JOINTS
        x0, x1, x2, x3 = key
        return l0 <= x0 <= h0 and l1 <= x1 <= h1 and l2 <= x2 <= h2 and l3 <= x3 <= h3

    def _palm(self, key, inside):
        """After mj_kinematics, the ring and small CMC at angles ``key`` (``inside`` the box
        of :meth:`_palm_sweep`): the palm's lower bound (m) against each piece, a list by
        piece: the largest gap along its hull's face normals (the palm's moving vertices
        projected on them, in the buffer, for :meth:`_palm_mesh` too), and inside the box
        the bound for every posture there if larger. Against a few pieces that bound alone
        (else none: GJK capped at the best so far stops early on a far one, cheaper than
        the face normals' bounds)."""
        if self._few:
            return list(self._palm_static) if inside else [-np.inf] * self._npieces
        np.dot(self._site_xpos[self._site_span], self._palm_A, out=self._palm_Xm)
        for i in self._palm_other:
            self._palm_X[i, 3:] = self._palm_fixed
        g = np.subtract(self._palm_low, self._palm_U.max(0), out=self._palm_gap).max(1)
        return np.maximum(g, self._palm_static).tolist() if inside else g.tolist()

    def _palm_mesh(self):
        """The palm's moving vertices (the sites' positions: its geom's frame is the model's)
        into its mesh: only before the palm's exact distance is asked."""
        X, V = self._site_xpos, self._mesh_vert
        for rows, mesh in self._palm_runs:
            V[mesh] = X[rows]
        self._mesh_key = self._palm_key

    def nearest(self, q, witness: bool):
        """(signed distance mm, shape index, part name, point_a, point_b, normal a -> b) of
        the nearest hand-object pair at ``q``; points (3,) and normal only with
        ``witness`` (the normal None where the two points coincide: touching).

        The margin of the bounds' collision follows the last answer (its distance + 5 mm,
        at least 2 mm: a planner's postures come in small steps); when no pair within it is
        nearer than it, it is widened to the best distance found (or doubled) and the new
        pairs asked too."""
        if self._c is not None:  # the same loop in C
            best, best_k, *f = self._c_nearest(self._c, q, True)
            shape, piece = divmod(best_k, self._npieces)
            return self._answer(best, shape, self._parts[piece], f)
        if not math.isfinite(q.sum()):  # MuJoCo would place the body at NaN and answer
            raise InputError(f"q must be finite; non-finite value at joint "
                             f"{int(np.flatnonzero(~np.isfinite(q))[0])}")
        m, d = self._m, self._d
        if self._q is not None:
            self._q[:] = q
        else:
            self._qpos[self._qadr] = q
        self._kinematics(m, d)
        ft = self._fromto if witness else None
        pairs, code, dist = self._pairs, self._code, self._distance
        palm0 = self._palm_ks[0]
        best, best_k, seen = _MJ_FAR, -1, set()
        while True:
            self._collision(m, d)
            cands = []
            if d.ncon:
                c = d.contact
                lbs, geoms = c.dist.tolist(), c.geom.tolist()
                i = lbs.index(min(lbs))  # the smallest bound first, then the others below
                g0, g1 = geoms[i]
                k = code[g0] + code[g1]  # the best it gives, nearest first
                if k not in seen:
                    seen.add(k)
                    x = dist(m, d, *pairs[k], best, ft)
                    if x < best:
                        best, best_k = x, k
                below = best + _MJ_SLACK
                cands = [(lb, code[g0] + code[g1]) for lb, (g0, g1) in zip(lbs, geoms)
                         if lb < below]
            if self._palm_far < best:  # the palm may be nearer: its bounds per piece
                key = _PALM_ANGLES(q.tolist())  # its hull moves with these only (floats:
                # numpy's scalars are slower in the tests and sums below)
                inside = self._in_box(key)
                if inside and self._palm_static_min >= best:
                    pass  # farther than best at every posture of the box
                elif key != self._palm_key and self._palm_near(key, best):
                    self._palm_lbs, self._palm_key = self._palm(key, inside), key
                    self._palm_min = min(self._palm_lbs)
                # else farther than best by the old bounds; by part (a torus's many pieces)
                if key == self._palm_key and self._palm_min < best:
                    lbs, ks = self._palm_lbs, self._palm_ks
                    for a, b in self._palm_parts:
                        if b - a == 1:
                            if lbs[a] < best:
                                cands.append((lbs[a], ks[a]))
                        elif min(lbs[a:b]) < best:
                            cands += [(lbs[j], ks[j]) for j in range(a, b) if lbs[j] < best]
            if len(cands) > 1:
                cands.sort()
            for lb, k in cands:
                if lb - _MJ_SLACK >= best:
                    break  # no pair farther by bound can be nearer
                if k in seen:
                    continue
                seen.add(k)
                if k >= palm0:
                    if self._mesh_key != self._palm_key:
                        self._palm_mesh()  # the palm's exact distance: its vertices first
                    # capped beyond the best: at the bounds' angles the distance (or the
                    # cap, below it) is the pair's best bound, for the postures whose
                    # palm moved less than the cap's lead since (_palm_near)
                    cap = best + _MJ_AHEAD
                    x = dist(m, d, *pairs[k], cap, None)
                    lbs = self._palm_lbs
                    if x > lbs[k - palm0]:
                        lbs[k - palm0] = x
                        self._palm_min = min(lbs)
                else:
                    cap = best
                    x = dist(m, d, *pairs[k], cap, None)
                if x < best:
                    # its witness points: the same call again (the same answer), into ft
                    # only now (asked of every pair they cost more than the repeats)
                    best, best_k = (dist(m, d, *pairs[k], cap, ft) if witness else x), k
            if best <= self._margin:  # every pair not asked is bounded beyond it
                break
            self._set_margin(best if best_k >= 0 else 2.0 * self._margin)
        margin = max(best + 0.005, 0.002)
        if not 0.8 * self._margin <= margin <= 1.25 * self._margin:  # else keep it: any
            self._set_margin(margin)  # margin gives the same answer, this one is near
        shape, piece = divmod(best_k, self._npieces)
        if not witness:
            return 1000.0 * best, shape, self._parts[piece]
        return self._answer(best, shape, self._parts[piece], ft.tolist())

    def _answer(self, best, shape, part, ft):
        """:meth:`nearest`'s answer with witness points from the best distance (m), the
        shape index, the part and mj_geomDistance's points ``ft`` (6 floats, m, the model's
        frame)."""
        # in Python floats: a few numpy calls on 3-vectors cost more; moved back to the world
        ax, ay, az, bx, by, bz = ft
        ox, oy, oz = self._origin_xyz
        gx, gy, gz = bx - ax, by - ay, bz - az
        ax, ay, az, bx, by, bz = ax + ox, ay + oy, az + oz, bx + ox, by + oy, bz + oz
        size = math.sqrt(gx * gx + gy * gy + gz * gz)
        if size > 1e-12:  # one array, three views
            s = size if best >= 0.0 else -size
            v = np.array((1000.0 * ax, 1000.0 * ay, 1000.0 * az, 1000.0 * bx, 1000.0 * by,
                          1000.0 * bz, gx / s, gy / s, gz / s))
            return 1000.0 * best, shape, part, v[:3], v[3:6], v[6:]
        v = np.array((1000.0 * ax, 1000.0 * ay, 1000.0 * az, 1000.0 * bx, 1000.0 * by,
                      1000.0 * bz))
        return 1000.0 * best, shape, part, v[:3], v[3:], None
