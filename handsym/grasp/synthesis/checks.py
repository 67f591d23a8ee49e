"""The body checks a grasp method runs while it searches (object frame, mm).

A capsule of the body (:mod:`.body`) that enters the object deeper than its segment allows
(a pad's compliance depth, else ``PENETRATION_TOL``), an angle outside its limits, or a contact
off its target, too deep or off the segment's palmar side is a :class:`GraspError`, never a
result. The plan's full list of checks (finger–finger, support, opposition…) is
:mod:`handsym.grasp.verify`.
"""

from __future__ import annotations

import numpy as np

from handsym.grasp.synthesis.body import (
    CONTACT_CONE_DEG,
    PENETRATION_TOL,
    _axis_points,
    allowed_depth,
    body_depths,
    chain_segments,
)
from handsym.grasp.synthesis.geometry import q_with
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand

__all__ = ["CONTACT_TOL", "PENETRATION_TOL", "penetrations", "finger_depths", "enters",
           "check_grasp", "contact_problem"]

CONTACT_TOL = 0.5  #: mm: an achieved contact lies this near its target


def penetrations(obj, hand: Hand, q, T) -> list[tuple[str, str, float]]:
    """Shapes of the body that enter the object deeper than they allow: (finger or "palm",
    segment, depth mm)."""
    return [(f, s, d) for f, s, d in body_depths(obj, hand, q, T) if d > allowed_depth(s)]


def finger_depths(obj, hand: Hand, q, T, finger) -> list[tuple[str, float]]:
    """(segment, depth mm) of ``finger``'s capsules in posture ``q`` (25,)."""
    fr = np.einsum("ij,...jk->...ik", T, hand.frames(q)[finger])
    return [(seg, float(r - obj.signed_distance(_axis_points(p0, p1)).min()))
            for seg, p0, p1, r, _ in chain_segments(hand, fr, finger)]


def enters(hand: Hand, obj, q, T, finger, qf) -> bool:
    """Does ``finger`` with angles ``qf`` (the rest of ``q`` kept) enter the object?"""
    return any(d > allowed_depth(s)
               for s, d in finger_depths(obj, hand, q_with(hand, q, finger, qf), T, finger))


def contact_problem(c) -> str | None:
    """Why contact ``c`` is not a valid pad contact (a sentence), or None."""
    if c.distance > CONTACT_TOL:
        return f"the {c.finger} does not reach its contact: {c.distance:.1f} mm away"
    if c.depth > allowed_depth(c.segment) + 1e-6:
        return (f"the object presses {c.depth:.1f} mm into the {c.finger}'s {c.segment} "
                f"segment (at most {allowed_depth(c.segment):g} mm)")
    if c.face_deg is not None and c.face_deg > CONTACT_CONE_DEG:
        return (f"the {c.finger}'s {c.segment} contact is {c.face_deg:.0f}° from its {c.face} "
                f"normal (at most {CONTACT_CONE_DEG:g}°): not on its {c.face} side")
    return None


def check_grasp(obj, hand: Hand, hg: HandGrasp) -> None:
    """Raise :class:`GraspError` (carrying ``hg``) for penetration, limits or a contact that
    is not a pad on the surface (off its target, pressed too deep, not palmar)."""
    try:
        _check_grasp(obj, hand, hg)
    except GraspError as exc:
        exc.grasp = hg
        raise


def _check_grasp(obj, hand: Hand, hg: HandGrasp) -> None:
    lim = hand.check_limits(hg.q, tol=1e-9)
    if not lim.ok:
        raise GraspError(f"joint angles outside their limits: {lim}", "joint limits")
    pen = penetrations(obj, hand, hg.q, hg.world_T_wrist)
    if pen:
        f, s, d = max(pen, key=lambda x: x[2] - allowed_depth(x[1]))
        who = "palm" if f == "palm" else f"{f}'s {s} segment"
        raise GraspError(f"the {hand.side} {who} penetrates the object by {d:.1f} mm "
                         f"(at most {allowed_depth(s):g} mm)", "penetration")
    for c in hg.contacts:
        why = contact_problem(c)
        if why:
            raise GraspError(why, "reach" if c.distance > CONTACT_TOL else "contacts")
