"""Geometric primitives of grasped objects: parametric surfaces X(u, v) and their unit normals.

Thesis Section 5.5 describes an object's surface S by a regular parametrization
``X(u, v)`` (eq. 5.1: ``|X_u × X_v| != 0``), its tangents ``X_u``, ``X_v`` (eq. 5.3) and the unit
normal ``N_o = X_u × X_v / |X_u × X_v|`` (eq. 5.4). Each primitive here gives that
parametrization (vectorised over arrays of u, v), the partial derivatives, the normal by
eq. 5.4, a signed distance (negative inside: used to find contacts that penetrate), the
closest surface point, and the mass properties of the solid (volume, centroid, inertia).

Every primitive lives in its own local frame: ``center`` (mm) and a rotation whose third
column is ``axis``. Lengths are mm, angles rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["frame_from_axis", "SingularParametrization", "Primitive", "Sphere", "Cylinder",
           "Box", "Torus", "SHAPES", "SHAPE_FIELDS"]


def frame_from_axis(axis, x_hint=None) -> np.ndarray:
    """A rotation (3, 3) whose third column is the unit ``axis`` (first column near ``x_hint``)."""
    z = np.asarray(axis, dtype=float)
    n = np.linalg.norm(z)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"axis must be a non-zero vector, got {axis!r}")
    z = z / n
    x = np.array([1.0, 0.0, 0.0]) if x_hint is None else np.asarray(x_hint, dtype=float)
    x = x - z * (x @ z)
    if np.linalg.norm(x) < 1e-9:
        x = np.array([0.0, 1.0, 0.0]) - z * z[1]
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class SingularParametrization(ValueError):
    """X(u, v) has no normal at the point asked (eq. 5.1 fails: X_u × X_v = 0)."""


@dataclass(frozen=True)
class Primitive:
    """Base class: a solid in a local frame (``center`` mm, ``rotation`` 3×3)."""

    center: np.ndarray = field(repr=False)
    rotation: np.ndarray = field(repr=False)

    kind = "primitive"
    #: ε of eq. 5.7: +1 if X_u × X_v points out of the solid for this parametrization, -1 if
    #: the parameters run the other way (the normal is then ε X_u × X_v / |X_u × X_v|).
    epsilon = 1.0
    #: parameter ranges ((u_min, u_max), (v_min, v_max))
    domain = ((0.0, 1.0), (0.0, 1.0))

    # -- to be provided by each primitive (all in the local frame) --------------------------
    def _local_point(self, u, v) -> np.ndarray:
        raise NotImplementedError

    def _local_sdf(self, p) -> np.ndarray:
        raise NotImplementedError

    # -- the common machinery -----------------------------------------------------------------
    def _to_world(self, p):
        return p @ self.rotation.T + self.center

    def _to_local(self, p):
        return (np.asarray(p, dtype=float) - self.center) @ self.rotation

    def point(self, u, v) -> np.ndarray:
        """X(u, v): surface points (..., 3) in mm for parameter arrays u, v (broadcast)."""
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        return self._to_world(self._local_point(u, v))

    def tangents(self, u, v, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """X_u and X_v (eq. 5.3), (..., 3) each, by central differences of X(u, v)."""
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        xu = (self.point(u + h, v) - self.point(u - h, v)) / (2 * h)
        xv = (self.point(u, v + h) - self.point(u, v - h)) / (2 * h)
        return xu, xv

    def normal(self, u, v) -> np.ndarray:
        """Unit outward normal N_o = X_u × X_v / |X_u × X_v| (eq. 5.4), (..., 3).

        Raises ``ValueError`` at a singular point of the parametrization (eq. 5.1 fails).
        """
        n, regular = self.regular_normals(u, v)
        if not np.all(regular):
            raise SingularParametrization(f"the parametrization of this {self.kind} is "
                                          "singular there (|X_u × X_v| = 0, eq. 5.1)")
        return n

    def regular_normals(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """The unit outward normals (..., 3) as :meth:`normal`, and where X(u, v) is regular
        (..., bool); the normal is NaN where it is not (a search over the domain drops those
        points: a mesh's X(u, v) where rays from its centre of mass miss it, a ring's hole)."""
        xu, xv = self.tangents(u, v)
        n = np.cross(xu, xv)
        norm = np.linalg.norm(n, axis=-1, keepdims=True)
        regular = norm[..., 0] >= 1e-9
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(regular[..., None], self.epsilon * n / norm, np.nan), regular

    def signed_distance(self, p, bound: float = np.inf) -> np.ndarray:
        """Signed distance (mm) of points (..., 3) from the surface: negative inside.
        ``bound``: the caller needs distances only up to it (a mesh then answers ±bound for
        points farther away, which is cheaper); the exact primitives ignore it."""
        return self._local_sdf(self._to_local(p))

    def closest_point(self, p, iterations: int = 3) -> np.ndarray:
        """The surface point nearest to each point (..., 3), by projection along the gradient."""
        p = np.asarray(p, dtype=float)
        q = p.copy()
        for _ in range(iterations):
            g = self.sdf_gradient(q)
            q = q - self.signed_distance(q)[..., None] * g
        return q

    def sdf_gradient(self, p, h: float = 1e-5) -> np.ndarray:
        """Unit gradient of the signed distance (the outward normal for points on S)."""
        p = np.asarray(p, dtype=float)
        g = np.stack([(self.signed_distance(p + h * e) - self.signed_distance(p - h * e)) / (2 * h)
                      for e in np.eye(3)], axis=-1)
        return g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-12)

    # -- mass properties (of the homogeneous solid) -------------------------------------------
    @property
    def volume(self) -> float:
        """mm³."""
        raise NotImplementedError

    @property
    def centroid(self) -> np.ndarray:
        """Centre of the solid (mm): the centre of mass for a homogeneous solid."""
        return np.asarray(self.center, dtype=float)

    def _local_inertia_unit_mass(self) -> np.ndarray:
        raise NotImplementedError

    def inertia(self, mass: float) -> np.ndarray:
        """Inertia tensor (3, 3) about the centroid, mass × mm² (in the parent frame)."""
        R = self.rotation
        return mass * R @ self._local_inertia_unit_mass() @ R.T

    @property
    def size(self) -> float:
        """The largest dimension to grasp across, D (mm), used by the one-or-two-hands rule."""
        raise NotImplementedError

    def local_mesh(self):
        """The solid's surface as a ``trimesh.Trimesh`` in its local frame (mm)."""
        raise NotImplementedError

    def convex_pieces(self) -> list[np.ndarray]:
        """Convex pieces (each a (k, 3) point array in the local frame, mm) whose union is
        the solid: what :mod:`handsym.collision` gives coal. A convex primitive is one piece."""
        return [np.asarray(self.local_mesh().vertices, dtype=float)]

    def mesh(self):
        """The solid's surface as a ``trimesh.Trimesh`` in the parent frame (mm)."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.rotation, self.center
        return self.local_mesh().apply_transform(T)

    def sample_surface(self, n: int = 24) -> np.ndarray:
        """(n, n, 3) grid of surface points over the parameter domain (for drawing)."""
        (u0, u1), (v0, v1) = self.domain
        u, v = np.meshgrid(np.linspace(u0, u1, n), np.linspace(v0, v1, n), indexing="ij")
        return self.point(u, v)


@dataclass(frozen=True)
class Sphere(Primitive):
    """A ball of radius ``radius``: X(u, v) = c + r (cos u sin v, sin u sin v, cos v)."""

    radius: float  #: mm (required: no silent default)
    kind = "sphere"
    epsilon = -1.0
    domain = ((0.0, 2 * math.pi), (1e-3, math.pi - 1e-3))

    def _local_point(self, u, v):
        r = self.radius
        return np.stack([r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v),
                         r * np.cos(v)], axis=-1)

    def _local_sdf(self, p):
        return np.linalg.norm(p, axis=-1) - self.radius

    @property
    def volume(self):
        return 4.0 / 3.0 * math.pi * self.radius ** 3

    def _local_inertia_unit_mass(self):
        return np.eye(3) * 0.4 * self.radius ** 2

    @property
    def size(self):
        return 2.0 * self.radius

    def local_mesh(self):
        import trimesh

        return trimesh.creation.icosphere(subdivisions=4, radius=self.radius)


@dataclass(frozen=True)
class Cylinder(Primitive):
    """A solid circular cylinder, radius ``radius``, height ``height``, centred on ``center``.

    Its lateral surface: X(u, v) = c + (r cos u, r sin u, v), v in [-h/2, h/2].
    """

    radius: float  #: mm
    height: float  #: mm
    kind = "cylinder"

    @property
    def domain(self):
        return ((0.0, 2 * math.pi), (-self.height / 2, self.height / 2))

    def _local_point(self, u, v):
        r = self.radius
        return np.stack([r * np.cos(u), r * np.sin(u), v], axis=-1)

    def _local_sdf(self, p):
        d = np.stack([np.hypot(p[..., 0], p[..., 1]) - self.radius,
                      np.abs(p[..., 2]) - self.height / 2], axis=-1)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=-1)
        return outside + np.minimum(np.max(d, axis=-1), 0.0)

    @property
    def volume(self):
        return math.pi * self.radius ** 2 * self.height

    def _local_inertia_unit_mass(self):
        r2, h2 = self.radius ** 2, self.height ** 2
        a = (3 * r2 + h2) / 12.0
        return np.diag([a, a, r2 / 2.0])

    @property
    def size(self):
        return 2.0 * self.radius

    def local_mesh(self):
        import trimesh

        return trimesh.creation.cylinder(radius=self.radius, height=self.height, sections=64)

    def axis_line(self) -> tuple[np.ndarray, np.ndarray]:
        """A point on the axis and the unit axis direction (parent frame)."""
        return np.asarray(self.center, dtype=float), self.rotation[:, 2].copy()


@dataclass(frozen=True)
class Box(Primitive):
    """A rectangular box of edge lengths ``extent`` (mm) along its local x, y, z.

    X(u, v): the direction of spherical angles (u azimuth, v polar) scaled onto the box (a
    regular parametrization of each face; its normal is the face's, singular on the edges).
    """

    extent: tuple  #: (3,) mm
    kind = "box"
    epsilon = -1.0
    domain = ((0.0, 2 * math.pi), (1e-3, math.pi - 1e-3))

    def _local_point(self, u, v):
        d = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
        half = np.asarray(self.extent, dtype=float) / 2.0
        with np.errstate(divide="ignore"):
            t = np.min(np.where(np.abs(d) > 1e-15, half / np.abs(d), np.inf), axis=-1)
        return d * t[..., None]

    def _local_sdf(self, p):
        q = np.abs(p) - np.asarray(self.extent, dtype=float) / 2.0
        return (np.linalg.norm(np.maximum(q, 0.0), axis=-1)
                + np.minimum(np.max(q, axis=-1), 0.0))

    @property
    def volume(self):
        a, b, c = self.extent
        return float(a * b * c)

    def _local_inertia_unit_mass(self):
        a, b, c = (float(e) ** 2 for e in self.extent)
        return np.diag([b + c, a + c, a + b]) / 12.0

    @property
    def size(self):
        # The grasp goes across the box: its middle dimension (the largest is held along).
        return float(sorted(self.extent)[1])

    def local_mesh(self):
        import trimesh

        return trimesh.creation.box(extents=np.asarray(self.extent, dtype=float))


@dataclass(frozen=True)
class Torus(Primitive):
    """A torus (or an arc of one: a handle, a rim) about the local z axis.

    ``major_radius`` R from the axis to the tube's centre, ``minor_radius`` r of the tube,
    ``arc`` (rad) of the tube kept, centred on the local +x direction (2π: a full ring); an
    arc's ends are rounded (half-balls of the tube's radius).
    X(u, v) = c + ((R + r cos v) cos u, (R + r cos v) sin u, r sin v), |u| <= arc/2.
    """

    major_radius: float  #: mm
    minor_radius: float  #: mm
    arc: float = 2 * math.pi
    kind = "torus"

    @property
    def domain(self):
        return ((-self.arc / 2, self.arc / 2), (0.0, 2 * math.pi))

    def _local_point(self, u, v):
        R, r = self.major_radius, self.minor_radius
        w = R + r * np.cos(v)
        return np.stack([w * np.cos(u), w * np.sin(u), r * np.sin(v)], axis=-1)

    def _local_sdf(self, p):
        R, r = self.major_radius, self.minor_radius
        phi = np.arctan2(p[..., 1], p[..., 0])
        half = self.arc / 2
        phi_c = np.clip(phi, -half, half)
        # nearest point of the tube's centre circle (arc)
        c = np.stack([R * np.cos(phi_c), R * np.sin(phi_c), np.zeros_like(phi_c)], axis=-1)
        return np.linalg.norm(p - c, axis=-1) - r

    @property
    def _capped(self) -> bool:
        return self.arc < 2 * math.pi - 1e-12

    @property
    def volume(self):
        # the tube along the arc (Pappus), plus the two half-balls that round its ends
        tube = self.arc * self.major_radius * math.pi * self.minor_radius ** 2
        return tube + (4.0 / 3.0 * math.pi * self.minor_radius ** 3 if self._capped else 0.0)

    @property
    def centroid(self):
        # Pappus for the tube; each end cap's centroid lies 3r/8 beyond its end (parent frame)
        R, r, half = self.major_radius, self.minor_radius, self.arc / 2
        if not self._capped:
            return self._to_world(np.zeros(3))
        tube = self.arc * R * math.pi * r ** 2
        caps = 4.0 / 3.0 * math.pi * r ** 3
        x_tube = R * math.sin(half) / half
        x_caps = R * math.cos(half) - 3 * r / 8 * math.sin(half)
        x = (tube * x_tube + caps * x_caps) / (tube + caps)
        return self._to_world(np.array([x, 0.0, 0.0]))

    def _local_inertia_unit_mass(self):
        # Full-torus formula about its own centre; an arc is approximated by it (the handle's
        # inertia is small beside the body's).
        R2, r2 = self.major_radius ** 2, self.minor_radius ** 2
        a = (5 * r2 / 8 + R2 / 2)
        return np.diag([a, a, R2 + 3 * r2 / 4])

    def local_mesh(self):
        """64 x 32 facets (a chord error under 0.3 % of the radii); an arc is the revolved
        tube and the two balls that close it (for drawing: three closed surfaces, not one)."""
        import trimesh

        R, r = self.major_radius, self.minor_radius
        if not self._capped:
            return trimesh.creation.torus(R, r, major_sections=64, minor_sections=32)
        v = np.linspace(0.0, 2 * math.pi, 32, endpoint=False)
        profile = np.column_stack([R + r * np.cos(v), r * np.sin(v)])
        sections = max(4, int(64 * self.arc / (2 * math.pi)))
        tube = trimesh.creation.revolve(np.vstack([profile, profile[:1]]), angle=self.arc,
                                        sections=sections)
        tube.apply_transform(trimesh.transformations.rotation_matrix(-self.arc / 2, [0, 0, 1]))
        caps = [trimesh.creation.icosphere(3, r).apply_translation(
            [R * math.cos(a), R * math.sin(a), 0.0]) for a in (-self.arc / 2, self.arc / 2)]
        return trimesh.util.concatenate([tube, *caps])

    def convex_pieces(self) -> list[np.ndarray]:
        """The tube cut into pieces of at most 15 deg of arc, each the hull of its two end
        cross-sections (48-gons circumscribing the tube's circle, their outer half pushed out
        from the axis by 1/cos of half the piece's arc so that the outer chords stay outside
        the tube; the inner chords are inside the hole), plus the end balls of an arc. The
        union contains the torus and exceeds it by at most (R + r)(1/cos 7.5 deg - 1) +
        r (1/cos 3.75 deg - 1), under 0.9 % of R + r."""
        import trimesh

        R, r = self.major_radius, self.minor_radius
        n = max(2, math.ceil(self.arc / math.radians(15.0) - 1e-9))
        phis = np.linspace(-self.arc / 2, self.arc / 2, n + 1)
        stretch = 1.0 / math.cos((phis[1] - phis[0]) / 2)
        v = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
        rc = r / math.cos(math.pi / 48)  # the 48-gon circumscribes the circle
        w = (R + rc * np.cos(v)) * np.where(np.cos(v) >= 0, stretch, 1.0)
        z = rc * np.sin(v)
        out = [np.vstack([np.column_stack([w * math.cos(p), w * math.sin(p), z]) for p in (a, b)])
               for a, b in zip(phis[:-1], phis[1:])]
        if self._capped:
            ball = np.asarray(trimesh.creation.icosphere(2, rc / math.cos(math.radians(12)))
                              .vertices)
            out += [ball + [R * math.cos(p), R * math.sin(p), 0.0] for p in (phis[0], phis[-1])]
        return out

    @property
    def size(self):
        # a handle (an arc) is grasped across its tube; a whole ring (a rim) across the ring
        if self.arc < 2 * math.pi - 1e-12:
            return 2.0 * self.minor_radius
        return 2.0 * (self.major_radius + self.minor_radius)


SHAPES = {"sphere": Sphere, "cylinder": Cylinder, "box": Box, "torus": Torus}

#: The fields each primitive takes from an object file besides center/axis/x_axis.
SHAPE_FIELDS = {
    "sphere": ("radius",),
    "cylinder": ("radius", "height"),
    "box": ("extent",),
    "torus": ("major_radius", "minor_radius"),
}
