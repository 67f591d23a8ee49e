"""Every check a plan must pass, each with its measured value (mm, deg).

:func:`check_grasp_body` measures one hand's grasp (object frame) against the body
(:mod:`handsym.body`, posed by :mod:`handsym.grasp.synthesis.body`):

* ``penetration``: the deepest any shape of the hand enters the object (its signed distance
  field along every capsule's axis less the radius, and over the palm's hull; a pad may be
  pressed in by its compliance depth, other segments by 0.5 mm);
* ``finger-finger``: the smallest signed distance between shapes of different fingers
  (:func:`handsym.collision.self_distances`, which leaves out the neighbouring proximal
  phalanges: the model's MCPs are closer than a finger is thick); two soft sides may press
  into each other by two pad depths (4 mm), neighbouring fingers by that plus their
  proximal phalanges' overlap at the MCPs: fingers pressed through each other fail;
* ``finger order``: neighbouring long fingers keep their order (index to small) at their
  middle and distal phalanges: the smallest separation along the MCPs' order, negative when
  a finger crosses over its neighbour;
* ``finger-palm``: the smallest signed distance between a finger and the palm or a
  metacarpal inside it (same source; a metacarpal and the neighbouring finger's proximal
  phalanx, which meet at the MCPs, left out), at least minus the palm pad's depth;
* ``support``: the height of the hand's lowest point above the object's support plane (the
  table, the door…); nothing may go through it;
* ``contacts``: at least one contact; every contact on its segment's palmar (or, for a lateral
  pinch, radial) side within ``CONTACT_CONE_DEG``, pressed in at most its allowance;
* ``joint limits``: the largest excursion beyond a limit (deg);
* ``opposition`` (PG, PH, PI): the angle between the thumb's contact normal and the mean of
  the other fingers'; at least ``OPPOSITION_DEG`` = 60° (the thumb pushes across the part
  against the fingers, not alongside them).

A failed check carries a reason code (:data:`REASONS`) a population study can count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handsym.body import PADS
from handsym.collision import (
    hand_support_distance,
    plane_collider,
    self_distances,
)
from handsym.grasp.synthesis.body import (
    CONTACT_CONE_DEG,
    MCP_NEIGHBOURS,
    allowed_depth,
    body_depths,
    palm_pair,
    self_limit,
)
from handsym.grasp.synthesis.checks import CONTACT_TOL
from handsym.hand import Hand

__all__ = ["Check", "REASONS", "OPPOSITION_DEG", "check_grasp_body", "hands_opposition",
           "failed"]

#: reason code -> what it means (GraspError.reason, Plan.reason)
REASONS = {
    "penetration": "a shape of the hand enters the object deeper than its pad allows",
    "finger-finger": "fingers press into each other",
    "finger order": "a finger crosses over its neighbour",
    "finger-palm": "a finger presses into the palm",
    "support": "the hand goes through the object's support (table, door)",
    "contacts": "no contact, or a contact off the pad's palmar side or pressed too deep",
    "joint limits": "an angle outside its limits",
    "opposition": "the thumb does not oppose the fingers",
    "reach": "a finger cannot reach its contact",
    "geometry": "the object's geometry does not allow the grasp (e.g. a handle's opening too "
                "narrow for the fingers)",
    "stability": "the grasp would tip the object over",
}
#: deg: the thumb's contact normal at least this far from the mean of the fingers' (a thumb
#: alongside the fingers, as on a glass it lies parallel to, is within about 30°)
OPPOSITION_DEG = 60.0  #


@dataclass(frozen=True)
class Check:
    """One check of a plan: its measured ``value`` against ``limit`` (``unit``), where the
    worst case is (``where``), and whether it passed."""

    name: str
    value: float | None
    limit: float
    unit: str
    ok: bool
    where: str = ""
    side: str = "right"

    def __str__(self) -> str:
        v = "n/a" if self.value is None else f"{self.value:.2f}"
        return (f"{self.name}: {v} {self.unit} ({'ok' if self.ok else 'FAILS'}, limit "
                f"{self.limit:g}{' at ' + self.where if self.where else ''})")


def failed(checks) -> list[Check]:
    return [c for c in checks if not c.ok]


_LONG = ("index", "middle", "ring", "small")


def _finger_order(hand: Hand, q) -> tuple[float, str]:
    """The smallest separation (mm) of neighbouring long fingers along their MCPs' order
    (index to small), at the middles of their middle and distal phalanges: negative when a
    finger has crossed its neighbour."""
    P = hand.joint_positions(q)
    worst, where = np.inf, ""
    for a, b in zip(_LONG, _LONG[1:]):
        d = P[b][-4] - P[a][-4]  # MCP to MCP (base, MCP, PIP, DIP, tip: the last four)
        d = d / np.linalg.norm(d)
        for k, seg in ((-3, "middle"), (-2, "distal")):
            s = float((0.5 * (P[b][k] + P[b][k + 1]) - 0.5 * (P[a][k] + P[a][k + 1])) @ d)
            if s < worst:
                worst, where = s, f"{a} / {b} {seg}"
    return worst, where


def _opposition(contacts) -> float | None:
    th = [c.normal for c in contacts if c.finger == "thumb" and c.normal is not None]
    fi = [c.normal for c in contacts if c.finger != "thumb" and c.normal is not None]
    if not th or not fi:
        return None
    a, b = np.mean(th, axis=0), np.mean(fi, axis=0)
    if np.linalg.norm(a) < 1e-9 or np.linalg.norm(b) < 1e-9:
        return 180.0  # contacts all round: their normals cancel
    c = a @ b / np.linalg.norm(a) / np.linalg.norm(b)
    return math.degrees(math.acos(float(np.clip(c, -1.0, 1.0))))


def check_grasp_body(obj, hand: Hand, hg, *, support=None, needs_opposition=False,
                     tol: float = 1e-9) -> tuple[Check, ...]:
    """Every check of one hand's grasp ``hg`` (object frame). ``support``: (point, unit
    normal) of the plane the object rests on, object frame, or None."""
    side = hg.side
    T = hg.world_T_wrist
    out = []
    posed = hand.with_wrist_pose(T)  # the object's frame as the hand's world
    posed = hand.with_wrist_pose(T)  # the object's frame as the hand's world
    # penetration: the object's signed distance along every capsule's axis and over the
    # palm's hull (exact for the primitives' distance fields). Not coal's hand-object
    # distances: for a torus part they come out a hundred millimetres deep for shapes tens
    # of millimetres clear of it (handsym.collision, reported)
    f, s_, depth = max(body_depths(obj, hand, hg.q, T),
                       key=lambda x: x[2] - allowed_depth(x[1]))
    lim = allowed_depth(s_)
    out.append(Check("penetration", depth, lim, "mm", depth <= lim + 1e-6,
                     "palm" if f == "palm" else f"{f}_{s_}", side))
    # finger-finger and finger-palm: coal, without the pairs handsym.collision excludes
    selfd = [d for d in self_distances(posed, hg.q)
             if frozenset((d.shape_a, d.shape_b)) not in MCP_NEIGHBOURS]

    def limit(d):
        return self_limit(hand, d.shape_a, d.shape_b)

    ff = min((d for d in selfd if not palm_pair(d.shape_a, d.shape_b)),
             key=lambda d: d.distance - limit(d))
    out.append(Check("finger-finger", ff.distance, limit(ff), "mm", ff.distance >= limit(ff),
                     f"{ff.shape_a} / {ff.shape_b}", side))
    sep, where = _finger_order(hand, hg.q)
    out.append(Check("finger order", sep, 0.0, "mm", sep > 0.0, where, side))
    fp = min((d for d in selfd if palm_pair(d.shape_a, d.shape_b)), key=lambda d: d.distance)
    lim = -PADS["palm"].depth
    out.append(Check("finger-palm", fp.distance, lim, "mm", fp.distance >= lim,
                     f"{fp.shape_a} / {fp.shape_b}", side))
    if support is not None:
        d = hand_support_distance(posed, hg.q, plane_collider(*support))
        out.append(Check("support", d.distance, 0.0, "mm", d.distance >= -CONTACT_TOL,
                         d.shape_a, side))
    # contacts
    if hg.contacts:
        c = max(hg.contacts, key=lambda c: c.face_deg or 0.0)
        ang = float(c.face_deg or 0.0)
        deep = [k for k in hg.contacts if k.depth > allowed_depth(k.segment) + 1e-6]
        far = [k for k in hg.contacts if k.distance > CONTACT_TOL]
        ok = ang <= CONTACT_CONE_DEG and not deep and not far
        out.append(Check("contacts", ang, CONTACT_CONE_DEG, "deg", ok,
                         f"{c.finger} {c.segment} ({len(hg.contacts)} contacts)", side))
    else:
        out.append(Check("contacts", None, CONTACT_CONE_DEG, "deg", False, "no contact", side))
    # joint limits
    lim = hand.joint_limits
    over = float(np.degrees(max(0.0, (lim[:, 0] - hg.q).max(), (hg.q - lim[:, 1]).max())))
    out.append(Check("joint limits", over, 0.0, "deg", over <= math.degrees(tol) + 1e-9,
                     "", side))
    if needs_opposition:
        ang = _opposition(hg.contacts)
        out.append(Check("opposition", ang, OPPOSITION_DEG, "deg",
                         ang is not None and ang >= OPPOSITION_DEG,
                         "" if ang is not None else "the thumb or the fingers touch nothing",
                         side))
    return tuple(out)


def hands_opposition(grasps) -> Check:
    """A two-handed grasp's opposition: the angle (deg) between the two hands' mean contact
    normals (object frame), at least ``OPPOSITION_DEG`` (the hands press the part between
    them, as one hand's thumb presses against its fingers)."""
    means = [np.mean([c.normal for c in hg.contacts if c.normal is not None], axis=0)
             if any(c.normal is not None for c in hg.contacts) else None for hg in grasps]
    if any(m is None or np.linalg.norm(m) < 1e-9 for m in means):
        return Check("opposition", None, OPPOSITION_DEG, "deg", False,
                     "a hand touches nothing", "both")
    a, b = means
    c = a @ b / np.linalg.norm(a) / np.linalg.norm(b)
    ang = math.degrees(math.acos(float(np.clip(c, -1.0, 1.0))))
    return Check("opposition", ang, OPPOSITION_DEG, "deg", ang >= OPPOSITION_DEG,
                 "between the hands", "both")


def support_plane(obj):
    """(point, unit outward normal) of the object's support, object frame (mm), or None
    (``GraspObject.support``: the table under the object by default, a wall, or none)."""
    s = getattr(obj, "support", None)
    if s is None:
        return None
    return np.asarray(s.point, dtype=float), np.asarray(s.normal, dtype=float)
