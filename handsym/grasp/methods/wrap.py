"""Power grasp (Figure 6.1): the palm against the part, each finger closing joint by joint."""

from __future__ import annotations

import math
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from handsym.body import PADS
from handsym.errors import InputError
from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import (
    CONTACT_CONE_DEG,
    PENETRATION_TOL,
    _axis_points,
    body_depths,
    chain_clearance,
    chain_segments,
    object_normal,
    palm_standoff,
    self_clearance,
    support_height,
)
from handsym.grasp.synthesis.checks import penetrations
from handsym.grasp.synthesis.fingers import close_joint, free_posture, segment_contacts
from handsym.grasp.synthesis.geometry import palm_normal, pose, q_with, rotation
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES, FINGERS, JOINT_NAMES

__all__ = ["wrap", "obliquities", "variants", "OBLIQUE_MAX_DEG", "METHOD"]


#: mm: how far above the support a grasp that went through it is moved before closing again
SUPPORT_MARGIN = 3.0

#: deg: an obliquity (``oblique_deg``) lies in [0, this): 0 is square to the palm; at 90° the
#: part would lie along the fingers, and a negative angle turns the fingers toward the small
#: finger's side, which is not Napier's grip
OBLIQUE_MAX_DEG = 90.0

#: what ``oblique_deg`` must be (the error messages')
OBLIQUE_EXPECTED = (f"a number of degrees in [0, {OBLIQUE_MAX_DEG:g}) or a non-empty list of "
                    "them without repeats (tried in order: the first is planned, the next only "
                    "when the checks refuse it or the physics check drops the object)")


def obliquities(value) -> tuple[float, ...]:
    """The obliquities (deg) of a wrap's option ``oblique_deg``, in order: a number gives one,
    a list (or tuple) several, tried in turn by the planner's physics gate
    (:func:`variants`). Raises :class:`~handsym.errors.InputError` naming ``oblique_deg`` for
    anything else (a string, a boolean, NaN, an empty list, a repeat, an angle outside
    [0, :data:`OBLIQUE_MAX_DEG`))."""
    many = isinstance(value, (list, tuple))
    vals = list(value) if many else [value]
    if not vals or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) and 0.0 <= v < OBLIQUE_MAX_DEG for v in vals) \
            or len(set(vals)) != len(vals):
        raise InputError(f"oblique_deg: expected {OBLIQUE_EXPECTED}, got {value!r}")
    return tuple(float(v) for v in vals)


def variants(spec) -> tuple[tuple[str, object], ...]:
    """The wrap of ``spec`` at each of its obliquities (``oblique_deg``, :func:`obliquities`),
    in order: ``(label, spec)`` pairs, each spec with one number. The obliquity of Napier's
    power grip is not one number (the part lies obliquely across the palm, J Bone Joint Surg
    38B:902-913, 1956), and no one angle holds the mug in MuJoCo at the three hand sizes
    (docs/holding.md): a file may list several, the planner makes the first and the next only
    when the physics check drops the object (:func:`handsym.grasp.assess.prefer_holding`)."""
    try:
        angles = obliquities(spec.options.get("oblique_deg", 0.0))
    except InputError as exc:
        raise InputError(f"grasp {spec.name!r}: {exc}") from None
    if len(angles) == 1:
        return ((f"oblique_deg = {angles[0]:g}°", spec),)
    return tuple((f"oblique_deg = {a:g}°",
                  replace(spec, options=MappingProxyType({**spec.options, "oblique_deg": a})))
                 for a in angles)


def _fanned(hand, spread: float) -> np.ndarray:
    """The start posture: zero angles within the limits, the long fingers' MCP ab/ad turned
    by ``spread`` rad per finger away from the middle finger (index -1, ring +1, small +2)."""
    q = np.zeros(25)
    for f, k in (("index", -1), ("ring", 1), ("small", 2)):
        q[JOINT_NAMES.index(f"{f}_mcp_abd")] = k * spread
    return hand.clip_to_limits(q)


def _close(hand, obj, T, fingers, q):
    """Each finger's flexion joints closed from the MCP out until contact (Figure 6.1)."""
    for f in fingers:
        for j in hand.finger_joints(f):
            if JOINT_NAMES[j].endswith("_flex") and "cmc" not in JOINT_NAMES[j]:
                q, touched = close_joint(hand, obj, q, T, f, j)
                if touched is None:
                    raise GraspError(f"the {f} starts inside the object: the palm is placed "
                                     "too close (raise 'standoff')", "penetration")
    return q


