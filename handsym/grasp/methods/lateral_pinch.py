"""Lateral pinch (Figure 5.6, a key): thumb against the radial side of a middle phalanx."""

from __future__ import annotations

import math

import numpy as np

from handsym.grasp.ik import solve_finger
from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import (
    pad_target,
    segment_contact,
    segment_radius,
    tip_offset,
)
from handsym.grasp.synthesis.checks import (
    CONTACT_TOL,
    PENETRATION_TOL,
    check_grasp,
    enters,
    finger_depths,
)
from handsym.grasp.synthesis.fingers import clear_solution, free_posture, palmar_ok
from handsym.grasp.synthesis.geometry import chains, pose, q_with, segment_names, segment_point
from handsym.grasp.synthesis.reach import maybe_reachable, opposition_hint
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES, FINGERS

__all__ = ["lateral_pinch", "METHOD"]


def _lateral_postures(hand, finger) -> np.ndarray:
    """The finger's angles to try for a lateral pinch, most comfortable first: ab/ad at its
    neutral angle then turned, MCP and PIP flexed (the DIP at 2/3 PIP, eq. 6.1), any other
    joint (a CMC of the ring or small finger) neutral. The row layout is read from the
    finger's joint names in the model, so it fits fingers with 4 or 6 joints."""
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    neutral = hand.neutral_posture[idx]
    names = [n[len(finger) + 1:] for n in FINGERS[finger].joints]
    rows = []
    for abd in np.radians([0.0, 10.0, -10.0, 20.0]):
        for mcp in np.radians([50.0, 35.0, 65.0, 20.0, 80.0]):
            for pip in np.radians([70.0, 50.0, 90.0, 30.0]):
                angle = {"mcp_flex": mcp, "pip_flex": pip,
                         "dip_flex": 2.0 / 3.0 * pip}
                rows.append([neutral[k] + abd if n == "mcp_abd" else angle.get(n, neutral[k])
                             for k, n in enumerate(names)])
    Q = np.array(rows)
    Q = Q[np.all((Q >= lo - 1e-12) & (Q <= hi + 1e-12), axis=1)]
    return Q[np.argsort(np.linalg.norm(Q - neutral, axis=1), kind="stable")]


