"""Finger placement shared by the grasp methods: fingertips onto targets or onto a surface,
joints closed until contact, free fingers kept clear, and the wrist placed so that every
finger reaches (object frame, mm; angles rad)."""

from __future__ import annotations

import numpy as np

from handsym.grasp.ik import finger_reach, solve_finger
from handsym.grasp.synthesis.body import (
    CONTACT_CONE_DEG,
    PENETRATION_TOL,
    chain_clearance,
    distal_radius,
    pad_target,
    segment_contact,
    self_clearance,
    support_height,
)
from handsym.grasp.synthesis.checks import CONTACT_TOL, check_grasp, enters, penetrations
from handsym.grasp.synthesis.geometry import pose, q_with, segment_names
from handsym.grasp.synthesis.reach import (
    maybe_reachable,
    opposition_hint,
    reach_depth,
)
from handsym.grasp.synthesis.types import Contact, GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES, FINGERS, JOINT_NAMES

__all__ = ["cupped_tips", "free_posture", "tip_contacts", "palmar_ok", "tip_grasp", "solve_tips",
           "clear_solution", "close_joint", "segment_contacts", "anchored"]


def cupped_tips(hand: Hand) -> np.ndarray:
    """(5, 3) fingertips of the neutral (cupped) posture, wrist frame, mm."""
    return hand.fingertips(hand.neutral_posture)


def free_posture(hand: Hand, obj, q, T, finger) -> np.ndarray:
    """A finger not in the grasp: neutral, else flexed, else extended, each also with its
    ab/ad between its neighbours'; the first that clears the object, the rest of the hand
    (:func:`~.body.self_clearance`) and the object's support (:func:`~.body.support_height`:
    a pen's pinch from above, the fingers left neutral hung through the table), else the
    first that clears the object and the hand, else the first that clears the object."""
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx, 0], hand.joint_limits[idx, 1]
    options = [hand.neutral_posture[idx], np.clip(lo + 0.85 * (hi - lo), lo, hi),
               np.clip(np.zeros(len(idx)), lo, hi)]
    k = FINGER_NAMES.index(finger)
    abd = [n for n in FINGERS[finger].joints if n.endswith("_mcp_abd")]
    if abd and 1 < k < 4:  # the middle and ring: lie between the neighbours' ab/ad
        j = FINGERS[finger].joints.index(abd[0])
        between = 0.5 * sum(q[JOINT_NAMES.index(f"{FINGER_NAMES[i]}_mcp_abd")]
                            for i in (k - 1, k + 1))
        for qf in list(options):
            alt = qf.copy()
            alt[j] = np.clip(between, lo[j], hi[j])
            options.append(alt)
    clear = apart = None
    for qf in options:
        qq = q_with(hand, q, finger, qf)
        if not [p for p in penetrations(obj, hand, qq, T) if p[0] == finger]:
            if self_clearance(hand, qq, finger) >= 0.0:
                if support_height(obj, hand, qq, T, finger=finger) >= -CONTACT_TOL:
                    return qq
                apart = qq if apart is None else apart
            clear = qq if clear is None else clear
    if apart is not None:
        return apart
    if clear is not None:
        return clear
    raise GraspError(f"the {finger} (not in the grasp) cannot be kept out of the object",
                     "penetration")


def tip_contacts(hand: Hand, obj, q, T, targets, side) -> list[Contact]:
    """The distal pads' contacts with their targets (``GraspError`` if a pad is off the
    surface)."""
    out = []
    for f in targets:
        c = segment_contact(obj, hand, q, T, f, "distal", targets[f], side, tol=CONTACT_TOL)
        if c is None:
            raise GraspError(f"the {f}'s pad does not touch the object", "reach")
        out.append(c)
    return out


def palmar_ok(hand: Hand, obj, q, T, finger, target) -> bool:
    """Is the fingertip's contact with ``target`` (object frame) on the distal pad's palmar
    side (within CONTACT_CONE_DEG)?"""
    c = segment_contact(obj, hand, q, T, finger, "distal", target, tol=CONTACT_TOL)
    return c is not None and c.face_deg <= CONTACT_CONE_DEG


def tip_grasp(hand: Hand, obj, q, T, targets, side, notes=()) -> HandGrasp:
    """A fingertip grasp from posture ``q``: the fingers without a target are set clear of the
    object, the fingertips' contacts recorded and the whole grasp checked (``GraspError``)."""
    for f in FINGER_NAMES:
        if f not in targets:
            q = free_posture(hand, obj, q, T, f)
    hg = HandGrasp(side, T, q, tuple(tip_contacts(hand, obj, q, T, targets, side)),
                   tuple(notes))
    check_grasp(obj, hand, hg)
    for f in targets:  # the fingers' bodies clear of each other and of the palm
        m = self_clearance(hand, q, f)
        if m < 0.0:
            raise GraspError(f"the {f} presses {-m:.1f} mm further into the rest of the hand "
                             "than its soft sides allow", "finger-finger", hg)
    return hg


def solve_tips(hand: Hand, T, targets_obj, obj) -> tuple[np.ndarray, dict]:
    """IK of each finger's distal pad to its target (a surface point, object frame): the
    fingertip goes to :func:`~.body.pad_target`. Returns q and the distances left.

    A finger whose solution enters the object or touches off its pad's palmar side tries
    the other solutions of its redundant chain (its last joint held at angles across its
    range) and keeps the acceptable one nearest the neutral posture; the checks after this
    decide."""
    q = hand.neutral_posture.copy()
    Tinv = np.linalg.inv(T)
    left = {}
    for f, p in targets_obj.items():
        pw = Tinv[:3, :3] @ pad_target(obj, hand, f, p) + Tinv[:3, 3]
        base = hand.base_transform(f)[:3, 3]
        reach = finger_reach(hand, f) + distal_radius(hand, f)
        if np.linalg.norm(pw - base) > reach + 1e-6:
            left[f] = float(np.linalg.norm(pw - base) - reach)
            continue
        sol = solve_finger(hand, f, pw, tol=1e-2)
        if sol.distance <= 1e-2 and not _acceptable(hand, obj, q, T, f, sol.q, p):
            sol = clear_solution(hand, obj, q, T, f, pw, sol, p)
        q = q_with(hand, q, f, sol.q)
        if sol.distance > 1e-2:
            left[f] = sol.distance
    return q, left


