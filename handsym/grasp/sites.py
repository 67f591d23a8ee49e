"""Grasp sites found by the planner: approach directions and wrist placements over a part.

An object file needs only its geometry, attributes and tasks; a grasp's ``at`` (the surface
point the palm faces) and ``fingers_along`` (the fingers' direction) are optional overrides.
:func:`candidate_specs` lists sites over the part's surface, nearest the file's own first,
approaches from the side of the support (through the table) left out; the planner runs the
grasp method at each, keeps the grasps that pass every check (:mod:`handsym.grasp.checks`)
and picks the lowest :func:`score`.

Score (lower is better): the grasp's discomfort, the mean squared joint excursion from the
neutral posture as a fraction of each joint's range, less 0.02 per mm of the smallest
clearance among finger–finger, finger–palm and support (counted up to 20 mm): a relaxed hand
that stays clear of itself and of the table wins.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from handsym.hand import Hand

__all__ = ["candidate_specs", "score", "MAX_SITES"]

MAX_SITES = 4  #: sites tried per grasp beyond the file's own (each is one method run)
_CLEARANCE_WEIGHT = 0.02  # per mm
_CLEARANCE_CAP = 20.0  # mm


def score(hand: Hand, q, checks) -> float:
    """The site score of a grasp with angles ``q`` and its checks (lower is better)."""
    lim = hand.joint_limits
    span = np.maximum(lim[:, 1] - lim[:, 0], 1e-9)
    discomfort = float(np.mean(((q - hand.neutral_posture) / span) ** 2))
    clear = [c.value for c in checks if c.name in ("finger-finger", "finger-palm", "support")
             and c.value is not None]
    c = min([_CLEARANCE_CAP] + clear)
    return discomfort - _CLEARANCE_WEIGHT * c


def candidate_specs(spec, part, support=None, n_u: int = 6, n_v: int = 3):
    """Grasp specs at sites over ``part``'s surface: (u, v) on a grid, the fingers along the
    file's direction (made tangent) or the surface's two tangents either way. Ordered by
    the distance from the file's ``at`` (as fractions of the domain), sites higher above the
    support (up to 20 mm) first among near ones; sites whose normal points into the support
    left out."""
    shape = part.shape
    (u0, u1), (v0, v1) = shape.domain
    us = np.linspace(u0, u1, n_u, endpoint=False)
    dv = (v1 - v0) / (n_v + 1)
    vs = v0 + dv * np.arange(1, n_v + 1)
    if spec.at is not None:
        at0 = np.array(spec.at, dtype=float)
        us = np.unique(np.r_[us, at0[0]])
        vs = np.unique(np.r_[vs, np.clip(at0[1] + np.array([-dv, dv]) / 2, v0, v1)])
    else:
        at0 = np.array((us[0], vs[len(vs) // 2]))
    p0 = shape.point(*at0)
    along0 = None if spec.fingers_along is None else np.asarray(spec.fingers_along, float)
    out = []
    for u in us:
        for v in vs:
            n, regular = shape.regular_normals(u, v)
            if not regular:  # no normal there (eq. 5.1; a mesh's rays missing it): no site
                continue
            if support is not None and n @ support[1] < -0.5:
                continue  # the palm would face the table from beneath it
            up = 0.0 if support is None else float(np.clip(
                (shape.point(u, v) - p0) @ support[1] / 20.0, -1.0, 1.0))
            tu, tv = shape.tangents(u, v)
            dirs = [tu, -tu, tv, -tv]
            if along0 is not None:
                dirs.insert(0, along0 - n * (along0 @ n))
            for k, t in enumerate(dirs):
                if np.linalg.norm(t) < 1e-9:
                    continue
                t = t / np.linalg.norm(t)
                d_at = float(np.hypot((u - at0[0]) / (u1 - u0), (v - at0[1]) / (v1 - v0)))
                if d_at < 1e-9 and k == 0 and along0 is not None:
                    continue  # the file's own site
                d_al = 0.0 if along0 is None else float(1.0 - t @ along0 /
                                                        max(np.linalg.norm(along0), 1e-12))
                out.append((d_at + 0.1 * d_al - 0.1 * up, (float(u), float(v)), tuple(t)))
    out.sort(key=lambda x: x[0])
    # one site once: the grid's points and the file's own (u, v), given to fewer digits, and a
    # tangent along the file's direction would otherwise repeat a site (the mug's handle, the
    # screwdriver: the first four sites tried were the file's own, 1e-8 apart)
    span = np.array([u1 - u0, v1 - v0])
    kept = [] if spec.at is None or along0 is None else [(at0, along0 / np.linalg.norm(along0))]
    sites = []
    for _, at, along in out:
        a, t = np.array(at), np.array(along)
        if any(np.all(np.abs(a - b) < 1e-6 * span) and t @ s > np.cos(np.radians(1.0))
               for b, s in kept):
            continue
        kept.append((a, t))
        sites.append(replace(spec, at=at, fingers_along=along))
    return sites


def whole_hand_ik(hand: Hand, obj, hg):
    """All 25 angles by the IK module (``hand.ik_hand``, least discomfort) for the fingertips
    of the fingers touching with their distal pads; kept only if it passes the same checks
    (no penetration, limits, pads on the surface), else the synthesis's own angles stay (and
    the notes say why)."""
    from handsym.grasp.synthesis.body import segment_contact
    from handsym.grasp.synthesis.checks import CONTACT_TOL, check_grasp
    from handsym.grasp.synthesis.types import GraspError, HandGrasp

    T = hg.world_T_wrist
    tips0 = hand.fingertips(hg.q)
    # only distal-pad contacts are IK targets; a finger touching with another phalanx (the
    # lateral pinch's middle phalanx) keeps the synthesis's angles
    at_tip = [c for c in hg.contacts if c.segment == "distal" and c.face == "palmar"]
    if not at_tip or not hasattr(hand, "ik_hand"):
        return hg
    names = [f for f in ("thumb", "index", "middle", "ring", "small")]
    targets = {c.finger: tips0[names.index(c.finger)] for c in at_tip}
    try:
        res = hand.ik_hand(targets, q=hg.q, q0=hg.q, objective="discomfort", tol=1e-3)
    except (ValueError, RuntimeError) as exc:
        return replace(hg, notes=hg.notes + (f"angles: the planner's (ik_hand failed: {exc})",))
    if not res.success:
        return replace(hg, notes=hg.notes + ("angles: the planner's damped least squares "
                                             "(ik_hand did not reach every target)",))
    q = np.array(res.q, dtype=float)
    contacts = []
    for c in hg.contacts:
        if c in at_tip:
            c = segment_contact(obj, hand, q, T, c.finger, "distal", c.target, c.side,
                                tol=CONTACT_TOL)
            if c is None:
                return replace(hg, notes=hg.notes + ("angles: the planner's damped least "
                                                     "squares (a pad leaves the surface with "
                                                     "the least-discomfort IK)",))
        contacts.append(c)
    cand = HandGrasp(hg.side, T, q, tuple(contacts), hg.notes)
    try:
        check_grasp(obj, hand, cand)
    except GraspError as exc:
        return replace(hg, notes=hg.notes + (f"angles: the planner's damped least squares "
                                             f"(the least-discomfort IK solution fails: {exc})",))
    return replace(cand, notes=hg.notes + ("angles: whole-hand IK (hand.ik_hand, IPOPT, least "
                                           "discomfort) for the fingertips",))


def _attempt(hand: Hand, obj, spec, part, fingers, method, needs_opposition, side):
    """One site: the method's grasp, refined and checked. (grasp, checks) or GraspError."""
    from handsym.grasp.checks import check_grasp_body, failed, support_plane
    from handsym.grasp.synthesis.checks import check_grasp
    from handsym.grasp.synthesis.types import GraspError

    def measured(exc):  # the nearest grasp's checks, for the refusal (Plan.checks)
        if getattr(exc, "grasp", None) is not None:
            exc.measured = check_grasp_body(obj, hand, exc.grasp, support=support_plane(obj),
                                            needs_opposition=needs_opposition)
        return exc

    try:
        hg = method(hand, obj, spec, part, fingers, side=side)
    except GraspError as exc:
        measured(exc)
        raise
    try:
        check_grasp(obj, hand, hg)
    except GraspError as exc:
        exc.checks = ()  # the method made a grasp that fails: other sites may repair it
        measured(exc)
        raise
    # the least-discomfort angles first; the method's own when those fail a body check (the
    # IK knows the fingertips, not the fingers' bodies)
    tries = [whole_hand_ik(hand, obj, hg), hg] if method.fingertip_targets else [hg]
    first = None
    for k, cand in enumerate(tries):
        if k and np.array_equal(cand.q, tries[0].q):
            break  # the IK kept the method's angles: nothing else to try
        checks = check_grasp_body(obj, hand, cand, support=support_plane(obj),
                                  needs_opposition=needs_opposition)
        bad = failed(checks)
        if not bad:
            if k:
                cand = replace(cand, notes=cand.notes + (
                    "angles: the method's (the least-discomfort IK's fail the body checks: "
                    + "; ".join(str(c) for c in failed(first)) + ")",))
            return cand, checks
        first = first or checks
    bad = failed(first)
    exc = GraspError("the grasp fails its checks: " + "; ".join(str(c) for c in bad),
                     bad[0].name)
    exc.checks = exc.measured = first  # the method made a grasp: other sites may repair it
    raise exc


