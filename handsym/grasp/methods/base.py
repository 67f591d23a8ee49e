"""The interface every grasp method implements."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["GraspMethod"]


@dataclass(frozen=True)
class GraspMethod:
    """One way of synthesising a grasp.

    ``synthesize(hand, obj, spec, part, fingers, side)`` returns a
    :class:`~handsym.grasp.synthesis.HandGrasp` (object frame) or raises
    :class:`~handsym.grasp.synthesis.GraspError`. ``fingertip_targets``: the contacts are
    fingertip targets, which the planner may re-solve by whole-hand IK (least discomfort);
    False for methods that close the fingers until contact. ``shapes``: the primitive kinds
    the method applies to (``None``: any), used when the planner chooses a method itself.
    ``opposition``: the thumb must oppose the fingers. ``mirrors_site``: a file's site (the
    right hand's) is mirrored for a lone left hand by reversing ``fingers_along`` (the
    planner does it; a method that mirrors its own direction, as the hook, leaves it False).
    ``variants(spec)``: the ways of making the grasp that the spec's options list, in the
    order to try them, as ``(label, spec)`` pairs each with one value (the wrap's obliquities);
    the planner makes the first, and the next only when the body checks refuse it or the
    physics check drops the object (None: the spec as it is)."""

    name: str
    synthesize: Callable
    fingertip_targets: bool = True
    shapes: tuple[str, ...] | None = None
    opposition: bool = False
    mirrors_site: bool = False
    variants: Callable | None = None

    def __call__(self, hand, obj, spec, part, fingers, side="right"):
        return self.synthesize(hand, obj, spec, part, fingers, side=side)
