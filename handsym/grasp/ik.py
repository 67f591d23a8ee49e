"""Fingertip inverse kinematics for the planner.

The one joint-limited least-squares core of the project (:mod:`handsym.lsq`), started from a
few postures at once (one mapped call of the generated iteration per chunk), some of them the
sampled postures whose fingertips lie nearest the target; for a point of the distal pad the
same core on a CasADi function built from the generated frames (:func:`point_function`).
The result is checked by forward kinematics: a finger that does not reach its target is
reported with the distance left, never as reached.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from handsym import backend_function, functions, lsq
from handsym.clouds import posture_cloud
from handsym.hand import Hand
from handsym.model import FINGERS

__all__ = ["FingerSolution", "cloud", "nearest_sampled", "pad_point", "point_function",
           "solve_lsq", "solve_pad", "pad_pose_function", "solve_finger", "finger_reach",
           "n_joints"]


@dataclass(frozen=True)
class FingerSolution:
    finger: str
    q: np.ndarray  #: the finger's own joint angles (n,), rad
    distance: float  #: |fingertip - target|, mm
    solver: str


def _seeds(hand, finger: str) -> np.ndarray:
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    neutral = hand.neutral_posture[idx]
    mid = (lo + hi) / 2
    return np.clip(np.array([neutral, mid, 0.5 * (neutral + mid), lo + 0.2 * (hi - lo),
                             lo + 0.7 * (hi - lo)]), lo, hi)


def cloud(hand: Hand, n: int = 20000):
    """Random postures within the limits and their fingertips: ((n, 25), (n, 5, 3) wrist
    frame, mm), the whole hand's :func:`handsym.clouds.posture_cloud` (cached per model).
    Used as a reach pre-filter and as IK starting points."""
    return posture_cloud(hand, "hand", n)


def nearest_sampled(hand: Hand, finger: str, target, k: int = 4) -> np.ndarray:
    """The finger's angles (k, n) of the sampled postures whose fingertip is nearest target."""
    from handsym.model import FINGER_NAMES

    Q, tips = cloud(hand)
    d = np.linalg.norm(tips[:, FINGER_NAMES.index(finger)] - target, axis=1)
    near = np.argpartition(d, min(k, len(d) - 1))[:k]  # the k nearest, in order: no full sort
    return Q[near[np.argsort(d[near])]][:, list(hand.finger_joints(finger))]


