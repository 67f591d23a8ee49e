"""The rules of thesis Section 5.7: elementary actions, one or two hands, number of fingers.

Elementary actions (Section 5.5): pull PL1..PL4, push PS1..PS5, pinch PI1..PI4, power grasp
PG, precision handling PH1..PH4, touch TO; the digit is the number of fingers besides the thumb
(pinch and precision handling) or the number of fingers (pull, push).

Also the judgement in advance of Section 5.5's "object final position" (eq. 5.10):
:func:`final_position_check`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from handsym.model import FINGER_NAMES

__all__ = ["ActionKind", "Action", "FINGER_BANDS", "finger_number", "hands_needed",
           "FOREARM_ARC_DEG", "WRIST_FLEXION_ARC_DEG", "WRIST_DEVIATION_ARC_DEG", "TRAVEL_TOL_MM",
           "FinalPositionCheck", "final_position_check"]


class ActionKind(enum.Enum):
    """The families of elementary actions (Section 5.5)."""

    PULL = "PL"
    PUSH = "PS"
    PINCH = "PI"
    POWER_GRASP = "PG"
    PRECISION_HANDLING = "PH"
    TOUCH = "TO"


#: How many fingers an action of each family may use (None: not numbered).
_COUNTS = {ActionKind.PULL: range(1, 5), ActionKind.PUSH: range(1, 6),
           ActionKind.PINCH: range(1, 5), ActionKind.PRECISION_HANDLING: range(1, 5),
           ActionKind.POWER_GRASP: None, ActionKind.TOUCH: None}


@dataclass(frozen=True)
class Action:
    """One elementary action, e.g. ``Action(ActionKind.PRECISION_HANDLING, 3)`` = PH3."""

    kind: ActionKind
    n: int | None = None

    def __post_init__(self):
        allowed = _COUNTS[self.kind]
        if allowed is None and self.n is not None:
            raise ValueError(f"{self.kind.value} takes no finger number")
        if allowed is not None and self.n not in allowed:
            raise ValueError(f"{self.kind.value} needs a finger number in "
                             f"{allowed.start}..{allowed.stop - 1}, got {self.n!r}")

    def __str__(self) -> str:
        return self.kind.value + ("" if self.n is None else str(self.n))

    @classmethod
    def parse(cls, text: str) -> Action:
        """``"PH3"`` -> Action(PRECISION_HANDLING, 3); ``"PG"``, ``"TO"``."""
        if not isinstance(text, str) or len(text) < 2:
            raise ValueError(f"an action is one of PL1..4, PS1..5, PI1..4, PG, PH1..4, TO; "
                             f"got {text!r}")
        try:
            kind = ActionKind(text[:2])
        except ValueError:
            raise ValueError(f"unknown action family {text[:2]!r}; valid: "
                             f"{', '.join(k.value for k in ActionKind)}") from None
        rest = text[2:]
        if not rest:
            return cls(kind, None)
        if not rest.isdigit():
            raise ValueError(f"bad finger number in action {text!r}")
        return cls(kind, int(rest))

    @property
    def fingers(self) -> tuple[str, ...]:
        """The fingers the action uses (thumb first where it takes part)."""
        k, n = self.kind, self.n
        if k in (ActionKind.POWER_GRASP,):
            return FINGER_NAMES
        if k is ActionKind.TOUCH:
            return ("index",)  # Section 5.7: touch uses the index
        if k in (ActionKind.PINCH, ActionKind.PRECISION_HANDLING):
            return ("thumb",) + _LONG_FINGERS[n]
        if k is ActionKind.PULL:
            return _LONG_FINGERS[n]
        return (_LONG_FINGERS[4] + ("thumb",))[:n]  # push: fingers, then the palm side thumb


#: Which long fingers take part, by number (thumb not counted).
_LONG = tuple(f for f in FINGER_NAMES if f != "thumb")  # the model's fingers, radial first
_LONG_FINGERS = {n: _LONG[:n] for n in range(1, len(_LONG) + 1)}

#: Section 5.7: precision handling of a sphere of equator radius rho (mm) -> fingers besides
#: the thumb. The thesis writes these bands as PL1..PL4 (a misprint: PL is pull) with shared
#: end points; a value on a shared end point takes the lower band.
FINGER_BANDS = ((1.0, 20.0, 1), (20.0, 40.0, 2), (40.0, 60.0, 3), (60.0, 90.0, 4))


def finger_number(rho: float) -> int:
    """Fingers besides the thumb for precision handling or pinch of size ``rho`` (mm).

    Raises ``ValueError`` outside 1..90 mm (the thesis gives no band there).
    """
    for lo, hi, n in FINGER_BANDS:
        if lo <= rho <= hi:
            return n
    raise ValueError(f"rho = {rho!r} mm is outside the finger-number bands of Section 5.7 "
                     "(1 <= rho <= 90 mm)")


def hands_needed(D: float, hl: float) -> int:
    """Section 5.7: two hands if the dimension to grasp D exceeds the hand length HL (mm)."""
    return 2 if D > hl else 1


# --------------------------------------------------------------------------------------------
# Eq. 5.10: the object's final position says in advance whether the task can be done
# --------------------------------------------------------------------------------------------

#: Ranges (deg) the hand's turn with the object must fit in, from "Normal Range of Motion
#: Reference Values" (American Society for Surgery of the Hand), the table the thesis's
#: Tables 2.3-2.5 quote: wrist extension/flexion 70/75 and radial/ulnar deviation 20/35
#: (thesis Table 2.3); forearm pronation/supination 70/85 (same table, not printed in the
#: thesis). Each is the whole arc: where in it the forearm or wrist starts is not known.
FOREARM_ARC_DEG = 70.0 + 85.0
WRIST_FLEXION_ARC_DEG = 70.0 + 75.0
WRIST_DEVIATION_ARC_DEG = 20.0 + 35.0
#: mm: an object whose centre of mass moves less than this stays where it is (the planner's
#: contact tolerance).
TRAVEL_TOL_MM = 0.5


@dataclass(frozen=True)
class FinalPositionCheck:
    """What eq. 5.10 (``x_f = B x_c``) asks of the hand that holds the object.

    ``B`` (4, 4) moves the object (world frame); ``travel`` (mm) is how far its centre of mass
    moves; the hand, holding on, turns with it: ``turn`` (deg) in all, split about the wrist
    frame's axes into ``forearm`` (y, pronation/supination), ``flexion`` (x) and ``deviation``
    (z, radial/ulnar), deg. ``feasible`` is True when the hand and forearm alone can follow
    (no travel; each part of the turn within its arc); otherwise ``needs`` lists the further
    actions (Section 5.5: "walking, advancing the body").
    """

    B: np.ndarray
    travel: float
    turn: float
    forearm: float
    flexion: float
    deviation: float
    feasible: bool
    needs: tuple[str, ...]

    @property
    def verdict(self) -> str:
        split = (f"forearm {self.forearm:+.0f}°, wrist flexion {self.flexion:+.0f}°, "
                 f"deviation {self.deviation:+.0f}°")
        turns = self.turn > 0.5
        if self.travel > TRAVEL_TOL_MM:
            what = f"the centre of mass moves {self.travel:.0f} mm"
            what += f", the object turning {self.turn:.0f}° ({split})" if turns else ""
        elif turns:
            what = f"the object turns {self.turn:.0f}° in place ({split})"
        else:
            what = "the object ends where it began"
        if self.feasible:
            return (f"final position (eq. 5.10): {what}: feasible in advance, the hand and "
                    "forearm can follow")
        return (f"final position (eq. 5.10): {what}: not feasible by the hand alone; needs "
                + "; ".join(self.needs))


def final_position_check(obj, object_T_wrist) -> FinalPositionCheck:
    """Judge the task in advance from the object's final position (Section 5.5, eq. 5.10).

    ``obj`` is a :class:`~handsym.grasp.object_types.GraspObject` (its ``final_transform`` is B),
    ``object_T_wrist`` (4, 4) the grasp's wrist pose in the object frame (mm).
    """
    from scipy.spatial.transform import Rotation

    B = np.asarray(obj.final_transform, dtype=float)
    x_c = np.asarray(obj.initial_position) + obj.center_of_mass
    travel = float(np.linalg.norm(B[:3, :3] @ x_c + B[:3, 3] - x_c))
    # the hand turns with the object; the same turn seen from the wrist (world = object axes
    # at the initial position)
    Rw = np.asarray(object_T_wrist)[:3, :3]
    R = Rw.T @ B[:3, :3] @ Rw
    turn = float(np.degrees(Rotation.from_matrix(R).magnitude()))
    forearm, flexion, deviation = Rotation.from_matrix(R).as_euler("YXZ", degrees=True)
    needs = []
    if travel > TRAVEL_TOL_MM:
        needs.append(f"the arm (or the body: walking, advancing) to carry it {travel:.0f} mm")
    for name, angle, arc in (("forearm rotation", forearm, FOREARM_ARC_DEG),
                             ("wrist flexion", flexion, WRIST_FLEXION_ARC_DEG),
                             ("wrist deviation", deviation, WRIST_DEVIATION_ARC_DEG)):
        if abs(angle) > arc:
            needs.append(f"a {name} of {abs(angle):.0f}° (more than its {arc:.0f}° arc): "
                         "regrasp or turn the body")
    return FinalPositionCheck(B, travel, turn, float(forearm), float(flexion), float(deviation),
                              not needs, tuple(needs))
