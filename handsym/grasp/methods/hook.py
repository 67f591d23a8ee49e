"""Hook grasp through a handle's opening (Figure 6.5: drinking from a mug)."""

from __future__ import annotations

import math

import numpy as np

from handsym.body import body_model
from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.synthesis.body import PENETRATION_TOL, chain_clearance, support_height
from handsym.grasp.synthesis.checks import check_grasp
from handsym.grasp.synthesis.curl import thumb_onto
from handsym.grasp.synthesis.fingers import (
    close_joint,
    free_posture,
    segment_contacts,
)
from handsym.grasp.synthesis.geometry import chains, phalanges, pose, q_with, sample_chain
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES, FINGERS, JOINT_NAMES

__all__ = ["hook", "METHOD"]


def _in_opening(shape, pts) -> np.ndarray:
    """Which points (…, 3) lie in a handle's opening: between the bar and the ring's centre
    (the mug's wall), within the ring's plane slab (one tube radius either side), on the
    kept arc's side. For a :class:`Torus` part."""
    p = shape._to_local(pts)
    rad = np.hypot(p[..., 0], p[..., 1])
    phi = np.arctan2(p[..., 1], p[..., 0])
    return ((np.abs(p[..., 2]) < shape.minor_radius) & (rad < shape.major_radius
            - shape.minor_radius) & (np.abs(phi) <= shape.arc / 2) & (p[..., 0] > 0.0))


