"""Fingertips spread over the part's surface, the palm facing it (precision handling)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import (
    allowed_depth,
    body_depths,
    object_normal,
    posed_arrays,
    segment_contact,
    self_clearance,
    support_height,
)
from handsym.grasp.synthesis.checks import CONTACT_TOL
from handsym.grasp.synthesis.curl import curl_onto, thumb_onto, thumb_tip_onto
from handsym.grasp.synthesis.fingers import cupped_tips, free_posture, tip_grasp
from handsym.grasp.synthesis.geometry import palm_normal, pose, rotation
from handsym.grasp.synthesis.reach import near_surface, workspace_cloud
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES

__all__ = ["spread", "METHOD"]

#: mm: a grasp whose fingertip contacts' centroid lies farther than this from the part's
#: centroid across the fingers (the wrist's x) is tried once more with the palm moved by it
RECENTRE_MM = 5.0
#: the grasp option ``thumb_across_deg`` (deg): when the thumb cannot oppose the fingers, its
#: pad goes on the part where the surface's normal is within that angle of the hand's radial
#: direction tilted toward the back of the hand by this much (``radial + 0.5 z``, 27°: the
#: side of the part next to the palm, where a thumb beside the fingers reaches)
THUMB_ACROSS_TILT = 0.5


def _palm_blocked(obj, hand, T) -> bool:
    """Is the palm (or a metacarpal in it) in the object or under its support at wrist pose
    ``T``? The fingers move; these do not."""
    q = hand.neutral_posture
    if any(d > allowed_depth(s) for f, s, d in body_depths(obj, hand, q, T)
           if f == "palm" or (s == "metacarpal" and f != "thumb")):
        return True
    s = getattr(obj, "support", None)
    if s is None:
        return False
    names, p0, p1, radii, _, verts = posed_arrays(hand, q, T)
    n = np.asarray(s.normal, dtype=float)
    return bool((verts @ n).min() < n @ np.asarray(s.point, dtype=float))


def spread(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """Fingertips on the surface around the part, the palm facing it (precision handling):
    :func:`_spread`, then once more with the palm moved across the fingers by the offset of
    the fingertip contacts' centroid from the part's centroid when it exceeds
    :data:`RECENTRE_MM` (the fingers curl and fan unevenly: a two-hand hold of the
    basketball had all eight contacts on one side of the ball, 28 mm off, and the squeeze
    pushed the ball out of the other side); the recentred grasp if it is nearer centred with
    every digit still touching."""
    hg = _spread(hand, obj, spec, part, fingers, side)
    off, placed = _off_centre(hg, part, fingers)
    if abs(off) <= RECENTRE_MM:
        return hg
    try:  # the same placement but for the move across the fingers
        again = _spread(hand, obj, spec, part, fingers, side,
                        place=placed + np.array([off, 0.0, 0.0]))
    except GraspError:
        return hg
    if abs(_off_centre(again, part, fingers)[0]) >= abs(off) or \
            {c.finger for c in hg.contacts} - {c.finger for c in again.contacts}:
        return hg  # no nearer centred, or a digit (the thumb) lost
    return replace(again, notes=again.notes + (
        f"palm moved {off:+.0f} mm across the fingers: their contacts centred on the "
        f"{part.name}",))


def _off_centre(hg, part, fingers) -> tuple[float, np.ndarray]:
    """(offset mm, placed (3,) mm): the offset along the wrist's x (across the fingers) of the
    fingertip contacts' centroid (not the thumb's) from the part's centroid, and where the
    part's centroid is in the wrist's frame (the placement :func:`_spread` found)."""
    R, t = hg.world_T_wrist[:3, :3], hg.world_T_wrist[:3, 3]
    C = part.shape.centroid
    P = [c.achieved for c in hg.contacts if c.finger != "thumb"]
    off = float(R[:, 0] @ (np.mean(P, axis=0) - C)) if P else 0.0
    return off, R.T @ (C - t)


def _spread(hand: Hand, obj, spec, part, fingers, side="right", place=None) -> HandGrasp:
    """Fingertips on the surface around the part, the palm facing it (precision handling).

    The palm faces the grasp point ``X(u, v)`` with the part's centroid under the centroid
    of the fingertips; the palm's distance from the centroid is searched (nearest first from
    ``palm_distance``) until every finger, curled from open until its body meets the part
    (:func:`~handsym.grasp.synthesis.curl.curl_onto`), touches it with its distal pad's
    palmar side, clear of the fingers placed before it, without any segment entering it.
    ``place`` (3,) mm: the one placement to try, the part's centroid in the wrist's frame
    (default: searched).
    """
    N = part.shape.normal(*spec.at)
    R = rotation(-palm_normal(N), spec.fingers_along)  # the palm (-z) along N_H
    C = part.shape.centroid
    tips = cupped_tips(hand)
    sel = [FINGER_NAMES.index(f) for f in fingers]
    cx, cy = tips[sel, 0].mean(), tips[sel, 1].mean()
    d0 = spec.options.get("palm_distance", 60.0)
    last, seen, thumbless = None, None, None
    cands = sorted(((d, dx, dy) for d in np.arange(0.0, 161.0, 10.0)
                    for dx in (0.0, -15.0, 15.0, -30.0, 30.0, -45.0, -60.0)
                    for dy in (0.0, -15.0, 15.0, -30.0, -45.0, -60.0)),
                   key=lambda c: abs(c[0] - d0) + abs(c[1]) + abs(c[2]))
    if place is not None:  # T below puts the wrist-frame point (cx, cy, -d) on C
        cx, cy, cands = place[0], place[1], [(-place[2], 0.0, 0.0)]
    clouds = {f: workspace_cloud(hand, f) for f in fingers}
    # the fingers from the index out, each fanned, then the thumb opposite them
    order = [f for f in FINGER_NAMES if f in fingers]
    fan = {"index": -1.0, "middle": 0.0, "ring": 1.0, "small": 2.0, "thumb": 0.0}
    tried = 0
    for d, dx, dy in cands:
        T = pose(R, C - R @ np.array([cx + dx, cy + dy, -d]))
        if not all(near_surface(part.shape, T, clouds[f]) for f in fingers):
            continue
        if _palm_blocked(obj, hand, T):
            continue
        tried += 1
        if tried > 30:
            break
        q = hand.neutral_posture.copy()
        targets, placed, missing = {}, [], []
        for f in order:
            if f == "thumb":
                continue
            def clear(qq, f=f, placed=tuple(placed), T=T):  # of the hand and the table
                return (self_clearance(hand, qq, f, placed) >= 0.0
                        and support_height(obj, hand, qq, T, f) >= 0.0)

            spreads = [fan[f] * a for a in np.radians([5.0, 0.0, 10.0])]
            got = curl_onto(hand, obj, q, T, f, side, spreads, accept=clear)
            if got is None:
                missing.append(f)
                break
            q = got[0]
            targets[f] = got[1].achieved
            placed.append(f)
        thumb = pulp = ""
        if "thumb" in fingers and not missing:
            # the thumb's pad across the part from the fingers' (opposition): within 105° of
            # their normals' opposite, at least the opposition check's 60° plus 15°
            against = -np.mean([object_normal(obj, p) for p in targets.values()], axis=0) \
                if targets else -N
            against = against / np.linalg.norm(against)
            qt, at_tip = thumb_onto(hand, obj, part, q, T, against, 105.0), False
            if qt is None:  # the pad's centre cannot face it: the pulp at the fingertip
                qt, at_tip = thumb_tip_onto(hand, obj, part, q, T, against), True
            across = spec.options.get("thumb_across_deg")
            if qt is None and across is not None:
                # two hands: the other hand opposes the fingers, the thumb presses across them
                # (on the part's radial side, toward the palm: what holds a basketball against
                # a load across the fingers, which the fingertips alone let slide out)
                radial = T[:3, 0] * (1.0 if hand.side == "left" else -1.0)
                prefer = radial + THUMB_ACROSS_TILT * T[:3, 2]
                prefer /= np.linalg.norm(prefer)
                qt, at_tip = thumb_onto(hand, obj, part, q, T, prefer, across), False
                if qt is None:
                    qt, at_tip = thumb_tip_onto(hand, obj, part, q, T, prefer, across), True
            if qt is None:  # left clear; the opposition check (one hand) says what it lacks
                q = free_posture(hand, obj, q, T, "thumb")
                thumb = "; the thumb finds no pad contact, it is kept clear"
            else:
                q = qt
                tip = T[:3, :3] @ hand.fingertip("thumb", q) + T[:3, 3]
                targets["thumb"] = part.shape.closest_point(tip)
                if at_tip:  # where the pulp touches (its side may touch before its end)
                    c = segment_contact(obj, hand, q, T, "thumb", "distal", None, side,
                                        tol=CONTACT_TOL)
                    targets["thumb"] = targets["thumb"] if c is None else c.achieved
                    pulp = "; the thumb's fingertip pulp on the part"
        if missing:
            last = GraspError(f"the {missing[0]} finds no pad contact on the {part.name} with "
                              f"the palm {d:g} mm from its centre", "reach")
            continue
        try:
            hg = tip_grasp(hand, obj, q, T, targets, side,
                           (f"fingertips curled onto the {part.name}; palm {d:g} mm from "
                            f"its centre{thumb}{pulp}",))
        except GraspError as exc:
            last, seen = exc, exc.grasp or seen
            continue
        if not thumb:
            return hg
        if thumbless is None:  # a grasp with the thumb is looked for a few placements more
            thumbless, tried = hg, max(tried, 26)
    if thumbless is not None:
        return thumbless
    if last is None:
        last = GraspError("no palm placement where every finger may reach", "reach")
    raise GraspError(f"no palm distance gives a grasp of the {part.name} ({last})",
                     last.reason or "reach", seen)


METHOD = GraspMethod("spread", spread, opposition=True)