def _acceptable(hand, obj, q, T, finger, qf, target) -> bool:
    if enters(hand, obj, q, T, finger, qf):
        return False
    if self_clearance(hand, q_with(hand, q, finger, qf), finger, ()) < 0.0:
        return False  # into the palm
    return target is None or palmar_ok(hand, obj, q_with(hand, q, finger, qf), T, finger,
                                       target)


def clear_solution(hand: Hand, obj, q, T, finger, target, sol, surface_point=None):
    """Another IK solution for ``finger``'s fingertip to ``target`` (wrist frame) without
    entering the object (and, given ``surface_point``, with its pad's palmar side on it):
    its last joint held at angles across its range, of those acceptable the one nearest the
    neutral posture; else ``sol`` unchanged."""
    idx = list(hand.finger_joints(finger))
    lo, hi = hand.joint_limits[idx[-1]]
    best, best_d = sol, np.inf
    for v in np.linspace(lo, hi, 13):
        alt = solve_finger(hand, finger, target, tol=1e-2, fixed={len(idx) - 1: float(v)})
        d = float(np.linalg.norm(alt.q - hand.neutral_posture[idx]))
        if alt.distance <= 1e-2 and d < best_d and _acceptable(hand, obj, q, T, finger, alt.q,
                                                                surface_point):
            best, best_d = alt, d
    return best


def close_joint(hand: Hand, obj, q, T, finger, j, steps=48):
    """Flex joint j (index into q) from its current angle until the finger's chain beyond it
    first touches the object (its capsules' surface: clearance 0); returns the new q and
    whether it touched (None: the chain starts inside the object)."""
    lo, hi = hand.joint_limits[j]
    start = q[j]
    grid = np.linspace(start, hi, steps)
    Q = np.repeat(q[None], steps, axis=0)
    Q[:, j] = grid
    k0 = list(hand.finger_joints(finger)).index(j)

    def min_sd(Qs):  # the clearance of the capsules beyond the joint
        return chain_clearance(obj, hand, Qs, T, finger, k0)

    d = min_sd(Q)
    if d[0] < -PENETRATION_TOL:
        return q, None  # already inside at the start: the placement is wrong
    hit = np.nonzero(d <= 0.0)[0]
    if len(hit) == 0:
        q = q.copy()
        q[j] = hi
        return q, False
    k = hit[0]
    if k == 0:
        return q, True
    a, b = grid[k - 1], grid[k]
    for _ in range(30):  # bisection on the first contact
        m = 0.5 * (a + b)
        qm = q.copy()
        qm[j] = m
        if min_sd(qm[None])[0] <= 0.0:
            b = m
        else:
            a = m
    q = q.copy()
    q[j] = a
    return q, True


def segment_contacts(hand: Hand, obj, q, T, finger, side) -> list[Contact]:
    """The finger's segments whose capsules touch the object (clearance within
    CONTACT_TOL / 2): per segment its contact (:func:`~.body.segment_contact`)."""
    out = []
    for s in segment_names(finger):
        c = segment_contact(obj, hand, q, T, finger, s, None, side, tol=CONTACT_TOL / 2)
        if c is not None:
            out.append(c)
    return out


def anchored(hand: Hand, obj, R, targets, fingers, preferred, side, what,
             tries: int = 40, deep: bool = False) -> HandGrasp:
    """Fixed targets (object frame): place the wrist so that the targets' mean sits at a point
    of the wrist frame, trying the points nearest ``preferred`` (mm, wrist frame) where every
    finger may reach its target (with ``deep``: the points deepest inside every finger's
    workspace first), until the IK reaches all and nothing penetrates."""
    centre = np.mean([targets[f] for f in fingers], axis=0)
    rel = {f: R.T @ (targets[f] - centre) for f in fingers}
    grid = np.stack(np.meshgrid(np.arange(-110.0, 71.0, 5.0), np.arange(-40.0, 201.0, 5.0),
                                np.arange(-110.0, 21.0, 5.0), indexing="ij"), -1).reshape(-1, 3)
    ok = np.ones(len(grid), bool)
    for f in fingers:
        ok &= maybe_reachable(hand, f, grid + rel[f])
    anchors = sorted(grid[ok], key=lambda g: float(np.linalg.norm(g - preferred)))
    if deep:
        depth = np.min([reach_depth(hand, f, np.array(anchors) + rel[f]) for f in fingers],
                       axis=0)
        anchors = [anchors[i] for i in np.argsort(-depth, kind="stable")]
    last, reason, seen = "no wrist placement where every finger may reach", "reach", None
    for a in anchors[:tries]:
        T = pose(R, centre - R @ a)
        q, left = solve_tips(hand, T, targets, obj)
        if left:
            last = "out of reach: " + ", ".join(f"{f} {v:.1f} mm" for f, v in left.items())
            reason = "reach"
            continue
        try:
            return tip_grasp(hand, obj, q, T, targets, side, (what,))
        except GraspError as exc:
            last, reason, seen = str(exc), exc.reason, exc.grasp or seen
    hint = opposition_hint(hand, fingers)
    raise GraspError(f"no wrist placement gives the {what} ({last})" + hint,
                     "opposition" if hint else reason, seen)