def _about(axis, angle) -> np.ndarray:
    """The rotation (3×3) by ``angle`` rad about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _fits(hand, long, opening):
    """How many of ``long`` (index first) fit side by side through a handle's opening (a half
    disc of radius ``opening`` against the wall, mm), their capsules' backs 0.3 mm off the wall
    and their outermost one clear of the bar: every (k, crossing phalanx, its radius) that
    fits, most fingers first, the proximal phalanges before the thinner middle ones; empty
    when none fits."""
    radii = body_model(hand.model).radii
    out = []
    for k in range(len(long), 0, -1):
        for seg in ("proximal", "middle"):
            rho = max(radii[f][seg] for f in long[:k])
            a, h = rho + 0.3, (k - 1) * rho  # the outermost axis: a off the wall, h aside
            if math.hypot(a, h) + rho <= opening - 0.3:
                out.append((k, seg, rho))
    return out


def _thumb_miss(hand, obj, part, T, prefer, within_deg: float = 60.0, tries: int = 12) -> str:
    """Why :func:`~handsym.grasp.synthesis.curl.thumb_onto` found no contact, measured: the
    closest the thumb's fingertip gets (fingertip IK, mm) to the pad targets of the part's
    surface points facing ``prefer`` (within ``within_deg``; the ``tries`` nearest the thumb's
    base), the wrist at ``T``. For the refusal only (a dozen IK solves)."""
    from handsym.grasp.ik import finger_reach, solve_finger
    from handsym.grasp.synthesis.body import distal_radius, pad_target

    (u0, u1), (v0, v1) = part.shape.domain
    U, V = np.meshgrid(np.linspace(u0, u1, 19), np.linspace(v0, v1, 24, endpoint=False))
    P, N = part.shape.point(U, V).reshape(-1, 3), part.shape.normal(U, V).reshape(-1, 3)
    P = P[N @ prefer > np.cos(np.radians(within_deg))]
    if not len(P):
        return f"no point of the {part.name} faces the thumb"
    Tinv = np.linalg.inv(T)
    PW = pad_target(obj, hand, "thumb", P) @ Tinv[:3, :3].T + Tinv[:3, 3]
    base = hand.base_transform("thumb")[:3, 3]
    gap = np.linalg.norm(PW - base, axis=1) - finger_reach(hand, "thumb") - distal_radius(
        hand, "thumb")
    near = np.argsort(gap)[:tries]
    miss = [solve_finger(hand, "thumb", PW[i], tol=1e-2).distance for i in near]
    lo, hi = float(min(miss)), float(max(miss))
    if lo > 1e-2:
        return (f"the thumb's fingertip stays {lo:.1f}-{hi:.1f} mm short of the pad targets on "
                f"the {part.name}'s top nearest it (IK)")
    return (f"the thumb's fingertip reaches the {part.name}'s top, but no posture puts its pad "
            f"there clear of the {part.name}, the fingers and the support")


def _lowest(obj, hand, q, T, skip="thumb") -> float:
    """The height (mm) above the support of the body's lowest capsule or palm vertex, the
    ``skip`` finger's capsules left out (:func:`~handsym.grasp.synthesis.body.support_height`);
    +inf without a support."""
    return support_height(obj, hand, q, T, skip=skip)


def hook(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """Figure 6.5: drinking from a mug: the fingers through the handle's opening, curled round
    its bar, the thumb's pad on top of the handle.

    The part is a :class:`Torus` handle. The fingers (wrist +y) run along the ring's axis the
    way ``fingers_along`` says, the palm side (wrist -z) toward the bar at ``X(u, ·)``, the
    back of the hand toward the ring's centre (the mug); the wrist sits so that the fingers'
    MCP joints are ``depth`` mm (default: 0.8 index proximal phalanges) before the ring's
    plane and their extended proximal phalanges cross it ``inset`` (a fraction, default
    0.45) of the way from the ring's centre to the bar, the fingers centred on the bar's
    height. Then each flexion joint closes from the MCP out until the phalanges beyond it
    touch the object (the circular movement of Figure 6.1, here round the bar's
    cross-section of radius ``minor_radius``); the thumb's fingertip goes on the handle's
    surface facing the thumb side (its top); a placement where it reaches no point there is
    no grasp (the thumb cannot oppose the fingers), nor one whose palm or other fingers go
    through the support (checked before the thumb's IK). Placements nearest the file's
    numbers are tried until the fingers that fit pass through the opening and nothing
    penetrates; when none passes, fewer fingers (or the other phalanx) are tried, and the
    first fit's error is the verdict when none does (where the thumb was what failed, with
    how far its fingertip stays short of the handle's top, :func:`_thumb_miss`).
    """
    shape = part.shape
    if getattr(shape, "kind", "") != "torus":
        raise GraspError(f"a hook grasp goes through a handle's opening: the {part.name} is a "
                         f"{getattr(shape, 'kind', 'shape')}, not a torus")
    long = [f for f in fingers if f != "thumb"]
    if not long:
        raise GraspError("a hook grasp needs fingers besides the thumb")
    u = float(spec.at[0])
    axis = shape.rotation[:, 2]
    e1 = shape.rotation @ np.array([math.cos(u), math.sin(u), 0.0])  # centre -> bar
    along = np.asarray(spec.fingers_along, dtype=float)
    d = axis * (1.0 if along @ axis >= 0 else -1.0)
    if hand.side == "left":
        d = -d  # the mirrored hand keeps its thumb on the same side of the handle
    z = -e1  # the back of the hand toward the ring's centre, the palm side toward the bar
    R = np.column_stack([np.cross(d, z), d, z])
    # the fingers side by side (ab/ad closing their fan, within limits) to pass the opening
    q_start = hand.clip_to_limits(np.zeros(25))
    fr0 = hand.frames(q_start)
    for f in long:
        k = FINGERS[f].joints.index(f"{f}_mcp_flex")
        dx, dy = (fr0[f][k + 1, :3, 3] - fr0[f][k, :3, 3])[:2]
        j = JOINT_NAMES.index(f"{f}_mcp_abd")
        q_start[j] = math.atan2(dx, dy) * (1.0 if hand.side == "right" else -1.0)
    q_start = hand.clip_to_limits(q_start)
    fr0 = hand.frames(q_start)
    mcp, prox = [], []
    for f in long:
        k = FINGERS[f].joints.index(f"{f}_mcp_flex")
        a, b = fr0[f][k, :3, 3], fr0[f][k + 1, :3, 3]
        mcp.append(a)
        prox.append(0.5 * (a + b))
    mcp, prox = np.array(mcp), np.array(prox)
    L = float(np.linalg.norm(fr0["index"][FINGERS["index"].joints.index("index_mcp_flex") + 1,
                                          :3, 3] - mcp[0])) if "index" in long else 40.0
    opening = shape.major_radius - shape.minor_radius
    # how many fingers pass the opening (index first) and with which phalanx in it
    fits = _fits(hand, long, opening)
    if not fits:
        r = body_model(hand.model).radii[long[0]]
        raise GraspError(f"the {part.name}'s opening ({2 * opening:.0f} × {opening:.0f} mm) is "
                         f"too small for this hand's fingers (the {long[0]}'s middle phalanx "
                         f"is {2 * r['middle']:.1f} mm thick)", "geometry")
    L_mid = float(np.linalg.norm(fr0["index"][-2, :3, 3] - fr0["index"][-3, :3, 3]))
    thumb_side = -R[:, 0] if hand.side == "right" else R[:, 0]
    first = None
    for k, seg, rho in fits:  # most fingers first: fewer, or the other phalanx, when they fail
        inside, outside = long[:k], long[k:]
        sel = [long.index(f) for f in inside]
        anchor = np.array([prox[sel, 0].mean(), mcp[:, 1].mean(), 0.0])
        # the MCPs before the ring's plane: the proximal phalanges cross it, or (thicker fingers)
        # the middle phalanges, the MCPs a proximal phalanx and a half further back
        depth0 = spec.options.get("depth", 0.8 * L if seg == "proximal" else L + 0.4 * L_mid)
        # the crossing phalanges' backs just off the wall (their axes one radius and 0.3 mm out)
        inset0 = spec.options.get("inset", (rho + 0.3) / opening)
        last, seen, no_thumb = "no placement tried", None, None
        first_flex = [(f, next(k for k, j in enumerate(hand.finger_joints(f))
                               if JOINT_NAMES[j].endswith("_flex") and "cmc" not in JOINT_NAMES[j]))
                      for f in inside]
        # the hand turned about the crossing fingers' line (round capsules: their fit unchanged)
        # so that the palm and the fingers outside the opening clear the support
        cands = sorted(((dd, ii, tt) for dd in depth0 + np.array([0.0, 8.0, -8.0, 16.0])
                        for ii in inset0 + np.array([0.0, 0.03, 0.06])
                        for tt in np.radians([0.0, 30.0, -30.0, 45.0, -45.0, 60.0, -60.0])),
                       key=lambda c: abs(c[2]) / math.radians(30.0) + abs(c[0] - depth0) / 8.0
                       + abs(c[1] - inset0) / 0.03)
        # the placements where the thumb reached nothing on the handle's top, tried again with
        # the thumb on the object's other parts (a mug's rim) once none gives it the top
        retry = []

        def placements(cands=cands, retry=retry):
            for c in cands[:48]:
                yield (*c, (part,))
            others = tuple(p for p in obj.parts.values() if p is not part)
            for c in retry if others else ():
                yield (*c, others)

        for depth, inset, tilt, onto in placements():
            mcp_at = shape.center + inset * opening * e1 - depth * d
            T = pose(R, mcp_at - R @ anchor)
            if tilt:
                line = shape.center + inset * opening * e1
                Rt = _about(d, tilt)
                T = pose(Rt @ T[:3, :3], Rt @ (T[:3, 3] - line) + line)
            q = q_start.copy()
            try:
                # each finger's chain beyond its MCP at the start, as close_joint tests it
                # first: all of them before any closes (a finger's clearance does not depend
                # on the others' angles; the same verdict, without closing the index first)
                for f, k0 in first_flex:
                    if chain_clearance(obj, hand, q[None], T, f, k0)[0] < -PENETRATION_TOL:
                        raise GraspError(f"the {f} starts inside the object")
                for f in inside:
                    for j in hand.finger_joints(f):
                        if JOINT_NAMES[j].endswith("_flex") and "cmc" not in JOINT_NAMES[j]:
                            q, touched = close_joint(hand, obj, q, T, f, j)
                            if touched is None:
                                raise GraspError(f"the {f} starts inside the object")
                P = chains(hand, q, T)
                through = [f for f in inside if _in_opening(
                    shape, sample_chain(phalanges(P[f], f, ("proximal", "middle")))).any()]
                if len(through) < len(inside):
                    raise GraspError(f"the {', '.join(inside)} do not pass through the opening")
                thumb = ""
                if "thumb" in fingers:
                    # the palm and the other fingers (set as they will be) already through the
                    # support: no thumb posture mends that (saves the thumb's IK, most of
                    # the search's time)
                    qs = q
                    for f in FINGER_NAMES:
                        if f != "thumb" and (f not in fingers or f in outside):
                            qs = free_posture(hand, obj, q_with(hand, qs, f, hand.neutral_posture[
                                list(hand.finger_joints(f))]), T, f)
                    low = _lowest(obj, hand, qs, T)
                    if low < 0.0:
                        raise GraspError(f"the hand goes {-low:.0f} mm through the support",
                                         "support")
                    qt = None
                    for on in onto:
                        qt = thumb_onto(hand, obj, on, q, T, thumb_side)
                        if qt is not None:
                            break
                    if qt is None:  # the thumb cannot oppose the fingers: not a PH grasp
                        if onto[0] is part:
                            no_thumb = T if no_thumb is None else no_thumb
                            retry.append((depth, inset, tilt))
                        where = (f"{part.name}'s top" if onto[0] is part
                                 else " or ".join(o.name for o in onto))
                        raise GraspError(f"the thumb finds no contact on the {where}", "reach",
                                         HandGrasp(side, T, qs, tuple(
                                             c for f in inside for c in segment_contacts(
                                                 hand, obj, qs, T, f, side)), ()))
                    q, thumb = qt, ("; the thumb's fingertip on top of the handle" if on is part
                                    else f"; the thumb's pad on the {on.name} (the {part.name}'s "
                                    "top is out of its reach)")
                for f in FINGER_NAMES:
                    if f not in fingers or f in outside:  # beside the others, clear of the part
                        q = free_posture(hand, obj, q_with(hand, q, f, hand.neutral_posture[
                            list(hand.finger_joints(f))]), T, f)
                low = support_height(obj, hand, q, T)
                if low < 0.0:
                    raise GraspError(f"the hand goes {-low:.0f} mm through the support", "support")
                contacts = []
                for f in fingers:
                    if f not in outside:
                        contacts += segment_contacts(hand, obj, q, T, f, side)
                hg = HandGrasp(side, T, q, tuple(contacts), ())
                check_grasp(obj, hand, hg)
            except GraspError as exc:
                last = str(exc)
                seen = exc.grasp or seen
                continue
            touching = sorted({c.finger for c in contacts}, key=FINGER_NAMES.index)
            fit = (f"{k} of {len(long)} fingers fit the opening ({', '.join(inside)}; "
                   f"{', '.join(outside)} curled outside it); " if outside else "")
            note = (fit + f"fingers through the {part.name}'s opening "
                    f"({inset * opening:.0f} mm from its "
                    f"centre, MCP joints {depth:.0f} mm before it), closed round the bar until "
                    f"contact{thumb}; touching: {', '.join(touching) or 'none'}")
            return HandGrasp(side, T, q, hg.contacts, (note,))
        why, reason = last, "geometry"
        if no_thumb is not None:  # the fingers passed, but the thumb reaches nothing on top
            r = body_model(hand.model).radii[inside[0]]
            elsewhere = [p.name for p in obj.parts.values() if p is not part]
            why = (f"where the fingers pass and the hand clears the support, "
                   f"{_thumb_miss(hand, obj, part, no_thumb, thumb_side)}"
                   + (f", nor does a grasp with the thumb on the {' or '.join(elsewhere)} pass"
                      if elsewhere else "")
                   + (f"; only the {inside[0]}'s middle phalanx ({2 * r['middle']:.1f} mm "
                      f"thick; its proximal phalanx {2 * r['proximal']:.1f} mm) fits the "
                      f"{opening:.0f} mm between the wall and the bar, so its MCP joint is "
                      f"{depth0:.0f} mm before the {part.name}'s plane" if seg == "middle"
                      else ""))
            reason = "reach"
        exc = GraspError(f"no placement passes the fingers through the {part.name}'s "
                         f"opening ({why})", reason, seen)
        first = first or exc
    raise first


METHOD = GraspMethod("hook", hook, fingertip_targets=False, shapes=("torus",))