def _thumb_clear(hand, obj, qt, T) -> bool:
    """Does the thumb in posture ``qt`` stay out of the object, the palm and the fingers?"""
    return not [p for p in penetrations(obj, hand, qt, T) if p[0] == "thumb"] and \
        self_clearance(hand, qt, "thumb") >= 0.0


def _closed_thumb(hand, obj, T, qt, names):
    """The thumb's joints ``names`` closed in turn until contact; None if it starts inside
    the object or touches nowhere."""
    touched_any = False
    for name in names:
        qt, touched = close_joint(hand, obj, qt, T, "thumb", JOINT_NAMES.index(name))
        if touched is None:
            return None
        touched_any |= bool(touched)
    return qt if touched_any else None


def _thumb(hand, obj, T, q, others, side, opposed):
    """The thumb closed onto the part from a palmar-abducted start (None: no contact).

    Without ``opposed`` the first start, most abducted first, whose thumb touches without
    pressing into the palm or the fingers (CMC, MCP, IP flexion closed in turn). With
    ``opposed`` (the oblique power grip) the thumb wraps round the part against the fingers
    and the palm: of a grid of starts (CMC ab/ad, CMC flexion, MCP ab/ad; MCP, IP and MCP
    again flexed until contact) the posture whose contacts' mean normal is the most nearly
    opposite to the mean of the fingers' contact normals and the palm's, i.e. the thumb
    closes the open side of the wrap, where the fingers' tips end (Napier 1956).
    """
    j_abd = JOINT_NAMES.index("thumb_cmc_abd")
    lo_a, hi_a = hand.joint_limits[j_abd]
    # the abducted end of CMC ab/ad first (its limit farther from 0)
    abds = [lo_a + f * (hi_a - lo_a) if abs(hi_a) >= abs(lo_a) else hi_a - f * (hi_a - lo_a)
            for f in (1.0, 0.75, 0.5, 0.25, 0.0)]
    if not opposed:
        for a in abds:
            qt = q.copy()
            qt[j_abd] = a
            qt = _closed_thumb(hand, obj, T, qt, ("thumb_cmc_flex", "thumb_mcp_flex",
                                                 "thumb_ip_flex"))
            if qt is not None and _thumb_clear(hand, obj, qt, T):
                return qt
        return None
    rest = [c.normal for c in others if c.normal is not None] + [T[:3, 2]]  # palm: +z out
    m = np.mean(rest, axis=0)
    m = m / max(np.linalg.norm(m), 1e-12)
    j_cf, j_ma = JOINT_NAMES.index("thumb_cmc_flex"), JOINT_NAMES.index("thumb_mcp_abd")
    # the starts that can wrap round: CMC ab/ad in the half of its range away from the
    # fingers (nearer them the thumb lies over the index and meets the part beside the
    # palm) and CMC flexed palmarly (extended, the thumb points away from a part in the
    # palm); of the whole 5 × 7 grid, every thumb the bottle's and the mesh mug's plans at
    # three sizes took lay there
    starts = np.array([(a, cf, ma) for a in abds[2:]
                       for cf in np.linspace(*hand.joint_limits[j_cf], 7) if cf >= 0.0
                       for ma in np.linspace(*hand.joint_limits[j_ma], 5)])
    Q = np.repeat(q[None], len(starts), axis=0)
    Q[:, [j_abd, j_cf, j_ma]] = starts
    # MCP, then IP (the tip curled round), then MCP again: the proximal phalanx back onto
    # the part when the curled tip left it
    Q = _close_batch(hand, obj, T, Q, ("thumb_mcp_flex", "thumb_ip_flex", "thumb_mcp_flex"))
    if not len(Q):
        return None
    # ranked by the normal where the thumb is nearest the part (one batched query), then
    # the first that passes the contact checks (penetration, into the hand, on its pads)
    fr = np.einsum("ij,...jk->...ik", T, hand.frames(Q)["thumb"])
    pts = np.concatenate([_axis_points(p0, p1) for _, p0, p1, _, _ in
                          chain_segments(hand, fr, "thumb")], axis=1)  # (n, k, 3)
    near = pts[np.arange(len(Q)), obj.signed_distance(pts).argmin(axis=1)]
    for i in np.argsort(object_normal(obj, near) @ m, kind="stable"):
        if not _thumb_clear(hand, obj, Q[i], T):
            continue
        cs = segment_contacts(hand, obj, Q[i], T, "thumb", side)
        if cs and all(c.face_deg <= CONTACT_CONE_DEG for c in cs):
            return Q[i]
    return None


