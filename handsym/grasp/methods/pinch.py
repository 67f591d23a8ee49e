"""Tip pinch: the thumb's fingertip on one face, the fingers' on the opposite face."""

from __future__ import annotations

import numpy as np

from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.fingers import anchored
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand

__all__ = ["pinch", "METHOD"]


def pinch(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """A tip pinch: the thumb's fingertip on the face at ``X(u, v)``, the fingers' on the
    opposite face (the key's lateral pinch of Figure 5.6 is :func:`lateral_pinch`)."""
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
