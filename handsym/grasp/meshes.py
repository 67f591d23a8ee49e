"""Mesh parts of objects: a solid read from an STL, OBJ or PLY file by trimesh.

An object file's part ``shape = "mesh"`` names a ``file`` (relative to the object file), its
``unit`` (``"mm"`` or ``"m"``, required: a wrong unit is a thousandfold error) and an optional
``scale``; ``center``, ``axis`` and ``x_axis`` place the file's frame in the object frame as
for the primitives. :func:`load_mesh` checks the file and says what to fix; :class:`MeshSolid`
is the part: mass properties from the mesh (trimesh), a parametrization X(u, v) for the
grasp synthesis (the outermost surface point along the direction of spherical angles u, v
from the centre of mass) and exact signed distances (libigl's AABB tree, signed by the
pseudonormal at the closest point: :class:`_SignedDistance`); :mod:`handsym.collision` gives
its triangles to coal as a BVH. (A convex decomposition such as V-HACD's was tried and
dropped: on the shipped mug 5 % of the points of its surface came out more than 1.5 mm off,
up to 6.5 mm in the handle's hole, too coarse for 2 mm finger pads.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from handsym.grasp.shapes import Primitive

__all__ = ["MESH_SUFFIXES", "UNITS", "PLAUSIBLE_SIZE_MM", "MeshError",
           "load_mesh", "MeshSolid"]

MESH_SUFFIXES = (".stl", ".obj", ".ply")
UNITS = {"mm": 1.0, "m": 1000.0}
#: What a hand can grasp or touch: a mesh outside this size (largest extent, mm) is taken to
#: be in the wrong unit.
PLAUSIBLE_SIZE_MM = (5.0, 2500.0)


class MeshError(ValueError):
    """A mesh file that cannot be used; ``field`` and ``expected`` as for ObjectFileError."""

    def __init__(self, field: str, expected: str):
        self.field, self.expected = field, expected
        super().__init__(expected)


def load_mesh(path: Path, unit: str, scale: float = 1.0, field: str = "file"):
    """The mesh of ``path`` in mm, checked: a readable STL/OBJ/PLY, watertight, enclosing a
    volume, of a size plausible for ``unit``. Raises :class:`MeshError` saying what to fix."""
    import trimesh

    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshError(field, f"a mesh file ending in {', '.join(MESH_SUFFIXES)}, got "
                               f"'{path.name}'")
    if path.is_dir():
        raise MeshError(field, f"a mesh file: {path} is a folder")
    if not path.is_file():
        raise MeshError(field, f"an existing mesh file: {path} does not exist (the path is "
                               "relative to the object file)")
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for a damaged file
        raise MeshError(field, f"a readable mesh: {path} could not be read ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(field, f"a mesh with faces: {path} has none")
    if not mesh.is_watertight:
        uses = np.bincount(mesh.edges_unique_inverse)
        open_edges, shared = int(np.sum(uses == 1)), int(np.sum(uses > 2))
        if open_edges == 0 and shared > 0:
            # closed but not a manifold: trimesh's watertight test also needs every edge
            # in exactly two faces (e.g. two surfaces glued along an edge, doubled faces)
            raise MeshError(field, f"a watertight mesh (a closed manifold surface): {path} "
                                   f"has {shared} edge{'s' if shared != 1 else ''} shared by "
                                   "more than two faces; split it into separate closed "
                                   "surfaces or remove doubled faces (e.g. MeshLab) and "
                                   "export it again")
        raise MeshError(field, f"a watertight mesh (a closed surface): {path} has "
                               f"{open_edges} open edges; close its holes (e.g. trimesh's "
                               "repair.fill_holes, or MeshLab) and export it again")
    mesh.apply_scale(UNITS[unit] * scale)
    # a flat mesh's volume is 0 and trimesh divides by it for the centre of mass (numpy's
    # "invalid value" RuntimeWarning): the error below says it, not a warning
    with np.errstate(invalid="ignore", divide="ignore"):
        volume = float(mesh.volume)
    if not volume > 0 or not math.isfinite(volume):
        hint = ("its faces point inwards: fix their winding (trimesh.repair.fix_normals)"
                if volume < 0 else "it is flat")
        raise MeshError(field, f"a mesh that encloses a volume: {path} has volume "
                               f"{volume:.3g} mm³ ({hint})")
    size = float(mesh.extents.max())
    lo, hi = PLAUSIBLE_SIZE_MM
    if not lo <= size <= hi:
        other = "m" if size < lo else "mm"
        scaled = f" and scale = {scale:g}" if scale != 1 else ""
        raise MeshError("unit", f"a size a hand can grasp ({lo:g} mm to {hi / 1000:g} m): "
                                f"{path} is {size:.4g} mm across read with unit = '{unit}'"
                                f"{scaled}; is its unit '{other}'?")
    return mesh


class _SignedDistance:
    """Exact signed distances to a closed triangle mesh (mm), from libigl (Jacobson et al.,
    https://libigl.github.io): its AABB tree gives each point's closest point on the
    triangles and that triangle; the sign is the side of the angle-weighted pseudonormal at
    the closest point (the face's normal inside a face, the mean of the two faces' at an
    edge, the angle-weighted mean at a vertex: Baerentzen & Aanaes 2005, IEEE TVCG 11(3),
    exact for a watertight mesh, and what libigl's own ``signed_distance`` does, which
    rebuilds the tree on every call). 2-5 us a point, about a tenth of the k-d tree of
    surface samples and trimesh's ray test it replaced (the planner asks ~10^5 points a
    plan), and exact where those were up to 2.8 mm off near edges."""

    def __init__(self, mesh):
        import igl

        V = self.V = np.ascontiguousarray(mesh.vertices, dtype=float)
        F = self.F = np.ascontiguousarray(mesh.faces, dtype=np.int64)
        self.tree = igl.AABB()
        self.tree.init(V, F)
        self.face_normals = igl.per_face_normals(V, F)
        vertex_normals = igl.per_vertex_normals(
            V, F, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE, self.face_normals)
        # uniform: an edge's pseudonormal is the mean of its two faces' normals; EMAP maps
        # face f's edge k (opposite its corner k) at index f + k * len(F) to its row of EN
        edge_normals, _, emap = igl.per_edge_normals(
            V, F, igl.PER_EDGE_NORMALS_WEIGHTING_TYPE_UNIFORM)
        # per face, the pseudonormal of each feature a closest point can lie on, indexed by
        # which of its barycentric coordinates are zero (bit k: corner k's): none, the face;
        # one, the edge opposite that corner; two, the third corner's vertex
        n = len(F)
        table = np.repeat(self.face_normals[:, None, :], 8, axis=1)
        for k in range(3):
            table[:, 1 << k] = edge_normals[emap[np.arange(n) + k * n]]
            table[:, 7 - (1 << k)] = vertex_normals[F[:, k]]
        self._pseudonormals = table
        # barycentric coordinates (b1, b2) of a point x of face f: _to_bary[f] @ (x - corner 0)
        tri = V[F]
        E = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]], axis=1)  # (n, 2, 3)
        self._corner0 = np.ascontiguousarray(tri[:, 0])
        self._to_bary = np.linalg.solve(E @ E.transpose(0, 2, 1), E)

    def query(self, P: np.ndarray):
        """Signed distances (n,), closest faces (n,) and closest points (n, 3) of the points
        ``P`` (n, 3) mm, in the mesh's frame."""
        if len(P) == 0:
            return np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        P = np.ascontiguousarray(P, dtype=float)
        d2, face, C = self.tree.squared_distance(self.V, self.F, P)
        # which feature of its face the closest point is on: libigl clamps it onto an edge or
        # a vertex exactly, so 1e-9 only absorbs rounding
        b = np.einsum("nkj,nj->nk", self._to_bary[face], C - self._corner0[face])
        code = ((b[:, 0] + b[:, 1] > 1.0 - 1e-9) + 2 * (b[:, 0] < 1e-9)
                + 4 * (b[:, 1] < 1e-9))
        side = np.einsum("ij,ij->i", P - C, self._pseudonormals[face, code])
        d = np.sqrt(d2)
        return np.where(side < 0, -d, d), face, C


