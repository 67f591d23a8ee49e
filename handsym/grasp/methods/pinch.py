"""Tip pinch: the thumb's fingertip on one face, the fingers' on the opposite face."""

from __future__ import annotations

import numpy as np

from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import support_height
from handsym.grasp.synthesis.checks import CONTACT_TOL
from handsym.grasp.synthesis.fingers import anchored
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand

__all__ = ["pinch", "METHOD"]


#: (deg): how far above a lying cylinder's axis the pinch's two contacts are, tried in turn,
#: and how far the fingers point down from across it: low enough for the line between the
#: contacts to lie in their friction cones (within atan μ = 26.6° of their normals: 20° can
#: lift the pen, 35° only press it), high enough for the fingertips to stay off the table (a
#: 5 mm pen: at 20° the largest hand's pads go 0.8 mm into the table, at 35° they clear it).
LYING_CONTACT_DEG = (20.0, 35.0)
LYING_TILT_DEG = (0.0, 20.0)


def _lying(obj, part) -> bool:
    """Is ``part`` a cylinder lying on the object's support (its axis within 10° of the
    support's plane)?"""
    s = getattr(obj, "support", None)
    if part.shape.kind != "cylinder" or s is None or s.kind != "table":
        return False
    axis = part.shape.rotation[:, 2]
    return abs(float(axis @ np.asarray(s.normal, dtype=float))) < np.sin(np.radians(10.0))


def _lying_pinch(hand: Hand, obj, spec, part, fingers, side) -> HandGrasp:
    """A thin cylinder lying on the table (a pen) picked up from above: the palm toward the
    table, the thumb's and the fingers' pads on either side of it, above its axis by
    :data:`LYING_CONTACT_DEG` (a pinch through the axis would put the fingertips under the
    table), at the site's position ``v`` along it (its middle without a site)."""
    sh = part.shape
    n = np.asarray(obj.support.normal, dtype=float)
    a = sh.rotation[:, 2] - n * (sh.rotation[:, 2] @ n)
    a /= np.linalg.norm(a)
    w = np.cross(n, a)  # across the cylinder, level
    v = 0.0 if spec.at is None else float(np.clip(spec.at[1], -sh.height / 2 + 15.0,
                                                  sh.height / 2 - 15.0))
    c = sh.center + a * v * float(np.sign(sh.rotation[:, 2] @ a))
    others = [f for f in fingers if f != "thumb"]
    what = f"pinch of the {part.name} from above, between thumb and {', '.join(others)}"
    last = None
    for deg in LYING_CONTACT_DEG:
        th = np.radians(deg)
        targets = {"thumb": c + sh.radius * (-np.cos(th) * w + np.sin(th) * n)}
        for k, f in enumerate(others):  # further fingers beside the first, along the axis
            targets[f] = c + sh.radius * (np.cos(th) * w + np.sin(th) * n) - a * 12.0 * k
        for tilt in np.radians(LYING_TILT_DEG):
            y = np.cos(tilt) * w - np.sin(tilt) * n  # the fingers across it, tilted down
            R = np.column_stack([a, y, np.cross(a, y)])
            try:
                hg = anchored(hand, obj, R, targets, fingers, np.array([-35.0, 100.0, -45.0]),
                              side, f"{what} ({deg:g}° above its axis)", tries=40, deep=True)
            except GraspError as exc:
                last = exc
                continue
            low = support_height(obj, hand, hg.q, hg.world_T_wrist)
            if low >= -CONTACT_TOL:
                return hg
            last = GraspError(f"the {what} ({deg:g}° above its axis) goes {-low:.1f} mm "
                              "through the table", "support", hg)
    raise last


def pinch(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """A tip pinch: the thumb's fingertip on the face at ``X(u, v)``, the fingers' on the
    opposite face (the key's lateral pinch of Figure 5.6 is :func:`lateral_pinch`); a
    cylinder lying on the table is pinched from above (:func:`_lying_pinch`)."""
    if _lying(obj, part):
        return _lying_pinch(hand, obj, spec, part, fingers, side)
    N = part.shape.normal(*spec.at)
    P0 = part.shape.point(*spec.at)
    c = part.shape.centroid
    P1 = P0 - 2.0 * ((P0 - c) @ N) * N
    # the thumb side (-x of the wrist) toward the face's normal
    y = np.asarray(spec.fingers_along, dtype=float)
    y = y - N * (y @ N)
    y /= np.linalg.norm(y)
    x = -N
    R = np.column_stack([x, y, np.cross(x, y)])
    others = [f for f in fingers if f != "thumb"]
    what = f"pinch of the {part.name} between thumb and {', '.join(others)}"
    # On a thin part a fingertip in the middle of the face may lay its distal segment along
    # the face (inside the part): points of the opposite face nearer its edges come next.
    z = np.cross(x, y)
    shifts = [(0.0, 0.0)] + [(a, b) for a in (-8.0, 8.0, 0.0) for b in (-8.0, 8.0, 0.0)
                             if (a, b) != (0.0, 0.0)]
    last = None
    for a, b in shifts:
        targets = {"thumb": P0}
        for k, f in enumerate(others):
            p = P1 + a * y + b * z + y * (-12.0 * k)  # further fingers below the first
            targets[f] = part.shape.closest_point(p)
        try:
            return anchored(hand, obj, R, targets, fingers, np.array([-35.0, 100.0, -45.0]),
                             side, what, tries=40 if (a, b) == (0.0, 0.0) else 10, deep=True)
        except GraspError as exc:
            last = exc
    raise last


METHOD = GraspMethod("pinch", pinch, opposition=True)
