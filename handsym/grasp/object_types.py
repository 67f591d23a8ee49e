"""What an object is (thesis Section 5.5), as immutable data: its parts, supports, grasps per
grasp type, decision network and the physical quantities derived from them (volume, weight,
centre of mass, inertia; mm, N, kg). :mod:`handsym.grasp.objects` reads these from TOML files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from handsym.errors import HandsymError
from handsym.grasp.decision import DecisionNetwork
from handsym.grasp.shapes import Primitive

__all__ = ["GRAVITY", "HEAVY_WEIGHT_N", "ObjectFileError", "Part", "GraspSpec", "StabilitySpec",
           "SUPPORT_KINDS", "Support", "GraspObject"]

GRAVITY = 9.80665  # m/s²
#: Objects heavier than this are "heavy" for the decision unless the file says otherwise (N).
#: The thesis makes weight a two-valued input of the decision (heavy = 1 / normal = -1, the
#: mug's example in Section 5.7) and the weight W = V0·γ (Section 5.4) but gives no threshold
#: between them: 10 N (about 1 kg) is this project's choice, with no source; an object file's
#: ``weight_class`` overrides it (the 643 g mug says "heavy").
HEAVY_WEIGHT_N = 10.0


class ObjectFileError(HandsymError, ValueError):
    """A malformed object file: says which file, which field and what was expected."""

    def __init__(self, path, field: str, expected: str, got=None):
        self.path, self.field, self.expected = str(path), field, expected
        msg = f"{path}: field '{field}': expected {expected}"
        if got is not None:
            msg += f", got {got!r}"
        super().__init__(msg)


@dataclass(frozen=True)
class Part:
    """A named part of an object: a primitive, plus the size ``rho`` (mm) used to choose the
    number of fingers (Section 5.7; defaults to the primitive's radius)."""

    name: str
    shape: Primitive
    rho: float


@dataclass(frozen=True)
class GraspSpec:
    """How to grasp the object for one grasp type (the decision network's output)."""

    name: str
    part: str
    action: str  #: a family ("PH") numbered by the rules, or a full action ("PH3", "PG")
    method: str  #: one of METHODS (see :mod:`.methods`)
    #: (u, v) on the part: the palm faces this point's normal (None: the planner searches)
    at: tuple[float, float] | None
    #: direction the fingers point, object frame (None: the planner searches)
    fingers_along: tuple[float, float, float] | None
    fingers: tuple[str, ...] | None  #: overrides the fingers the action would use
    heavy_action: str | None  #: the action for a heavy object (e.g. "PG" for a side grasp)
    heavy_method: str | None  #: the method for the heavy action (default: ``method``)
    options: MappingProxyType  #: method-specific numbers (alpha_deg, standoff, ...)


@dataclass(frozen=True)
class StabilitySpec:
    """For the tipping check of an upright object (Section 5.5)."""

    base_radius: float  #: mm
    push_force: float  #: N, the push a touch or pull exerts


#: The kinds of support an object file may name (``[support] kind = ...``).
SUPPORT_KINDS = ("table", "wall", "none")


@dataclass(frozen=True)
class Support:
    """What the object rests on or stands out of: the solid half-space behind the plane
    through ``point`` (mm, object frame) with unit outward ``normal`` (the side the hand is
    on). ``kind`` is "table" (the default: the plane z = 0 under the object, normal +z) or
    "wall" (e.g. the door a lever handle stands out of). An object with ``kind = "none"``
    (a key in its lock) has ``GraspObject.support = None``."""

    kind: str
    point: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class GraspObject:
    """An object with its attributes (Section 5.5). Lengths mm, masses g, weights N.

    The object frame has z up; ``initial_position`` places its origin in the world (mm).
    """

    name: str
    description: str
    source: str
    parts: MappingProxyType  # name -> Part
    density: float  #: g/cm³
    temperature: str | None
    fragility: str | None
    tasks: tuple[str, ...]
    initial_position: np.ndarray
    final_position: np.ndarray
    decision: DecisionNetwork
    grasps: MappingProxyType  # grasp type -> GraspSpec
    stability: StabilitySpec | None
    weight_class_override: str | None
    #: how the object is turned at its final position: (axis x, y, z in the object frame, deg)
    final_turn: tuple = (0.0, 0.0, 1.0, 0.0)
    #: the table under it by default; None when nothing supports it (see :class:`Support`)
    support: Support | None = None

    @property
    def final_transform(self) -> np.ndarray:
        """B of eq. 5.10, ``x_f = B x_c`` (4, 4), world frame: the object from its initial to
        its final position, turned by ``final_turn`` about its frame's origin."""
        *axis, deg = self.final_turn
        from scipy.spatial.transform import Rotation

        final = np.eye(4)
        final[:3, :3] = Rotation.from_rotvec(math.radians(deg) * np.asarray(axis)
                                             / np.linalg.norm(axis)).as_matrix()
        final[:3, 3] = self.final_position
        initial = np.eye(4)
        initial[:3, 3] = self.initial_position
        return final @ np.linalg.inv(initial)

    @property
    def volume(self) -> float:
        """mm³ (the sum over parts; parts are taken not to overlap)."""
        return sum(p.shape.volume for p in self.parts.values())

    @property
    def mass(self) -> float:
        """g."""
        return self.volume * self.density * 1e-3

    @property
    def specific_weight(self) -> float:
        """γ = density · g, N/mm³."""
        return self.density * 1e-6 * GRAVITY  # g/cm³ -> kg/mm³ -> N/mm³

    @property
    def weight(self) -> float:
        """W = V · γ (Section 5.4), N."""
        return self.volume * self.specific_weight

    @property
    def weight_class(self) -> str:
        """The decision's weight attribute: the file's ``weight_class``, else "heavy" above
        :data:`HEAVY_WEIGHT_N` (10 N, this project's choice), else "normal"."""
        if self.weight_class_override is not None:
            return self.weight_class_override
        return "heavy" if self.weight > HEAVY_WEIGHT_N else "normal"

    @property
    def center_of_mass(self) -> np.ndarray:
        """(3,) mm in the object frame (the parts' centroids weighted by volume)."""
        vols = np.array([p.shape.volume for p in self.parts.values()])
        cents = np.array([p.shape.centroid for p in self.parts.values()])
        return vols @ cents / vols.sum()

    @property
    def inertia(self) -> np.ndarray:
        """(3, 3) inertia tensor about the centre of mass, g·mm² (parallel-axis sum)."""
        c = self.center_of_mass
        total = np.zeros((3, 3))
        for p in self.parts.values():
            m = p.shape.volume * self.density * 1e-3
            d = p.shape.centroid - c
            total += p.shape.inertia(m) + m * (d @ d * np.eye(3) - np.outer(d, d))
        return total

    def signed_distance(self, p, bound: float = np.inf) -> np.ndarray:
        """Signed distance (mm) of object-frame points (..., 3) to the whole object; points
        farther than ``bound`` from a mesh part may get ±``bound`` for it (see
        :meth:`~handsym.grasp.shapes.Primitive.signed_distance`)."""
        return np.min([part.shape.signed_distance(p, bound=bound)
                       for part in self.parts.values()], axis=0)

    def summary(self) -> str:
        return (f"{self.name}: {self.description} | parts {', '.join(self.parts)} | tasks "
                f"{', '.join(self.tasks)} | V = {self.volume / 1e3:.1f} cm³, W = "
                f"{self.weight:.2f} N")