@dataclass(frozen=True)
class MeshSolid(Primitive):
    """A solid bounded by a watertight triangle mesh (mm, in its own frame: the file's)."""

    surface: object = field(repr=False, compare=False)  #: trimesh.Trimesh in the local frame
    file: str = ""  #: where it was read from (for messages and the decomposition's cache)
    kind = "mesh"
    epsilon = -1.0
    domain = ((0.0, 2 * math.pi), (1e-3, math.pi - 1e-3))

    def _local_point(self, u, v):
        """The outermost surface point along the ray from the centre of mass toward the
        direction of azimuth u and polar angle v (local frame)."""
        d = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
        flat = d.reshape(-1, 3)
        c = self.surface.center_mass
        locs, rays, _ = self.surface.ray.intersects_location(np.repeat(c[None], len(flat), 0),
                                                             flat, multiple_hits=True)
        t = np.zeros(len(flat))
        along = np.einsum("ij,ij->i", locs - c, flat[rays])
        np.maximum.at(t, rays, along)
        return (c + t[:, None] * flat).reshape(d.shape)

    @cached_property
    def _distance(self) -> _SignedDistance:
        """The exact signed distance to the triangles (libigl's AABB tree): built once per
        part, about 2 ms for the shipped meshes' 2-3 thousand faces."""
        return _SignedDistance(self.surface)

    def _local_sdf(self, p, bound: float = np.inf) -> np.ndarray:
        """Signed distance (mm, negative inside) of local points (..., 3): exact (libigl's
        closest point on the triangles, sign by the angle-weighted pseudonormal there), to
        rounding; values beyond ``bound`` (mm: a number, or an array broadcasting against
        the points' shape (...)) are clipped to ±``bound``."""
        flat = np.asarray(p, dtype=float).reshape(-1, 3)
        d = self._distance.query(flat)[0].reshape(np.shape(p)[:-1])
        return np.clip(d, -np.asarray(bound), bound)

    def signed_distance(self, p, bound: float = np.inf) -> np.ndarray:
        """Signed distance (mm) of points (..., 3) from the surface, negative inside; values
        beyond ``bound`` (a number or an array broadcasting against (...)) are clipped to
        ±``bound`` (a bound of the callers' interest; the query itself is exact)."""
        return self._local_sdf(self._to_local(p), bound=bound)

    def closest_point(self, p, iterations: int = 3) -> np.ndarray:
        """The surface point nearest each point (..., 3) mm: the primitives' projection along
        the distance's gradient, and where that ends farther from the point than its distance
        says (by more than 0.1 mm: near a sharp edge, where the sampled distance's gradient is
        not the surface's; on the screwdriver's flute lips 0.6 mm farther from a finger's
        axis), trimesh's exact closest point on the triangles (about 1 ms a point)."""
        from trimesh.proximity import closest_point

        p = np.asarray(p, dtype=float)
        c = super().closest_point(p, iterations)
        flat, cf = p.reshape(-1, 3), c.reshape(-1, 3)
        off = np.linalg.norm(flat - cf, axis=1) - np.abs(self.signed_distance(flat)) > 0.1
        if off.any():
            exact, _, _ = closest_point(self.surface, self._to_local(flat[off]))
            cf = cf.copy()
            cf[off] = self._to_world(exact)
        return cf.reshape(c.shape)

    def surface_normals(self, p, near: float = 3.0):
        """Outward unit normals (..., 3) at points ``p`` (..., 3) near the surface (object
        frame, mm): the normal of the face nearest each point, which is the gradient of
        :meth:`signed_distance` where that nearest point is inside the face. One AABB query,
        no finite differences. NaN rows for points farther than ``near`` from the surface
        (the caller differentiates those)."""
        flat = self._to_local(p).reshape(-1, 3)
        d, face, _ = self._distance.query(flat)
        out = self._distance.face_normals[face] @ self.rotation.T
        out[np.abs(d) > near] = np.nan
        return out.reshape(np.shape(p))

    @property
    def volume(self):
        return float(self.surface.volume)

    @property
    def centroid(self):
        return self._to_world(np.asarray(self.surface.center_mass, dtype=float))

    def _local_inertia_unit_mass(self):
        # trimesh: about the centre of mass, for density 1 (mass = volume)
        return np.asarray(self.surface.moment_inertia, dtype=float) / self.surface.volume

    @property
    def size(self):
        return float(np.sort(self.surface.extents)[1])  # across its middle dimension

    def local_mesh(self):
        return self.surface.copy()

    def convex_pieces(self) -> list[np.ndarray]:
        raise NotImplementedError("a mesh goes to coal as a BVH of its triangles "
                                  "(handsym.collision), not as convex pieces")