#: steps of the closing sweep and bisections of the first contact in :func:`_close_batch`
#: (a thumb joint's range in 16 steps, 4-5°, bisected 12 times: under 0.002°)
_SWEEP, _BISECT = 16, 12


def _close_batch(hand, obj, T, Q, names):
    """:func:`close_joint` for many thumb postures at once: each of the thumb's joints
    ``names`` in turn flexed from its angle in ``Q`` (N, 25) until the chain beyond it first
    touches the object (a chain already touching stays). Returns the closed postures of
    those that touched (none that started inside the object)."""
    Q = Q.copy()
    alive = np.ones(len(Q), bool)
    touched = np.zeros(len(Q), bool)
    for name in names:
        j = JOINT_NAMES.index(name)
        k0 = list(hand.finger_joints("thumb")).index(j)
        idx = np.nonzero(alive)[0]
        d0 = chain_clearance(obj, hand, Q[idx], T, "thumb", k0)
        alive[idx[d0 < -PENETRATION_TOL]] = False
        touched[idx[(d0 <= 0.0) & (d0 >= -PENETRATION_TOL)]] = True
        idx = idx[d0 > 0.0]  # clear of the part: flexed until it touches
        if not len(idx):
            continue
        hi = hand.joint_limits[j, 1]
        s = np.linspace(0.0, 1.0, _SWEEP)[1:]
        grid = Q[idx, j][:, None] + s[None] * (hi - Q[idx, j])[:, None]  # (n, S - 1)
        QQ = np.repeat(Q[idx], len(s), axis=0)
        QQ[:, j] = grid.ravel()
        hit = chain_clearance(obj, hand, QQ, T, "thumb", k0).reshape(len(idx), len(s)) <= 0.0
        some = hit.any(axis=1)
        Q[idx[~some], j] = hi
        if some.any():
            rows, first = idx[some], hit[some].argmax(axis=1)
            a = np.where(first > 0, grid[some, np.maximum(first - 1, 0)], Q[rows, j])
            b = grid[some, first]
            for _ in range(_BISECT):
                mid = 0.5 * (a + b)
                Qm = Q[rows].copy()
                Qm[:, j] = mid
                inn = chain_clearance(obj, hand, Qm, T, "thumb", k0) <= 0.0
                b = np.where(inn, mid, b)
                a = np.where(inn, a, mid)
            Q[rows, j] = a
            touched[rows] = True
    return Q[touched & alive]