def find_grasp(hand: Hand, obj, spec, part, fingers, method, *, needs_opposition=False,
               side="right", max_sites: int = MAX_SITES, site_ok=None):
    """The grasp of ``part`` by ``method`` that passes every check: the file's own site
    first (the thesis's placements are kept when they pass); if its grasp fails a check (a
    method that finds no grasp there at all raises at once), or the file gives no site, the
    better-scoring of the first two of up to ``max_sites`` sites the planner finds
    (:func:`candidate_specs`; ``site_ok(spec)``, if given, must accept a site, e.g. the
    tipping check at its height). Returns (grasp, checks, note); raises
    :class:`~handsym.grasp.synthesis.GraspError` with the reason of the file's site (or of
    the first site tried) when none passes."""
    from handsym.grasp.checks import support_plane
    from handsym.grasp.synthesis.types import GraspError

    first, measured = None, []
    if spec.at is not None and spec.fingers_along is not None:
        try:
            hg, checks = _attempt(hand, obj, spec, part, fingers, method, needs_opposition,
                                  side)
            return hg, checks, "site: the object file's (at, fingers_along)"
        except GraspError as exc:
            first = exc
            measured.append(getattr(exc, "measured", ()))
        if getattr(first, "checks", None) is None:
            # the method's own search found nothing at this site: more sites would repeat it
            raise first
    file_site = first  # the file's own site's failure, None when the file gives no site
    found = []
    tried = 0
    for cand in candidate_specs(spec, part, support_plane(obj)):
        if tried >= max_sites or len(found) >= 2:  # the better of the first two that pass
            break
        if site_ok is not None and not site_ok(cand):
            continue
        tried += 1
        try:
            hg, checks = _attempt(hand, obj, cand, part, fingers, method, needs_opposition,
                                  side)
        except GraspError as exc:
            first = first or exc
            measured.append(getattr(exc, "measured", ()))
            continue
        found.append((score(hand, hg.q, checks), cand, hg, checks))
    if not found:
        why = first if first is not None else GraspError("no site tried", "geometry")
        # the reason is the file's site's, else the first of the planner's own sites'
        others = (f"and {tried} other sites the planner tried fail too" if file_site
                  is not None else f"at the first of {tried} sites the planner tried (the "
                  "file gives none); the others fail too")
        exc = GraspError(f"{why} ({others})", getattr(why, "reason", None) or "geometry")
        exc.measured = next((m for m in measured if m), ())
        raise exc
    s, cand, hg, checks = min(found, key=lambda x: x[0])
    where = (f"the file's site fails ({file_site.reason}: {file_site}); "
             if file_site is not None else "the file gives none; ")
    u, v = cand.at
    note = (f"site: {where}found by the planner: at = ({u:.3f}, {v:.3f}), fingers along "
            f"{np.round(cand.fingers_along, 3).tolist()} (score {s:.3f}, of {tried} tried)")
    return hg, checks, note
