"""Fingers curled onto a surface until their distal pads press on it (object frame, mm, rad).

A finger moves along a straight path in its joint space, from an open posture to a closed
one (GraspIt!'s "auto-grasp": each finger closes until its links touch the object), and stops
where its body first meets the object: the distal pad pressed ``PAD_COMPRESSION`` in, or any
other capsule touching. Only a stop on the distal pad's palmar side is a fingertip contact;
several paths (more MCP or more PIP flexion, ab/ad turned) are tried and the contact nearest
the neutral posture kept. Unlike a fingertip IK onto the nearest surface point, a curl cannot
arrive from inside the object or with the finger's back on the surface: the path starts
clear and stops at first contact.
"""

from __future__ import annotations

import numpy as np

from handsym.body import PADS
from handsym.grasp.ik import solve_pad
from handsym.grasp.synthesis.body import (
    CONTACT_CONE_DEG,
    PAD_COMPRESSION,
    _axis_points,
    chain_segments,
    distal_radius,
    pad_target,
    segment_contact,
    self_clearance,
    support_height,
)
from handsym.grasp.synthesis.checks import CONTACT_TOL, enters
from handsym.grasp.synthesis.fingers import palmar_ok
from handsym.grasp.synthesis.geometry import q_with
from handsym.grasp.synthesis.reach import maybe_reachable
from handsym.hand import Hand
from handsym.model import FINGERS

__all__ = ["CURL_STEPS", "segment_clearances", "curl_paths", "curl_until_contact", "curl_onto",
           "thumb_onto", "thumb_tip_onto", "thumb_ok"]

CURL_STEPS = 32  #: samples along a path before the bisection on the first contact


def segment_clearances(obj, hand: Hand, Q, T, finger) -> tuple[tuple[str, ...], np.ndarray]:
    """(segment names, (N, k) clearance mm) of ``finger``'s capsules for postures ``Q``
    (N, 25), the wrist at ``T`` in the object frame (negative: inside the object)."""
    fr = np.einsum("ij,...jk->...ik", T, hand.frames(Q)[finger])
    segs = chain_segments(hand, fr, finger)
    pts = np.stack([_axis_points(p0, p1) for _, p0, p1, _, _ in segs], axis=1)  # (N, k, s, 3)
    sd = obj.signed_distance(pts).min(axis=-1)
    return tuple(s[0] for s in segs), sd - np.array([s[3] for s in segs])