def wrap(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """Figure 6.1: the palm against the part, each finger closing joint by joint.

    Each flexion joint, from the proximal one out, turns until the phalanges beyond it touch
    the object (the circular movement of a power grasp); ab/ad angles are kept at 0, or
    fanned out a little where neighbouring fingers would press through each other. The
    thumb closes the same way from a palmar-abducted start (the first start whose thumb
    touches the object without pressing into the palm or the fingers).

    With the grasp's option ``oblique_deg`` (deg, default 0) the hand is turned by that angle
    about the palm's normal, the fingers toward the thumb's side, so that the part lies
    obliquely across the palm (Napier's power grip, J Bone Joint Surg 38B:902-913, 1956), and
    the thumb wraps round the part's far side against the fingers (:func:`_thumb`). Given a
    list of angles the wrap is made at the first; the planner makes the others
    (:func:`variants`).
    """
    N = part.shape.normal(*spec.at)
    R = rotation(-palm_normal(N), spec.fingers_along)  # the palm (-z) along N_H
    oblique = np.radians(obliquities(spec.options.get("oblique_deg", 0.0))[0])
    opposed = bool(oblique)
    if oblique:
        # Napier's power grip: the part lies obliquely across the palm, from the hypothenar
        # eminence to the index's base, the fingers turned toward the thumb's side about
        # the palm's normal (the mirror hand the other way)
        c, s_ = np.cos(oblique), np.sin(oblique) * (-1.0 if side == "left" else 1.0)
        R = R @ np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    P0 = part.shape.point(*spec.at)
    long = ("index", "middle", "ring", "small")
    fr0 = hand.frames(hand.neutral_posture)
    # frame k-1's origin is where joint k turns (entry k of Hand.frames: D-H frames 0..n)
    mcp = np.array([fr0[f][FINGERS[f].joints.index(f"{f}_mcp_flex"), :3, 3] for f in long])
    # the palm rests on the part: its pad pressed half its depth, unless the file keeps it off
    standoff = max(spec.options.get("standoff", 12.0), palm_standoff(hand))
    anchor = np.array([mcp[:, 0].mean(), mcp[:, 1].mean() - spec.options.get("depth", 10.0),
                       -standoff])
    T = pose(R, P0 - R @ anchor)

    def attempt(T, notes):
        # on a curved or fluted part the flat palm's hull meets it off the MCPs' line: back
        # it off along the normal until it presses no more than half its pad's depth
        T = T.copy()
        depth = body_depths(obj, hand, _fanned(hand, 0.0), T)[-1][2]
        if depth > 0.5 * PADS["palm"].depth:
            T[:3, 3] += N * (depth - 0.5 * PADS["palm"].depth)
            notes.append(f"palm backed off {depth - 0.5 * PADS['palm'].depth:.1f} mm (the part's "
                         "curvature)")
        closing = [f for f in FINGER_NAMES if f in fingers and f != "thumb"]
        q = None
        for spread in np.radians([0.0, 5.0, -5.0, 10.0, -10.0]):
            qs = _close(hand, obj, T, closing, _fanned(hand, spread))
            if q is None:
                q = qs
            if all(self_clearance(hand, qs, f) >= 0.0 for f in closing):
                q = qs  # neighbouring fingers not pressed through each other round a thin part
                if spread:
                    notes.append(f"fingers fanned by {np.degrees(spread):+.0f}° per finger "
                                 "(ab/ad) so that they lie side by side")
                break
        if "thumb" in fingers:
            others = [c for f in closing for c in segment_contacts(hand, obj, q, T, f, side)] \
                if opposed else []
            best = _thumb(hand, obj, T, q, others, side, opposed)
            if best is None:
                notes.append("the thumb finds no contact; it is left extended")
            else:
                q = best
        for f in FINGER_NAMES:
            if f not in fingers:
                q = free_posture(hand, obj, q, T, f)
        contacts = []
        for f in fingers:
            cs = segment_contacts(hand, obj, q, T, f, side)
            off = f != "thumb" and any(c.face_deg > CONTACT_CONE_DEG for c in cs)
            under = f != "thumb" and support_height(obj, hand, q, T, f) < 0.0
            if off or under:
                # its side on the part (beyond the part's end), or the finger through the
                # support (the small finger under the table round a mug's foot): closed again
                # fanned out; failing that it stays (the contacts check says so, or the hand
                # slides away from the support below)
                for spread in np.radians([10.0, -10.0, 20.0, -20.0]):
                    qf = _close(hand, obj, T, [f], q_with(hand, _fanned(hand, 0.0), f,
                                                          _fanned(hand, spread)[list(
                                                              hand.finger_joints(f))]))
                    qq = q_with(hand, q, f, qf[list(hand.finger_joints(f))])
                    alt = segment_contacts(hand, obj, qq, T, f, side)
                    if all(c.face_deg <= CONTACT_CONE_DEG for c in alt) and \
                            self_clearance(hand, qq, f) >= 0.0 and \
                            (not under or support_height(obj, hand, qq, T, f) >= 0.0):
                        q, cs = qq, alt
                        why = "its side was on the part" if off else "it went through the support"
                        notes.append(f"the {f} fanned by {np.degrees(spread):+.0f}° ({why})")
                        break
            contacts += cs
        touching = sorted({c.finger for c in contacts}, key=FINGER_NAMES.index)
        notes.append(f"fingers closed until contact; touching: {', '.join(touching) or 'none'}")
        return HandGrasp(side, T, q, tuple(contacts), tuple(notes))

    hg = attempt(T, [])
    # the hand's lowest point under the support (the table under a mug): the hand slides along
    # the part's surface, away from the support, until it clears it by SUPPORT_MARGIN, and
    # closes again
    sup = getattr(obj, "support", None)
    if sup is not None:
        h = support_height(obj, hand, hg.q, hg.world_T_wrist)
        up = np.asarray(sup.normal, dtype=float)
        up = up - N * (up @ N)  # along the surface
        if h < 0.0 and np.linalg.norm(up) > 0.3:
            shift = (SUPPORT_MARGIN - h) / np.linalg.norm(up)
            T = T.copy()
            T[:3, 3] += up / np.linalg.norm(up) * shift
            hg = attempt(T, [f"hand slid {shift:.0f} mm along the part, clear of the support"])
    return hg


METHOD = GraspMethod("wrap", wrap, fingertip_targets=False, mirrors_site=True,
                     variants=variants)