def lateral_pinch(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """The lateral pinch of Figure 5.6 (a key): the part between the thumb's fingertip and the
    radial side of the finger's middle phalanx.

    The finger is curled (ab/ad near neutral, DIP = 2/3 PIP); the part's opposite face lies
    in the plane of the finger's skeleton with the point opposite ``X(u, v)`` on the middle
    phalanx, the fingers (wrist y) along ``fingers_along`` in that plane; the thumb's
    fingertip goes on ``X(u, v)``, one part thickness toward the thumb. With the body, the
    phalanx's axis lies one capsule radius off the face and the thumb's fingertip
    :func:`~handsym.grasp.synthesis.body.tip_offset` off the other. Postures are tried most
    comfortable first
    until the thumb reaches with its pad and nothing penetrates.
    """
    others = [f for f in fingers if f != "thumb"]
    if "thumb" not in fingers or len(others) != 1 or others[0] == "thumb":
        raise GraspError("a lateral pinch is between the thumb and one finger; got "
                         + ", ".join(fingers))
    f = others[0]
    if "middle" not in segment_names(f):
        raise GraspError(f"the {f} has no middle phalanx for a lateral pinch")
    N = part.shape.normal(*spec.at)
    P0 = part.shape.point(*spec.at)
    c = part.shape.centroid
    P1 = P0 - 2.0 * ((P0 - c) @ N) * N  # the same point on the opposite face
    width = float(np.linalg.norm(P0 - P1))
    along = np.asarray(spec.fingers_along, dtype=float)
    along = along - N * (along @ N)
    if np.linalg.norm(along) < 1e-9:
        raise GraspError("fingers_along is parallel to the pinched face's normal; give a "
                         "direction along the face")
    along /= np.linalg.norm(along)
    obj_basis = np.column_stack([N, along, np.cross(N, along)])
    radial = np.array([1.0 if hand.side == "left" else -1.0, 0.0, 0.0])  # toward the thumb
    r_mid = segment_radius(hand, f, "middle")
    what = (f"lateral pinch of the {part.name} between the thumb's fingertip and the radial "
            f"side of the {f}'s middle phalanx")
    last, tried, seen = "no posture where the thumb may reach", 0, None
    for qf in _lateral_postures(hand, f):
        q = q_with(hand, hand.neutral_posture, f, qf)
        P = chains(hand, q, np.eye(4))[f]
        k = segment_names(f).index("middle")
        n = np.cross(P[k] - P[k - 1], P[k + 1] - P[k])  # normal of the finger's plane
        if np.linalg.norm(n) < 1e-9:
            continue
        n = n / np.linalg.norm(n) * (1.0 if n @ radial > 0 else -1.0)  # toward the thumb
        y = np.array([0.0, 1.0, 0.0]) - n * n[1]
        y /= np.linalg.norm(y)
        R = obj_basis @ np.column_stack([n, y, np.cross(n, y)]).T  # n -> N, y -> along
        for s in (0.5, 0.35, 0.65, 0.2, 0.8):
            m = segment_point(hand, q, f, "middle", s)
            # the middle phalanx's radial side on the opposite face, the thumb's pad on X(u, v)
            T = pose(R, P1 - r_mid * N - R @ m)
            # a thicker segment of the finger (the proximal) over the face: the finger moves
            # off the face until that one rests on it (it becomes the side contact)
            deep = [(d, seg) for seg, d in finger_depths(obj, hand, q, T, f)]
            e = max(0.0, max(d for d, seg in deep) - 0.5 * PENETRATION_TOL)
            T[:3, 3] -= e * N
            seg_c = max(deep)[1] if e > 0 else "middle"
            Tinv = np.linalg.inv(T)
            pw = Tinv[:3, :3] @ P0 + Tinv[:3, 3]
            if not maybe_reachable(hand, "thumb", (pw + Tinv[:3, :3] @ N
                                                   * tip_offset(hand, "thumb"))[None])[0]:
                continue
            if enters(hand, obj, hand.neutral_posture, T, f, qf):
                continue
            tried += 1
            if tried > 30:
                break
            t = Tinv[:3, :3] @ pad_target(obj, hand, "thumb", P0) + Tinv[:3, 3]
            sol = solve_finger(hand, "thumb", t, tol=1e-2)
            if sol.distance > 1e-2:
                last = f"out of reach: thumb {sol.distance:.1f} mm"
                continue
            sol = clear_solution(hand, obj, q, T, "thumb", t, sol, P0) if not (
                not enters(hand, obj, q, T, "thumb", sol.q)
                and palmar_ok(hand, obj, q_with(hand, q, "thumb", sol.q), T, "thumb", P0)) \
                else sol
            qq = q_with(hand, q, "thumb", sol.q)
            try:
                for g in FINGER_NAMES:
                    if g not in fingers:
                        qq = free_posture(hand, obj, qq, T, g)
                thumb = segment_contact(obj, hand, qq, T, "thumb", "distal", P0, side,
                                        tol=CONTACT_TOL)
                side_c = segment_contact(obj, hand, qq, T, f, seg_c, P1, side,
                                         face="radial", tol=CONTACT_TOL)
                if thumb is None or side_c is None:
                    raise GraspError("the thumb's pad or the finger's side does not touch the "
                                     f"{part.name}", "reach")
                hg = HandGrasp(side, T, qq, (thumb, side_c), (
                    f"{what}: {100 * s:.0f}% along it"
                    + (f" (the {seg_c} phalanx, {e:.1f} mm thicker, rests on the face)"
                       if seg_c != "middle" else "") + f"; {f} angles "
                    + ", ".join(f"{math.degrees(a):.0f}°" for a in qf)
                    + f"; the {part.name} is {width:g} mm thick",))
                check_grasp(obj, hand, hg)
                return hg
            except GraspError as exc:
                last = str(exc)
                seen = exc.grasp or seen
        if tried > 30:
            break
    hint = opposition_hint(hand, fingers)
    raise GraspError(f"no posture gives the {what} ({last})" + hint,
                     "opposition" if hint else "reach", seen)


METHOD = GraspMethod("lateral_pinch", lateral_pinch, fingertip_targets=True, opposition=True)
