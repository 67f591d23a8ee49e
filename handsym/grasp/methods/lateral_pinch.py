"""Lateral pinch (Figure 5.6, a key): thumb against the radial side of a middle phalanx."""

from __future__ import annotations

import math

import numpy as np

from handsym.body import PADS
from handsym.grasp.ik import solve_finger, solve_lsq
from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import (
    PAD_COMPRESSION,
    chain_segments,
    pad_target,
    segment_contact,
    segment_radius,
    self_clearance,
    tip_offset,
)
from handsym.grasp.synthesis.checks import (
    CONTACT_TOL,
    PENETRATION_TOL,
    check_grasp,
    enters,
    finger_depths,
    penetrations,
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
    until the thumb reaches with its pad and nothing penetrates. :func:`_pulp_pinch` (the
    part between the thumb's pulp and the finger's radial side, the wrist placed for it) is
    tried before that search, which plans no library object today (docs/grasping.md).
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
    # the thumb's pulp on the face with the wrist placed for it first: the search below
    # (the thumb's fingertip on X(u, v), the part in the finger's plane) plans no library
    # object today (the key at HL 165, 190 and 215: docs/grasping.md)
    hg, pulp_why = _pulp_pinch(hand, obj, part, spec, f, width, side, fingers)
    if hg is not None:
        return hg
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
                thumb, side_c = _pinch_contacts(obj, hand, qq, T, f, seg_c, side, part,
                                                (P0, P1))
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
    last = pulp_why or last
    hint = opposition_hint(hand, fingers)
    raise GraspError(f"no posture gives the {what} ({last})" + hint,
                     "opposition" if hint else "reach", seen)


#: thumb postures sampled (uniform within its limits, fixed seed) for :func:`_pulp_pinch`
PULP_SAMPLES = 20000
#: deg: the largest angle of the bow's face normal from the thumb pulp's normal and from the
#: finger's radial normal that :func:`_pulp_pinch` tries (the checks' cone is
#: ``CONTACT_CONE_DEG``, 75°; a margin under it keeps the contacts off the capsules' flanks)
PULP_FACING_DEG = 60.0


def _across(hand, q, T, f, seg) -> np.ndarray:
    """Where the pinch presses across the part (object frame, mm): the midpoint of the
    closest points of the thumb's distal axis and the axis of ``f``'s ``seg`` phalanx. Both
    capsules lie along the part's faces, so each touches along a line; the contacts are where
    the lines cross (elsewhere on them the two normal forces are not opposed and the squeeze
    turns the part)."""
    def axis(finger, segment):
        fr = np.einsum("ij,...jk->...ik", T, hand.frames(q)[finger])
        return next((a, b) for s, a, b, *_ in chain_segments(hand, fr, finger) if s == segment)

    (a, b), (c, d) = axis("thumb", "distal"), axis(f, seg)
    u, v, w = b - a, d - c, a - c
    # the closest points of two segments (Ericson, Real-Time Collision Detection §5.1.9)
    A, B, C, D, E = u @ u, u @ v, v @ v, u @ w, v @ w
    den = A * C - B * B
    s = float(np.clip((B * E - C * D) / den, 0.0, 1.0)) if den > 1e-12 else 0.0
    t = float(np.clip((B * s + E) / C, 0.0, 1.0))
    s = float(np.clip((B * t - D) / A, 0.0, 1.0))
    return 0.5 * (a + s * u + c + t * v)


def _pinch_contacts(obj, hand, q, T, f, seg, side, part, targets=(None, None)):
    """The pinch's two contacts in posture ``q``: the thumb's distal pad and the radial side
    of finger ``f``'s ``seg`` phalanx (aimed at ``targets``, object frame, or None), or a
    GraspError (``reach``) when either does not touch ``part``."""
    near = _across(hand, q, T, f, seg)
    thumb = segment_contact(obj, hand, q, T, "thumb", "distal", targets[0], side,
                            tol=CONTACT_TOL, near=near)
    side_c = segment_contact(obj, hand, q, T, f, seg, targets[1], side, face="radial",
                             tol=CONTACT_TOL, near=near)
    if thumb is None or side_c is None:
        raise GraspError("the thumb's pad or the finger's side does not touch the "
                         f"{part.name}", "reach")
    return thumb, side_c


def _pulp_pinch(hand, obj, part, spec, f, width, side, fingers):
    """The part clamped between the thumb's pulp and the radial side of ``f``'s middle or
    distal phalanx, the wrist placed freely (a key in its lock): ``(HandGrasp, None)`` or
    ``(None, why)``.

    The wrist frame is searched, not the object's: for ``f`` curled as
    :func:`_lateral_postures` (a point 30, 50 or 70 % along its middle or distal phalanx) and
    ``PULP_SAMPLES`` thumb postures, the part's faces are the planes parallel to both
    capsules' axes (their common normal ``d``, from the finger toward the thumb); a pair is
    kept where the capsules' surfaces lie the part's thickness apart along ``d`` (within
    1.5 mm), the pad's centre within 8 mm of across from the finger's point and ``d`` within
    ``PULP_FACING_DEG`` of the finger's radial normal and of the thumb pulp's (either of its
    normals, as :func:`~handsym.grasp.synthesis.body.segment_contact` reads it). Best facing
    first, the thumb's pad centre is polished onto the face from its sample (IK seeded by
    it), and the part placed with its pinched face's normal on ``d``, rolled about it in 30°
    steps and slid up to 6 mm on the face, until nothing enters it and both contacts pass
    :func:`check_grasp`."""
    rng = np.random.default_rng(0)
    idx = list(hand.finger_joints("thumb"))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    Q = np.repeat(hand.neutral_posture[None], PULP_SAMPLES, 0)
    Q[:, idx] = lo + rng.random((PULP_SAMPLES, len(idx))) * (hi - lo)
    fr = hand.frames(Q)["thumb"]
    _, ta, tb, rt, zt = next(c for c in chain_segments(hand, fr, "thumb") if c[0] == "distal")
    axt = (tb - ta) / np.linalg.norm(tb - ta, axis=1, keepdims=True)
    sign = -1.0 if hand.side == "left" else 1.0
    k = fr.shape[1] - 1
    flex = sign * np.cross(fr[:, k - 1, :3, 2], tb - ta)  # the pulp's second normal
    flex /= np.linalg.norm(flex, axis=1, keepdims=True)
    at = PADS["distal"].at
    tc = ta + at * (tb - ta)  # the pad's centre on the thumb's axis
    radial = np.array([1.0 if hand.side == "left" else -1.0, 0.0, 0.0])  # toward the thumb
    cands = []
    for qf in _lateral_postures(hand, f):
        q = q_with(hand, hand.neutral_posture, f, qf)
        for seg, a, b, r, _ in chain_segments(hand, hand.frames(q)[f], f):
            if seg not in ("middle", "distal"):
                continue
            ax = (b - a) / np.linalg.norm(b - a)
            ref = radial - ax * (radial @ ax)
            ref /= np.linalg.norm(ref)
            d = np.cross(ax, axt)
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
            for s in (0.3, 0.5, 0.7):
                m = a + s * (b - a)
                dd = d * np.sign(np.einsum("ij,ij->i", tc - m, d))[:, None]
                h = np.einsum("ij,ij->i", tc - m, dd)
                gap = h - r - rt + PAD_COMPRESSION
                across = np.linalg.norm((tc - m) - h[:, None] * dd, axis=1)
                a_f = np.degrees(np.arccos(np.clip(dd @ ref, -1.0, 1.0)))
                a_t = np.degrees(np.arccos(np.clip(np.maximum(
                    -np.einsum("ij,ij->i", dd, zt), -np.einsum("ij,ij->i", dd, flex)), -1, 1)))
                ok = np.flatnonzero((np.abs(gap - width) < 1.5) & (across < 8.0)
                                    & (a_f < PULP_FACING_DEG) & (a_t < PULP_FACING_DEG))
                cands += [(max(a_f[j], a_t[j]), qf, seg, s, j, m, r, dd[j]) for j in ok]
    if not cands:
        return None, (f"no thumb posture of {PULP_SAMPLES} puts its pulp across the part from "
                      f"the {f}'s radial side within {PULP_FACING_DEG:g}° of both")
    cands.sort(key=lambda c: c[0])
    N = part.shape.normal(*spec.at)
    P0 = part.shape.point(*spec.at)
    along = np.asarray(spec.fingers_along, dtype=float)
    along = along - N * (along @ N)
    along /= np.linalg.norm(along)
    Ro = np.column_stack([N, along, np.cross(N, along)])
    e1, e2 = along, np.cross(N, along)
    why = None
    for _, qf, seg, s, j, m, r, d in cands[:30]:
        q = q_with(hand, hand.neutral_posture, f, qf)
        face = m + (r + width) * d  # the part's thumb-side face, wrist frame
        foot = tc[j] - ((tc[j] - face) @ d) * d  # the pad centre's foot on it
        sol = solve_lsq(hand, "thumb", foot + (rt - PAD_COMPRESSION) * d, tol=1e-2,
                        pad=(at, 0.0), seeds=Q[j, idx][None])
        if sol.distance > 1e-2:
            why = f"out of reach: thumb {sol.distance:.1f} mm"
            continue
        qq = q_with(hand, q, "thumb", sol.q)
        clear = min(self_clearance(hand, qq, "thumb"), self_clearance(hand, qq, f))
        if clear < 0.0:  # the thumb's base into the palm (the checks' finger-palm)
            why = f"the thumb or the {f} presses into the hand {-clear:.1f} mm beyond its limit"
            continue
        u0 = np.cross(d, [0.0, 0.0, 1.0])
        u0 /= np.linalg.norm(u0)
        for th in np.radians(np.arange(0.0, 360.0, 30.0)):
            u = math.cos(th) * u0 + math.sin(th) * np.cross(d, u0)
            R = Ro @ np.column_stack([d, u, np.cross(d, u)]).T  # d -> N, u -> along
            for o1, o2 in ((0, 0), (6, 0), (-6, 0), (0, 6), (0, -6)):
                T = pose(R, P0 + o1 * e1 + o2 * e2 - R @ foot)
                try:
                    qg = qq
                    for g in FINGER_NAMES:
                        if g not in fingers:
                            qg = free_posture(hand, obj, qg, T, g)
                    pen = penetrations(obj, hand, qg, T)
                    if pen:
                        g, sg, dep = max(pen, key=lambda x: x[2])
                        raise GraspError(f"the {g}'s {sg} enters the {part.name} by "
                                         f"{dep:.1f} mm", "penetration")
                    thumb, side_c = _pinch_contacts(obj, hand, qg, T, f, seg, side, part)
                    hg = HandGrasp(side, T, qg, (thumb, side_c), (
                        f"lateral pinch of the {part.name} between the thumb's pulp "
                        f"({thumb.face_deg:.0f}° off its normal) and the radial side of the "
                        f"{f}'s {seg} phalanx ({side_c.face_deg:.0f}° off it), "
                        f"{100 * s:.0f}% along it; {f} angles "
                        + ", ".join(f"{math.degrees(x):.0f}°" for x in qf)
                        + f"; the wrist placed for it (found by the planner, not the "
                        f"thesis's); the {part.name} is {width:g} mm thick",))
                    check_grasp(obj, hand, hg)
                    return hg, None
                except GraspError as exc:
                    why = str(exc)
    return None, why


METHOD = GraspMethod("lateral_pinch", lateral_pinch, fingertip_targets=True, opposition=True)