def pad_point(hand: Hand, finger: str, Q, pad: tuple[float, float]):
    """A point fixed on the distal phalanx, for postures ``Q`` (N, 25): at fraction
    ``pad[0]`` along the segment (DIP/IP centre 0, fingertip 1) and ``pad[1]`` mm off its axis
    toward its palmar side. Returns the point (N, 3) and its Jacobian (N, 3, n), wrist frame
    (the function of :func:`point_function`, mirrored for a left hand)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    qf = Q[:, list(hand.finger_joints(finger))]
    p = np.r_[hand.parameters(finger), pad]
    P, J = point_function(finger).map(len(qf))(qf.T, p)
    P = np.asarray(P).T.reshape(-1, 3)
    J = np.asarray(J).reshape(3, len(qf), -1).transpose(1, 0, 2)  # [J_1 | J_2 | ...]
    if hand.side == "left":
        P, J = P * [-1.0, 1.0, 1.0], J * np.array([-1.0, 1.0, 1.0])[:, None]
    return P, J


@cache
def point_function(finger: str) -> ca.Function:
    """CasADi ``(q (n,), p (n_params + 2,)) -> (point (3,), J (3, n))`` of a point fixed on
    ``finger``'s distal phalanx (right hand's wrist frame, mm): the last two parameters are its
    fraction along the segment (0 at the DIP/IP centre, 1 at the fingertip) and its offset
    (mm) toward the segment's palmar side (as :func:`handsym.body.segment_arrays`: the side
    flexion moves toward; for the thumb the IP frame's z axis, ``THUMB_PAD_NORMAL``). Built
    from the generated ``<finger>_frames``, its Jacobian by CasADi's differentiation: the
    function :func:`handsym.lsq.build` takes."""
    frames = functions.function(f"{finger}_frames")
    n, npar = frames.size1_in(0), frames.size1_in(1)
    q, p = ca.SX.sym("q", n), ca.SX.sym("p", npar + 2)
    M = frames(q, p[:npar])
    k = len(FINGERS[finger].dh)  # the distal phalanx runs from frame k - 1 to frame k
    a, b = M[:3, 4 * (k - 1) + 3], M[:3, 4 * k + 3]
    z = M[:3, 4 * (k - 1) + 2]
    palmar = z if finger == "thumb" else ca.cross(z, b - a)
    palmar = palmar / ca.norm_2(palmar)
    point = a + p[npar] * (b - a) + p[npar + 1] * palmar
    return ca.Function(f"{finger}_pad_point", [q, p], [point, ca.jacobian(point, q)])


@cache
def pad_pose_function(finger: str) -> ca.Function:
    """As :func:`point_function` with a third extra parameter w (mm): ``(q, p) -> ((point,
    w palmar) (6,), J (6, n))``: the pad point and its palmar normal scaled by w, for a least
    squares that also turns the pad to face a surface (target: the surface point and
    ``-w`` times its outward normal)."""
    frames = functions.function(f"{finger}_frames")
    n, npar = frames.size1_in(0), frames.size1_in(1)
    q, p = ca.SX.sym("q", n), ca.SX.sym("p", npar + 3)
    M = frames(q, p[:npar])
    k = len(FINGERS[finger].dh)
    a, b = M[:3, 4 * (k - 1) + 3], M[:3, 4 * k + 3]
    z = M[:3, 4 * (k - 1) + 2]
    palmar = z if finger == "thumb" else ca.cross(z, b - a)
    palmar = palmar / ca.norm_2(palmar)
    out = ca.vertcat(a + p[npar] * (b - a) + p[npar + 1] * palmar, p[npar + 2] * palmar)
    return ca.Function(f"{finger}_pad_pose", [q, p], [out, ca.jacobian(out, q)])


@cache
def _lsq(finger: str, pad, backend: str = "auto") -> ca.Function:
    """The least-squares iteration of the finger's fingertip (``pad`` None), a pad point
    (True) or a pad point and its facing ("pose"), compiled unless ``backend`` is "vm"
    (:mod:`handsym.backend_function`: the same floats, some 8x faster)."""
    if pad == "pose":
        F = lsq.build(pad_pose_function(finger), len(FINGERS[finger].parameters) + 3,
                      name=f"{finger}_pad_pose_lsq")
    elif pad:
        F = lsq.build(point_function(finger), len(FINGERS[finger].parameters) + 2,
                      name=f"{finger}_pad_lsq")
    else:
        F = lsq.build(functions.function(f"{finger}_jacobian"),
                      len(FINGERS[finger].parameters), name=f"{finger}_grasp_lsq")
    return backend_function.compiled(F, backend)


def solve_pad(hand: Hand, finger: str, point, normal, pad: tuple[float, float],
              weight: float = 15.0, tol: float = 1e-2,
              along: tuple[float, ...] = ()) -> FingerSolution:
    """The finger's angles that put the pad point ``pad`` (:func:`point_function`) on the
    surface point ``point`` (3,) with the pad facing the surface (its palmar normal along
    ``-normal``, the surface's outward unit normal; wrist frame, mm): a least squares of
    position and ``weight`` mm times the normals' difference (seeds as :func:`solve_lsq`),
    then the position alone polished from its result (the facing stays close). ``distance``
    is the pad point's, mm. ``along``: further fractions along the phalanx to try, in order,
    when the pad's own point does not reach (the pulp runs out to the fingertip)."""
    for s in along:
        sol = solve_pad(hand, finger, point, normal, pad, weight, tol)
        if sol.distance <= tol:
            return sol
        pad = (s, pad[1])
    point, normal = np.asarray(point, dtype=float), np.asarray(normal, dtype=float)
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    Z0 = np.clip(np.concatenate([_seeds(hand, finger), nearest_sampled(hand, finger, point)]),
                 lo, hi)
    m = np.array([-1.0, 1.0, 1.0]) if hand.side == "left" else np.ones(3)
    t = np.r_[point * m, -weight * normal * m]
    p = np.r_[hand.parameters(finger), pad, weight]
    res = lsq.solve(_lsq(finger, "pose", hand.backend), np.repeat(t[None], len(Z0), 0), Z0,
                    lo, hi, p, stop=tol / 10.0, far=lsq.FAR_FRACTION * finger_reach(hand, finger))
    # the position polished from every seed; of those that reach, the one facing best
    seeds = np.r_[res.z[np.argsort(res.distance)[:4]], Z0]
    pos = lsq.solve(_lsq(finger, True, hand.backend), np.repeat(t[None, :3], len(seeds), 0),
                    seeds, lo, hi, p[:-1], stop=tol / 10.0,
                    far=lsq.FAR_FRACTION * finger_reach(hand, finger))
    P, J = pad_point(hand, finger, _full(hand, finger, pos.z), (pad[0], 0.0))
    Pn, _ = pad_point(hand, finger, _full(hand, finger, pos.z), (pad[0], 1.0))
    facing = np.einsum("ij,j->i", Pn - P, -normal)  # cos of the pad normal from -normal
    score = np.where(pos.distance < tol, -facing, np.inf)
    k = int(np.argmin(score)) if np.isfinite(score).any() else int(np.argmin(pos.distance))
    return FingerSolution(finger, pos.z[k].copy(), float(pos.distance[k]), "least squares")


def solve_lsq(hand: Hand, finger: str, target, tol: float = 1e-3,
              fixed: dict | None = None,
              pad: tuple[float, float] | None = None, seeds=None) -> FingerSolution:
    """The finger's angles that put its fingertip (or with ``pad`` a point of the distal
    phalanx, :func:`point_function`) on ``target`` (3,) mm, wrist frame: the joint-limited
    least squares of :mod:`handsym.lsq` from several seeds at once (neutral, mid-range and the
    sampled postures whose fingertips lie nearest the target). ``fixed`` maps chain positions
    of the finger to angles held constant (e.g. ``{0: 0.0}`` keeps the ab/ad at 0). Among the
    seeds that reach within ``tol``, the one nearest the neutral posture wins (``seeds``:
    the finger's starting angles (k, n) instead)."""
    target = np.asarray(target, dtype=float)
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0].copy(), hand.joint_limits[idx, 1].copy()
    for k, v in (fixed or {}).items():
        lo[k] = hi[k] = v
    Z0 = np.clip(np.concatenate([_seeds(hand, finger), nearest_sampled(hand, finger, target)])
                 if seeds is None else np.asarray(seeds, dtype=float), lo, hi)
    t = target * ([-1.0, 1.0, 1.0] if hand.side == "left" else 1.0)  # the right hand's frame
    p = hand.parameters(finger) if pad is None else np.r_[hand.parameters(finger), pad]
    res = lsq.solve(_lsq(finger, pad is not None, hand.backend),
                    np.repeat(t[None], len(Z0), 0), Z0, lo, hi,
                    p, stop=tol / 10.0, far=lsq.FAR_FRACTION * finger_reach(hand, finger))
    ok = res.distance < tol
    neutral = hand.neutral_posture[idx]
    if ok.any():
        k = int(np.argmin(np.where(ok, np.linalg.norm(res.z - neutral, axis=1), np.inf)))
    else:
        k = int(np.argmin(res.distance))
    return FingerSolution(finger, res.z[k].copy(), float(res.distance[k]), "least squares")


def _full(hand, finger, Qf):
    """Whole-hand postures (N, 25) with the finger's angles ``Qf`` (N, n), the rest neutral."""
    Q = np.repeat(hand.neutral_posture[None], len(Qf), axis=0)
    Q[:, list(hand.finger_joints(finger))] = Qf
    return Q


def solve_finger(hand: Hand, finger: str, target, tol: float = 1e-3,
                 fixed: dict | None = None,
                 pad: tuple[float, float] | None = None) -> FingerSolution:
    """The finger's angles that put its fingertip on ``target`` (wrist frame, mm).

    The planner calls this inside its placement searches (hundreds of solves per plan): the
    batched joint-limited least squares of :mod:`handsym.lsq` (:func:`solve_lsq`); every
    result is verified by the caller.
    """
    return solve_lsq(hand, finger, target, tol=tol, fixed=fixed, pad=pad)


def finger_reach(hand: Hand, finger: str) -> float:
    """An upper bound of the distance (mm) from the finger's base to its fingertip."""
    return float(sum(hand.model.segment_lengths[finger].values()))


def n_joints(finger: str) -> int:
    return FINGERS[finger].n_joints
