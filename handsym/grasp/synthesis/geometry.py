"""Frames and skeleton points shared by the grasp methods (object frame, mm)."""

from __future__ import annotations

import math

import numpy as np

from handsym.grasp.synthesis.types import GraspError
from handsym.hand import Hand
from handsym.model import FINGERS

__all__ = ["SAMPLES_PER_SEGMENT", "PALM_FACING_JACOBIAN", "palm_normal", "rotation", "pose",
           "segment_names", "chains", "sample_chain", "q_with", "segment_point", "phalanges",
           "closest_on_object"]

SAMPLES_PER_SEGMENT = 24

#: ∂(u, v)/∂(u1, v1) of the hand's surface parameters against the object's: the palm faces
#: the object, so one parameter runs the other way (eq. 5.5) and ε = -1 (eq. 5.7).
PALM_FACING_JACOBIAN = np.diag([1.0, -1.0])


def palm_normal(object_normal, jacobian=PALM_FACING_JACOBIAN) -> np.ndarray:
    """N_H = ε N_o with ε = sign |∂(u, v)/∂(u1, v1)| (eqs. 5.6, 5.7): the hand surface's unit
    normal from the object's, same orientation if the Jacobian is positive, opposed if
    negative. Raises ``ValueError`` for a singular reparametrization."""
    d = float(np.linalg.det(np.asarray(jacobian, dtype=float)))
    if abs(d) < 1e-12:
        raise ValueError("the reparametrization (u1, v1) -> (u, v) is singular: its Jacobian "
                         "determinant is 0")
    n = np.asarray(object_normal, dtype=float)
    return math.copysign(1.0, d) * n / np.linalg.norm(n)


def rotation(z_axis, y_hint) -> np.ndarray:
    """The rotation (3×3) whose z column is ``z_axis`` and y column ``y_hint`` made
    orthogonal to it. ``GraspError`` if they are parallel."""
    z = np.asarray(z_axis, dtype=float)
    z = z / np.linalg.norm(z)
    y = np.asarray(y_hint, dtype=float)
    y = y - z * (y @ z)
    if np.linalg.norm(y) < 1e-9:
        raise GraspError("fingers_along is parallel to the surface normal at the grasp point; "
                         "give a direction along the surface", "geometry")
    y = y / np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def pose(R, o) -> np.ndarray:
    """The 4×4 transform of rotation ``R`` and origin ``o`` (mm)."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, o
    return T


def segment_names(finger: str) -> tuple[str, ...]:
    return FINGERS[finger].segments


def chains(hand: Hand, q, T) -> dict[str, np.ndarray]:
    """Per finger the skeleton points base -> joints -> fingertip (k, 3) in the object frame
    (``T`` = the wrist's pose there), coincident points dropped."""
    return {f: P @ T[:3, :3].T + T[:3, 3] for f, P in hand.joint_positions(q).items()}


def sample_chain(P, n=SAMPLES_PER_SEGMENT) -> np.ndarray:
    """``n`` points along each segment of the polyline ``P`` (k, 3)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.concatenate([P[k] + s * (P[k + 1] - P[k]) for k in range(len(P) - 1)])


def q_with(hand: Hand, q, finger, qf) -> np.ndarray:
    """``q`` (25,) with ``finger``'s angles replaced by ``qf``."""
    q = np.array(q, dtype=float)
    q[list(hand.finger_joints(finger))] = qf
    return q


def segment_point(hand: Hand, q, finger, segment, s) -> np.ndarray:
    """The point at fraction ``s`` along a segment of ``finger``'s skeleton (wrist frame, mm)."""
    P = chains(hand, q, np.eye(4))[finger]
    k = segment_names(finger).index(segment)
    return P[k] + s * (P[k + 1] - P[k])


def phalanges(P, finger, names) -> np.ndarray:
    """The skeleton points (k, 3) of ``finger``'s consecutive segments ``names`` from its
    chain ``P`` (as :func:`chains` gives it)."""
    k = segment_names(finger).index(names[0])
    return P[k:k + len(names) + 1]


def closest_on_object(obj, p):
    """The point of ``obj``'s surface nearest ``p`` (object frame, mm), over its parts."""
    best, bd = None, np.inf
    for part in obj.parts.values():
        c = part.shape.closest_point(p)
        d = abs(float(part.shape.signed_distance(p)))
        if d < bd:
            best, bd = c, d
    return best
