"""Objects and supports as colliders (primitives, convex pieces, mesh BVHs, half-spaces), and
the hand-object and hand-support distances (see :mod:`handsym.collision`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import coal
import numpy as np

from handsym.arrays import as_rigid_transform
from handsym.collision.core import _IDENTITY, Collider, Distance, _Piece, _Shape, _transform
from handsym.collision.hand import hand_collider
from handsym.errors import InputError

if TYPE_CHECKING:
    from handsym.hand import Hand

__all__ = ["convex_geometry", "primitive_collider", "mesh_collider", "object_collider",
           "plane_collider", "initial_pose", "support_collider", "hand_object_distances",
           "hand_support_distance"]


def _bvh(mesh):
    """coal's bounding-volume hierarchy (OBB/RSS) over a triangle mesh."""
    verts = coal.StdVec_Vec3s()
    verts.extend(list(np.asarray(mesh.vertices, dtype=float)))
    tris = coal.StdVec_Triangle()
    tris.extend([coal.Triangle(int(a), int(b), int(c)) for a, b, c in mesh.faces])
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(mesh.faces), len(mesh.vertices))
    m.addSubModel(verts, tris)
    m.endModel()
    return m


def convex_geometry(points: np.ndarray):
    """A coal.Convex: the convex hull (qhull, through coal) of ``points`` (k, 3) mm."""
    pts = coal.StdVec_Vec3s()
    pts.extend(list(np.asarray(points, dtype=float)))
    return coal.Convex.convexHull(pts, False, None)


_GEOMETRY: dict = {}  # id(primitive) -> (primitive, ((geometry, local centre, radius), ...))


def _pose(pose) -> np.ndarray:
    return np.eye(4) if pose is None else np.asarray(as_rigid_transform(pose, "pose"))


def _local_pieces(prim) -> tuple:
    """coal geometries of a primitive in its own frame: (geometry, centre, bounding radius)."""
    hit = _GEOMETRY.get(id(prim))
    if hit is not None and hit[0] is prim:
        return hit[1]
    if prim.kind == "sphere":
        pieces = ((coal.Sphere(prim.radius), np.zeros(3), prim.radius),)
    elif prim.kind == "cylinder":
        pieces = ((coal.Cylinder(prim.radius, prim.height), np.zeros(3),
                   float(np.hypot(prim.radius, prim.height / 2))),)
    elif prim.kind == "box":
        e = np.asarray(prim.extent, dtype=float)
        pieces = ((coal.Box(*e), np.zeros(3), float(np.linalg.norm(e) / 2)),)
    elif prim.kind == "mesh":  # its BVH
        mesh = prim.surface
        c = (mesh.bounds[0] + mesh.bounds[1]) / 2
        pieces = ((_bvh(mesh), c, float(np.linalg.norm(mesh.vertices - c, axis=1).max())),)
    else:  # torus: convex pieces given by the primitive
        pieces = []
        for pts in prim.convex_pieces():
            c = (pts.max(0) + pts.min(0)) / 2
            pieces.append((convex_geometry(pts), c, float(np.linalg.norm(pts - c, axis=1).max())))
        pieces = tuple(pieces)
    _GEOMETRY[id(prim)] = (prim, pieces)
    return pieces


def primitive_collider(name: str, prim, pose=None) -> Collider:
    """One primitive of :mod:`handsym.grasp.shapes`, placed by ``pose`` (world_T_parent)."""
    W = _pose(pose)
    R = W[:3, :3] @ prim.rotation
    t = W[:3, :3] @ prim.center + W[:3, 3]
    T = _transform(R, t)
    if prim.kind == "mesh":
        g, c, r = _local_pieces(prim)[0]
        return Collider([_Shape(name, (_Piece(g, T, R @ c + t, r, mesh=(prim, R, t)),))])
    samples = (t[None], prim.radius) if prim.kind == "sphere" else None  # a ball: its centre
    pieces = tuple(_Piece(g, T, R @ c + t, r, samples) for g, c, r in _local_pieces(prim))
    return Collider([_Shape(name, pieces)])


def mesh_collider(name: str, pieces, pose=None) -> Collider:
    """A solid given as convex pieces (a list of (k, 3) point arrays, mm, e.g. a convex
    decomposition), placed by ``pose`` (4×4)."""
    W = _pose(pose)
    R, t = W[:3, :3], W[:3, 3]
    T = _transform(R, t)
    out = []
    for pts in pieces:
        pts = np.asarray(pts, dtype=float)
        c = (pts.max(0) + pts.min(0)) / 2
        out.append(_Piece(convex_geometry(pts), T, R @ c + t,
                          float(np.linalg.norm(pts - c, axis=1).max())))
    return Collider([_Shape(name, tuple(out))])


def object_collider(obj, pose=None) -> Collider:
    """The parts of a :class:`~handsym.grasp.object_types.GraspObject`, named by part, in the
    object frame placed by ``pose`` (``world_T_object``, default the identity)."""
    shapes = []
    for name, part in obj.parts.items():
        shapes += primitive_collider(name, part.shape, pose)._shapes
    return Collider(shapes)


def plane_collider(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), name: str = "support"
                   ) -> Collider:
    """A support: the solid half-space behind the plane through ``point`` (mm) with unit
    outward ``normal`` (a table top: ``normal = (0, 0, 1)``)."""
    n = np.asarray(normal, dtype=float)
    norm = np.linalg.norm(n)
    if n.shape != (3,) or not np.isfinite(norm) or norm < 1e-12:
        raise InputError(f"normal must be a non-zero 3-vector, got {normal!r}")
    n = n / norm
    p = np.asarray(point, dtype=float)
    piece = _Piece(coal.Halfspace(n, float(n @ p)), _IDENTITY, p, np.inf)
    return Collider([_Shape(name, (piece,))])


def initial_pose(obj) -> np.ndarray:
    """``world_T_object`` (4×4) of an object at its ``initial_position``: the pose to give
    :func:`object_collider` and :func:`support_collider` for a plan's world frame (where
    ``HandGrasp.world_T_wrist`` places the hand)."""
    T = np.eye(4)
    T[:3, 3] = obj.initial_position
    return T


def support_collider(obj, pose=None) -> Collider | None:
    """The support an object file names (:class:`~handsym.grasp.object_types.Support`) as a
    half-space named ``"support"``, placed with the object by ``pose`` (world_T_object);
    ``None`` when the object has none (a key in its lock)."""
    s = obj.support
    if s is None:
        return None
    W = _pose(pose)
    return plane_collider(W[:3, :3] @ s.point + W[:3, 3], W[:3, :3] @ s.normal)


def hand_object_distances(hand: Hand, q, obj, pose=None) -> list[Distance]:
    """Signed distances of every body shape to every part of ``obj`` (hand's world frame;
    the object placed by ``pose``, default at the world's origin)."""
    return hand_collider(hand, q).distances(object_collider(obj, pose))


def hand_support_distance(hand: Hand, q, support: Collider) -> Distance:
    """The closest body shape to ``support`` (e.g. :func:`plane_collider`)."""
    return hand_collider(hand, q).closest(support)
