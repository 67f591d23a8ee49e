"""What is computed for each hand of a population: one small study class per question.

A study is a frozen dataclass with ``name``, ``columns`` (its result columns besides the hand's
``hand``, ``hl``, ``hb``, ``group``) and ``evaluate(hl, hb, rng) -> dict``; the engine
(:mod:`.engine`) calls it for every hand, on whichever worker, with a generator seeded by the
study's seed and the hand's index, so a hand's row never depends on where it ran.

The grasp verdict lives behind ONE function, :func:`grasp_outcome`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from handsym.model import FINGER_NAMES

if TYPE_CHECKING:
    from handsym.grasp.object_types import GraspObject
    from handsym.hand import Hand

__all__ = ["Study", "failure_reason", "grasp_outcome", "Accommodation", "Reach", "WorkspaceVolume",
           "occupancy"]

#: Failure reasons: the first pattern that matches a GraspError's message names the reason.
_REASONS = (
    (r"tip it over", "tips over"),
    (r"outside their limits", "joint limits"),
    (r"penetrates|starts inside|cannot be kept out", "penetration"),
    (r"does not reach|out of reach", "contact not reached"),
    (r"opening|do not pass through", "handle opening"),
    (r"no (placement|palm distance|wrist placement|posture)", "no placement"),
)


#: A seed or generator for a hand's random draws (the engine seeds one per hand).
Rng = int | np.random.Generator | None


class Study(Protocol):
    """What :func:`handsym.population.run` runs for each hand: a small frozen dataclass with a
    ``name``, the result ``columns`` it adds, ``evaluate(hl, hb, rng)`` returning one value
    per column (HL and HB in mm) and, optionally, ``describe()`` (the parameters that make a
    run resumable)."""

    name: str
    columns: tuple[str, ...]

    def evaluate(self, hl: float, hb: float, rng: Rng = None) -> dict:
        """{column: value} for the hand of length ``hl`` and breadth ``hb`` (mm)."""


def failure_reason(message: str) -> str:
    """A short category for a planner failure message (``"other"`` if none fits)."""
    for pattern, reason in _REASONS:
        if re.search(pattern, message):
            return reason
    return "other"


def grasp_outcome(hand: Hand, obj: GraspObject, task: str, *, physics: bool = True,
                  **attributes: str) -> tuple[bool, str]:
    """Does ``hand`` grasp ``obj`` for ``task``? ``(ok, reason)``: ``reason`` is "" when ok,
    else a short category and, after ": ", the details.

    The one place the verdict is made: :func:`handsym.grasp.plan` with the wrist placed for
    the grasp; a :class:`~handsym.grasp.GraspError` is a failure (category from
    :func:`failure_reason`), and so is a plan that is not reachable, any failed entry of the
    plan's ``checks`` (the grasp-body verdicts, where the planner provides them), infeasible
    ``statics`` (the contacts cannot hold the task's load within the fingers' strength) and,
    with ``physics`` and where the planner has the physics check (``plan(..., verify=True)``),
    a grasp that drops the object in simulation. A drop whose grasp lists other ways of
    making it (``Plan.variant``: a wrap's obliquities) is judged by the planner's own gate,
    ``plan(..., verify=True)`` (those ways, then the object's other grasps), as
    :func:`handsym.grasp.planner.gate_again` does for the command line; other drops stand.
    """
    from handsym.grasp import GraspError, plan

    kwargs = dict(attributes)
    has_gate = _accepts(plan, "verify")
    if has_gate:  # the physics check runs last, only for grasps that pass the others
        kwargs["verify"] = False
    try:
        p = plan(hand, obj, task, **kwargs)
    except GraspError as exc:  # the planner's reason code where it gives one
        msg = str(exc).splitlines()[0]
        return False, f"{getattr(exc, 'reason', None) or failure_reason(msg)}: {msg}"
    if getattr(p, "feasible", True) is False:  # plan(..., strict=False)
        return False, f"{p.reason or 'other'}: {p.explanation.splitlines()[-1]}"
    if not p.reachable:
        return False, "contact not reached: the wrist cannot be placed for the grasp"
    for name, detail in _failed_checks(getattr(p, "checks", None)):
        return False, f"{name}: {detail}"
    if hasattr(type(p), "statics"):
        st = p.statics
        if st is not None and getattr(st, "feasible", True) is False:
            return False, f"too weak: {getattr(st, 'verdict', 'the load cannot be held')}"
    if physics and has_gate:
        p = _physics_gate(p)
        if p.verified is False and getattr(p, "variant", ""):
            # the grasp's other ways (a wrap's other obliquities): the planner's own gate's
            # verdict (planner.gate_again's, through the plan() this module was given)
            p = plan(hand, obj, task, **{**kwargs, "verify": True})
    if physics and getattr(p, "verified", None) is False:
        detail = getattr(p.physics, "verdict", None) or _physics_line(p.explanation)
        return False, f"drops the object: {detail}"
    return True, ""


def _physics_gate(p):
    """``p`` with the planner's physics check run (``handsym.grasp.assess.verify``)."""
    from handsym.grasp import assess

    return assess.verify(p)


def _accepts(f, name: str) -> bool:
    import inspect

    try:
        return name in inspect.signature(f).parameters
    except (TypeError, ValueError):
        return False


def _failed_checks(checks):
    """(name, detail) of each failed check in a plan's ``checks``: a mapping name -> verdict
    or an iterable of check objects with ``ok`` (or ``passed``) and ``name``."""
    if not checks:
        return
    items = checks.items() if hasattr(checks, "items") else (
        (getattr(c, "name", type(c).__name__), c) for c in checks)
    for name, c in items:
        ok = c if isinstance(c, bool) else getattr(c, "ok", getattr(c, "passed", True))
        if not ok:
            detail = getattr(c, "reason", None) or getattr(c, "verdict", None) or str(c)
            detail = str(detail).splitlines()[0].removeprefix(f"{name}: ")
            yield str(name), detail


def _physics_line(explanation: str) -> str:
    lines = [ln for ln in str(explanation).splitlines() if "physics" in ln.lower()]
    return lines[-1] if lines else "the object moved in the physics check"


def _hand(hl, hb, side="right"):
    from handsym.hand import Hand

    return Hand(float(hl), float(hb), side=side)


@dataclass(frozen=True)
class Accommodation:
    """Can each hand grasp ``obj`` for ``task``? Columns ``ok`` (bool), ``reason`` (the
    category, "" when ok) and ``detail`` (the planner's message)."""

    obj: str
    task: str
    attributes: tuple = ()  #: ((name, value), ...) decision inputs, e.g. (("temperature", "hot"),)
    side: str = "right"
    physics: bool = True  #: run the physics check where the planner has it
    name: str = field(default="accommodation", init=False)
    columns: tuple = field(default=("ok", "reason", "detail"), init=False)

    def evaluate(self, hl: float, hb: float, rng: Rng = None) -> dict:
        """One row of :attr:`columns` for the hand ``hl`` x ``hb`` (mm)."""
        ok, why = grasp_outcome(_hand(hl, hb, self.side), _object(self.obj), self.task,
                                physics=self.physics, **dict(self.attributes))
        reason, _, detail = why.partition(": ")
        return {"ok": ok, "reason": reason, "detail": detail}

    def describe(self) -> dict:
        """The parameters that identify a run of this study (its resume manifest)."""
        return {"study": self.name, "object": self.obj, "task": self.task,
                "attributes": dict(self.attributes), "side": self.side, "physics": self.physics}


_OBJECTS: dict = {}


def _object(name):
    """Load a library object once per process (workers keep it between hands)."""
    from handsym.grasp import load_object

    if name not in _OBJECTS:
        _OBJECTS[name] = load_object(name)
    return _OBJECTS[name]


@dataclass(frozen=True)
class Reach:
    """Do the fingertips reach given points? ``points`` is ((finger, (x, y, z)), ...) in mm in
    the wrist frame of a hand of ``scale_hl`` mm, scaled by HL / ``scale_hl`` for each hand when
    ``scale_hl`` is given (a panel designed for a hand of that length), else fixed in space.
    Columns ``ok`` (every point reached), ``reached`` (how many) and ``worst_mm`` (the largest
    distance to a point not reached, 0 if all were)."""

    points: tuple
    scale_hl: float | None = None
    name: str = field(default="reach", init=False)
    columns: tuple = field(default=("ok", "reached", "worst_mm"), init=False)

    def __post_init__(self):
        if not self.points:
            raise ValueError("points must name at least one (finger, (x, y, z)) target")
        for f, p in self.points:
            if f not in FINGER_NAMES:
                raise ValueError(f"unknown finger {f!r}; valid: {', '.join(FINGER_NAMES)}")
            if np.shape(p) != (3,) or not np.isfinite(np.asarray(p, dtype=float)).all():
                raise ValueError(f"the {f}'s point must be 3 finite coordinates in mm, got {p!r}")

    def evaluate(self, hl: float, hb: float, rng: Rng = None) -> dict:
        """One row of :attr:`columns` for the hand ``hl`` x ``hb`` (mm)."""
        hand = _hand(hl, hb)
        s = 1.0 if self.scale_hl is None else float(hl) / self.scale_hl
        reached, worst = 0, 0.0
        for f, p in self.points:
            ok, d = hand.reachable(f, s * np.asarray(p, dtype=float), tol=0.5)
            reached += bool(ok)
            worst = max(worst, 0.0 if ok else float(d))
        return {"ok": reached == len(self.points), "reached": reached, "worst_mm": worst}

    def describe(self) -> dict:
        """The parameters that identify a run of this study (its resume manifest)."""
        return {"study": self.name, "points": [[f, list(map(float, p))] for f, p in self.points],
                "scale_hl": self.scale_hl}


@dataclass(frozen=True)
class WorkspaceVolume:
    """Workspace volume of each finger's tip and the thumb-opposition volume (mm³).

    Each finger: 2**``log2_postures`` postures of its joints (the other joints neutral) from a
    scrambled Sobol sequence over its joint-limit box (seeded by the hand's generator),
    fingertips in the wrist frame, voxelised on one grid of ``voxel`` mm shared by the five
    fingers; the occupancy is closed (one dilation and erosion) and its enclosed holes filled
    (scipy.ndimage), which removes the sampling gaps smaller than a voxel. The volume is the
    occupied voxels' count × voxel³. Thumb opposition with finger f: the voxels occupied by
    both (the thumb's envelope ∩ f's). The estimate converges from below as the sample grows:
    at the defaults (2**17, 4 mm) it is within about 4 % (index), 8 % (thumb) and 10 %
    (thumb ∩ index) of the 2**19 value (docs/population.md). Columns ``<finger>_mm3`` and
    ``thumb_<finger>_mm3``.
    """

    log2_postures: int = 17
    voxel: float = 4.0
    name: str = field(default="workspace_volume", init=False)

    def __post_init__(self):
        if not (isinstance(self.log2_postures, int) and 4 <= self.log2_postures <= 24):
            raise ValueError(f"log2_postures must be a whole number in 4..24, got "
                             f"{self.log2_postures!r}")
        if not (math.isfinite(self.voxel) and self.voxel > 0):
            raise ValueError(f"voxel must be a positive length in mm, got {self.voxel!r}")

    @property
    def columns(self) -> tuple:
        """``<finger>_mm3`` per finger, then ``thumb_<finger>_mm3`` per opposed finger."""
        return tuple(f"{f}_mm3" for f in FINGER_NAMES) + tuple(
            f"thumb_{f}_mm3" for f in FINGER_NAMES if f != "thumb")

    def evaluate(self, hl: float, hb: float, rng: Rng = None) -> dict:
        """One row of :attr:`columns` for the hand ``hl`` x ``hb`` (mm), sampled with ``rng``."""
        from scipy.stats import qmc

        hand = _hand(hl, hb)
        rng = np.random.default_rng(rng)
        tips = {}
        for f in FINGER_NAMES:
            J = list(hand.finger_joints(f))
            lim = hand.joint_limits[J]
            U = qmc.Sobol(len(J), scramble=True, seed=rng).random_base2(self.log2_postures)
            Q = np.tile(hand.neutral_posture, (len(U), 1))
            Q[:, J] = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * U
            tips[f] = hand.fingertip(f, Q)
        grids = occupancy(tips, self.voxel)
        v3 = self.voxel**3
        out = {f"{f}_mm3": float(grids[f].sum()) * v3 for f in FINGER_NAMES}
        for f in FINGER_NAMES:
            if f != "thumb":
                out[f"thumb_{f}_mm3"] = float((grids["thumb"] & grids[f]).sum()) * v3
        return out

    def describe(self) -> dict:
        """The parameters that identify a run of this study (its resume manifest)."""
        return {"study": self.name, "log2_postures": self.log2_postures, "voxel_mm": self.voxel}


def occupancy(points: dict, size: float, close: bool = True) -> dict:
    """Boolean voxel grids (one shared grid of edge ``size`` mm) of point sets ``{name: (N, 3)}``
    (mm); with ``close`` each is closed morphologically and its enclosed holes are filled."""
    from scipy import ndimage

    if not (math.isfinite(size) and size > 0):
        raise ValueError(f"voxel size must be a positive length in mm, got {size!r}")
    allp = np.vstack(list(points.values()))
    lo = np.floor(allp.min(0) / size) * size - 2 * size  # margin: closing must not clip
    shape = tuple(np.ceil((allp.max(0) + 2 * size - lo) / size).astype(int) + 1)
    out = {}
    for name, P in points.items():
        g = np.zeros(shape, dtype=bool)
        idx = np.floor((np.asarray(P, dtype=float) - lo) / size).astype(np.int64)
        g[idx[:, 0], idx[:, 1], idx[:, 2]] = True
        if close:
            g = ndimage.binary_fill_holes(ndimage.binary_closing(g))
        out[name] = g
    return out
