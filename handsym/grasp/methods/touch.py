"""Touch (Section 5.7): the index fingertip on the grasp point."""

from __future__ import annotations

from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.fingers import anchored, cupped_tips
from handsym.grasp.synthesis.geometry import palm_normal, rotation
from handsym.grasp.synthesis.types import HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES

__all__ = ["touch", "METHOD"]


def touch(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """The index fingertip on ``X(u, v)`` (Section 5.7: touch uses the index)."""
    N = part.shape.normal(*spec.at)
    R = rotation(-palm_normal(N), spec.fingers_along)  # the palm (-z) along N_H
    P0 = part.shape.point(*spec.at)
    tip = cupped_tips(hand)[FINGER_NAMES.index("index")]
    return anchored(hand, obj, R, {"index": P0}, ["index"], tip, side,
                     f"touch of the {part.name} with the index")


METHOD = GraspMethod("touch", touch)