def curl_paths(hand: Hand, finger, spread: float = 0.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Open -> closed postures of ``finger`` (its own angles), most natural first: the long
    fingers from straight (ab/ad ``spread`` rad from neutral) to the MCP and PIP flexed in
    several proportions (the DIP at 2/3 of the PIP, eq. 6.1); the thumb from palmar
    abduction, its CMC and MCP extended, to its CMC, MCP and IP flexed."""
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    names = [n[len(finger) + 1:] for n in FINGERS[finger].joints]
    neutral = hand.neutral_posture[idx]
    out = []
    if finger == "thumb":
        for abd in (1.0, 0.75, 0.5):
            for mabd in (0.0, 0.4):
                a = dict(cmc_abd=lo[0] + (1 - abd) * (hi[0] - lo[0]) if abs(lo[0]) > abs(hi[0])
                         else hi[0] - (1 - abd) * (hi[0] - lo[0]))
                start = np.array([a.get(n, 0.0) for n in names])
                start[names.index("mcp_abd")] = lo[2] + mabd * (hi[2] - lo[2])
                start[names.index("cmc_flex")] = 0.0
                start[names.index("mcp_flex")] = 0.0
                start[names.index("ip_flex")] = 0.0
                for f_cmc, f_mcp, f_ip in ((1.0, 0.8, 0.8), (1.0, 0.4, 1.0), (0.6, 1.0, 0.6)):
                    end = start.copy()
                    end[names.index("cmc_flex")] = hi[1] * f_cmc
                    end[names.index("mcp_flex")] = hi[3] * f_mcp
                    end[names.index("ip_flex")] = hi[4] * f_ip
                    out.append((start, end))
    else:
        for mcp, pip in ((0.9, 0.9), (1.0, 0.5), (0.6, 1.0), (1.0, 0.2), (0.35, 1.0)):
            start = np.zeros(len(idx))
            end = np.zeros(len(idx))
            for k, n in enumerate(names):
                if n == "mcp_abd":
                    start[k] = end[k] = neutral[k] + spread
                elif n == "mcp_flex":
                    end[k] = mcp * hi[k]
                elif n == "pip_flex":
                    end[k] = pip * hi[k]
                elif n == "dip_flex":
                    end[k] = 2.0 / 3.0 * pip * hi[names.index("pip_flex")]
                else:  # a CMC of the ring or small finger: neutral
                    start[k] = end[k] = neutral[k]
            out.append((start, end))
    return [(np.clip(a, lo, hi), np.clip(b, lo, hi)) for a, b in out]


def curl_until_contact(hand: Hand, obj, q, T, finger, start, end, steps: int = CURL_STEPS):
    """Move ``finger`` from ``start`` to ``end`` (its angles) until its body meets the object:
    the distal capsule pressed ``PAD_COMPRESSION`` in, or another touching. Returns (q, the
    segment that stopped it, or None: nothing met (q at ``end``), or "inside": the path starts
    in the object)."""
    idx = list(hand.finger_joints(finger))
    t = np.linspace(0.0, 1.0, steps)
    Qf = start + t[:, None] * (end - start)
    Q = np.repeat(np.asarray(q, float)[None], steps, axis=0)
    Q[:, idx] = Qf
    names, c = segment_clearances(obj, hand, Q, T, finger)
    allow = np.array([PAD_COMPRESSION if n == "distal" else 0.0 for n in names])
    g = c + allow  # <= 0: stopped
    if (g[0] <= 0).any():
        return q_with(hand, q, finger, start), "inside"
    hit = np.flatnonzero((g <= 0).any(axis=1))
    if not len(hit):
        return q_with(hand, q, finger, end), None
    a, b = t[hit[0] - 1], t[hit[0]]
    for _ in range(14):  # bisection on the first contact (to ~1e-4 of the path)
        m = 0.5 * (a + b)
        qm = q_with(hand, q, finger, start + m * (end - start))
        if (segment_clearances(obj, hand, qm[None], T, finger)[1][0] + allow <= 0).any():
            b = m
        else:
            a = m
    qa = q_with(hand, q, finger, start + a * (end - start))
    qb = q_with(hand, q, finger, start + b * (end - start))
    gb = segment_clearances(obj, hand, qb[None], T, finger)[1][0] + allow
    return qa, names[int(np.argmin(gb))]


def curl_onto(hand: Hand, obj, q, T, finger, side="right", spreads=(0.0,), accept=None):
    """The finger curled until its distal pad presses on the object on its palmar side: of
    the paths of :func:`curl_paths` (for each ab/ad ``spreads``), the stop nearest the neutral
    posture whose first contact is the distal pad within ``CONTACT_CONE_DEG`` and accepted by
    ``accept(q)`` (e.g. clear of the fingers placed before). Returns (q, contact) or None."""
    idx = list(hand.finger_joints(finger))
    best, best_d = None, np.inf
    for s in spreads:
        for start, end in curl_paths(hand, finger, s):
            qc, seg = curl_until_contact(hand, obj, q, T, finger, start, end)
            if seg != "distal":
                continue
            c = segment_contact(obj, hand, qc, T, finger, "distal", None, side, tol=CONTACT_TOL)
            if c is None or c.face_deg > CONTACT_CONE_DEG:
                continue
            d = float(np.linalg.norm(qc[idx] - hand.neutral_posture[idx]))
            if d < best_d and (accept is None or accept(qc)):
                best, best_d = (qc, c), d
    return best


def thumb_onto(hand: Hand, obj, part, q, T, prefer, within_deg: float = 60.0
               ) -> np.ndarray | None:
    """The thumb's distal pad onto the part's surface facing ``prefer`` (object frame unit
    vector: the top of a handle): surface points X(u, v) whose normal is within
    ``within_deg`` of it,
    nearest the thumb's current fingertip first; the first the IK reaches with no thumb
    segment entering the object, the pad's palmar side on it and the thumb clear of the
    fingers and the palm. Returns the new q, or None."""
    (u0, u1), (v0, v1) = part.shape.domain
    U, V = np.meshgrid(np.linspace(u0, u1, 19), np.linspace(v0, v1, 24, endpoint=False))
    N, regular = part.shape.regular_normals(U, V)
    P, N = part.shape.point(U, V).reshape(-1, 3), N.reshape(-1, 3)
    tip = T[:3, :3] @ hand.fingertip("thumb", q) + T[:3, 3]
    # points without a normal (eq. 5.1: a mesh's X(u, v) where rays miss it) are no targets
    keep = np.where(regular.ravel(), N @ prefer, -np.inf) > np.cos(np.radians(within_deg))
    P, N = P[keep], N[keep]
    if not len(P):
        return None
    order = np.argsort(np.linalg.norm(P - tip, axis=1))
    Tinv = np.linalg.inv(T)
    # the pad's centre on the surface, pressed PAD_COMPRESSION, turned to face it
    pad = (PADS["distal"].at, distal_radius(hand, "thumb") - PAD_COMPRESSION)
    # every candidate's pad target and voxel test at once (the same numbers point by point)
    PW = np.array([Tinv[:3, :3] @ t + Tinv[:3, 3] for t in pad_target(obj, hand, "thumb", P)])
    near = maybe_reachable(hand, "thumb", PW.reshape(-1, 3))
    tried = 0
    for i in order:
        if not near[i]:
            continue
        tried += 1
        if tried > 16:
            break
        sol = solve_pad(hand, "thumb", Tinv[:3, :3] @ P[i] + Tinv[:3, 3], Tinv[:3, :3] @ N[i],
                        pad, along=(0.8, 0.95))
        if sol.distance <= 1e-2 and thumb_ok(hand, obj, q, T, sol.q, P[i]):
            return q_with(hand, q, "thumb", sol.q)
    return None


def thumb_tip_onto(hand: Hand, obj, part, q, T, prefer, within_deg: float = 45.0,
                   tries: int = 12) -> np.ndarray | None:
    """The thumb's fingertip pulp onto the part's surface facing ``prefer`` (object frame unit
    vector), for when :func:`thumb_onto` finds no posture that turns the pad's centre to face
    it: surface points whose normal is within ``within_deg`` of ``prefer``, the most nearly
    facing first; the skeleton's fingertip by IK to :func:`~.body.pad_target` (the distal
    capsule's end cap on the point, pressed ``PAD_COMPRESSION``), the other solutions of the
    redundant chain tried when one enters the object. The first with no thumb segment in the
    object, the contact within the pulp's cone and the thumb clear of the fingers, the palm
    and the support is kept. Returns the new q, or None."""
    from handsym.grasp.ik import solve_finger
    from handsym.grasp.synthesis.fingers import clear_solution

    (u0, u1), (v0, v1) = part.shape.domain
    U, V = np.meshgrid(np.linspace(u0, u1, 19), np.linspace(v0, v1, 24, endpoint=False))
    N, regular = part.shape.regular_normals(U, V)
    P, N = part.shape.point(U, V).reshape(-1, 3), N.reshape(-1, 3)
    cos = np.where(regular.ravel(), N @ prefer, -np.inf)  # no normal: no target
    keep = np.flatnonzero(cos > np.cos(np.radians(within_deg)))
    if not len(keep):
        return None
    Tinv = np.linalg.inv(T)
    PW = np.zeros_like(P)  # the candidates' pad targets and voxel tests at once
    for i, t in zip(keep, pad_target(obj, hand, "thumb", P[keep])):
        PW[i] = Tinv[:3, :3] @ t + Tinv[:3, 3]
    near = np.zeros(len(P), dtype=bool)
    near[keep] = maybe_reachable(hand, "thumb", PW[keep])
    tried = 0
    for i in keep[np.argsort(-cos[keep], kind="stable")]:
        pw = PW[i]
        if not near[i]:
            continue
        tried += 1
        if tried > tries:
            break
        sol = solve_finger(hand, "thumb", pw, tol=1e-2)
        if sol.distance > 1e-2:
            continue
        if not thumb_ok(hand, obj, q, T, sol.q, P[i]):
            sol = clear_solution(hand, obj, q, T, "thumb", pw, sol, P[i])
        if sol.distance <= 1e-2 and thumb_ok(hand, obj, q, T, sol.q, P[i]):
            return q_with(hand, q, "thumb", sol.q)
    return None


def thumb_ok(hand: Hand, obj, q, T, qt, p) -> bool:
    """Thumb angles ``qt`` (the rest of ``q`` kept) with no thumb segment in the object, the
    contact at ``p`` on its pulp, the thumb clear of the fingers and palm, and of the support."""
    qq = q_with(hand, q, "thumb", qt)
    return (not enters(hand, obj, q, T, "thumb", qt) and palmar_ok(hand, obj, qq, T, "thumb", p)
            and self_clearance(hand, qq, "thumb") >= 0.0
            and support_height(obj, hand, qq, T, "thumb") >= 0.0)
