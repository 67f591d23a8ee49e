"""A plan's mechanics in one place: its contacts, load, quality and statics, and the two calls the
planner uses to prefer grasps that hold: :func:`score` (rank candidates) and :func:`gate` (the
physics check as the final test).

The load a grasp must hold is the object's weight (gravity along the world's -z) except for the
pull and push tasks, whose load is the task's own, with the force of the object's weight
(``m g``: the object files give no task force): a pull action (PL, the fingers hooked round a
bar, Section 5.6) is resisted along the fingers (the wrist's +y: the bar pulls out of the hook,
away from the forearm); a power grasp pulled (the joystick) is resisted away from the palm (the
wrist's -z; the palm faces the object, the wrist's z axis is the object's outward normal at the
grasp point); a push presses the object into the palm (+z).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from handsym.grasp.quality import (
    CONE_EDGES,
    HULL_EDGES,
    GraspQuality,
    grasp_quality,
    skin_friction,
)
from handsym.grasp.statics import GRAVITY_MM, ContactSet, Statics, solve_forces
from handsym.hand import Hand

__all__ = ["inward_normals", "world_T_object", "contact_set", "load_direction", "friction",
           "quality", "pulled", "one_way", "load_point", "statics", "TOUCH", "PALM_CONTACT_GAP",
           "palm_contacts", "touches", "grasp_score", "score",
           "gate", "verify", "prefer_holding", "report"]

_H = 1e-4  # mm: central-difference step of the object's signed distance


def _require(plan):
    if getattr(plan, "grasp_object", None) is None or getattr(plan, "hand", None) is None:
        raise ValueError("plan has no grasp_object/hand: make it with handsym.grasp.plan")
    if not plan.reachable:
        raise ValueError(f"the {plan.object} is out of reach: the plan has no grasp to assess")


def inward_normals(obj, points_obj) -> np.ndarray:
    """Unit normals (k, 3) into ``obj`` at object-frame points (k, 3) mm: -∇ signed distance."""
    P = np.asarray(points_obj, dtype=float)
    parts = list(getattr(obj, "parts", {}).values())
    if len(parts) == 1 and hasattr(parts[0].shape, "surface_normals") and P.ndim == 2:
        # a mesh: its nearest face's normal, the gradient of its signed distance near the
        # surface (one query, not six a point for the differences); those farther: the
        # differences
        n = -parts[0].shape.surface_normals(P)
        far = np.isnan(n[:, 0])
        if far.any():
            n[far] = _differences(obj, P[far])
        return n
    return _differences(obj, P)


def _differences(obj, P) -> np.ndarray:
    """Unit normals into ``obj`` at points ``P`` (..., 3) mm: minus the central differences of
    its signed distance, normalised."""
    g = np.stack([(obj.signed_distance(P + _H * e) - obj.signed_distance(P - _H * e)) / (2 * _H)
                  for e in np.eye(3)], axis=-1)
    return -g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-12)


def world_T_object(plan) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = plan.grasp_object.initial_position
    return T


def contact_set(plan) -> ContactSet:
    """Every hand's contacts of ``plan`` (world frame) with the object's normals there
    (computed once per plan: quality, statics and physics share it)."""
    cached = plan.__dict__.get("_contact_set")
    if cached is not None:
        return cached
    cs = _contact_set(plan)
    object.__setattr__(plan, "_contact_set", cs)  # a cache, as functools.cached_property does
    return cs


def _contact_set(plan) -> ContactSet:
    _require(plan)
    obj = plan.grasp_object
    T = world_T_object(plan)
    rows = [(h, c.target, c.finger, c.segment) for h, hg in enumerate(plan.hand_grasps)
            for c in hg.contacts]
    for h, hg in enumerate(plan.hand_grasps):
        hand = plan.hand if h == 0 else _other(plan.hand)
        rows += [(h, p, "palm", "palm") for p in palm_contacts(obj, hand, hg, T)]
    P = np.array([r[1] for r in rows], dtype=float).reshape(-1, 3)
    N = inward_normals(obj, P - T[:3, 3]) if len(P) else np.zeros((0, 3))
    return ContactSet(P, N, tuple(r[2] for r in rows), tuple(r[3] for r in rows),
                      tuple(r[0] for r in rows), T[:3, 3] + obj.center_of_mass,
                      obj.mass * 1e-3)


def _other(hand: Hand):
    from handsym.grasp.planner import other_hand

    return other_hand(hand)


#: mm: a point of the palm's surface this close to the object (or inside it, pressing its pad)
#: touches it. The planner's contacts are the fingers'; the palm of a power grasp touches too
#: (MuJoCo finds it pressed 1-2 mm into the object), and a power grasp's closure needs it.
PALM_CONTACT_GAP = 0.5


def palm_contacts(obj, hand: Hand, hg, world_T_obj) -> np.ndarray:
    """Where the palm touches ``obj`` (m, 3) mm world, m <= 4: of the palm's surface samples
    within :data:`PALM_CONTACT_GAP` of the object, projected onto its surface, the extreme
    ones along the patch's two principal directions (a line or patch contact by its ends),
    or the deepest one of a small patch."""
    from handsym.grasp.synthesis.body import _palm_samples, posed_arrays  # the checks' samples

    T_obj_wrist = np.linalg.inv(world_T_obj) @ hg.world_T_wrist
    *_, verts = posed_arrays(hand, hg.q, T_obj_wrist)
    S = _palm_samples(verts)
    # samples farther than 10 mm need no exact distance (the palm presses at most its 3 mm
    # pad's depth in: the checks' limit)
    sd = obj.signed_distance(S, bound=10.0)
    near = sd <= PALM_CONTACT_GAP
    if not near.any():
        return np.zeros((0, 3))
    P = S[near] + sd[near, None] * inward_normals(obj, S[near])  # onto the surface
    c = P.mean(axis=0)
    _, sv, Vt = np.linalg.svd(P - c, full_matrices=False)
    picks = {int(np.argmin(sd[near]))}
    for k in range(min(2, len(sv))):
        t = (P - c) @ Vt[k]
        if t.max() - t.min() > 2.0:  # mm: a patch longer than this is held by its ends
            picks |= {int(np.argmin(t)), int(np.argmax(t))}
    if len(picks) > 1:
        picks.discard(int(np.argmin(sd[near])))
    out = P[sorted(picks)]
    return out @ world_T_obj[:3, :3].T + world_T_obj[:3, 3]


def load_direction(plan) -> np.ndarray:
    """The unit direction (3,) world of the task's load on the object (see the module doc)."""
    kind = plan.action[:2]
    T = np.asarray(plan.wrist_pose)
    if kind == "PL":  # a pull with the fingers hooked round a bar: it pulls along them
        return T[:3, 1].copy()
    if plan.task == "pull":  # a power grasp pulled: the object pulls out of the palm
        return -T[:3, 2]
    if kind == "PU" or plan.task == "push":  # pushed: the object presses into the palm
        return T[:3, 2].copy()
    return np.array([0.0, 0.0, -1.0])


def friction(plan) -> float:
    return skin_friction(getattr(plan.grasp_object, "material", None))


def quality(plan, *, edges: int = HULL_EDGES, torsion: float = 0.0) -> GraspQuality:
    """:func:`.quality.grasp_quality` of the plan's contacts about the centre of mass."""
    cs = contact_set(plan)
    if len(cs.points) == 0:
        return GraspQuality(False, 0.0, 0.0, 0, friction(plan), edges, 1.0, torsion,
                            "no contacts")
    return grasp_quality(cs.points, cs.normals, mu=friction(plan), edges=edges,
                         center=cs.center, torsion=torsion)


def pulled(plan) -> bool:
    """A pull or push task: the load acts at the grasp, the object's support takes the rest."""
    return plan.task in ("pull", "push") or plan.action[:2] in ("PL", "PU")


def one_way(plan) -> bool:
    """A grasp made to resist its task's load only: a pull or push, or a hook (the drink's
    fingers through a mug's handle). The physics check's task run decides it; the six
    directions are reported."""
    spec = plan.grasp_object.grasps.get(plan.grasp) if plan.grasp_object is not None else None
    return pulled(plan) or (spec is not None and spec.method == "hook")


def load_point(plan, cs: ContactSet | None = None) -> np.ndarray:
    """Where the task's load acts (3,) mm world: the centre of mass, or for pull and push the
    contacts' centroid (the hand pulls the lever or stick there; the door's hinge or the
    joystick's base takes the moment about it)."""
    cs = contact_set(plan) if cs is None else cs
    return cs.points.mean(axis=0) if pulled(plan) and len(cs.points) else cs.center


def statics(plan, direction=None, *, edges: int = CONE_EDGES, limits=None) -> Statics:
    """The least-effort forces holding the task's load (``direction`` overrides it, unit (3,)
    world) at :func:`load_point` and the joint torques of every hand (N, N·mm)."""
    cs = contact_set(plan)
    cs = replace(cs, center=load_point(plan, cs))
    d = load_direction(plan) if direction is None else np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    load = cs.mass * GRAVITY_MM * 1e-3 * d  # kg · m/s² = N
    if direction is None and touches(plan):
        load = np.zeros(3)
    hands = [plan.hand]  # the mirror hand only for a second grasp (building it takes 0.4 ms)
    if len(plan.hand_grasps) > 1:
        hands += [_other(plan.hand)] * (len(plan.hand_grasps) - 1)
    s = solve_forces(cs, load, mu=friction(plan), edges=edges, limits=limits,
                     hand_grasps=plan.hand_grasps, hands=hands)
    if direction is None and touches(plan):
        s = replace(s, verdict=TOUCH + "; no load to hold")
    return s


#: What a touch is to the mechanics.
TOUCH = "a touch holds nothing: the object rests on its support"


def touches(plan) -> bool:
    """A touch (TO): one finger on an object that its support holds."""
    return plan.action[:2] == "TO"


def grasp_score(obj, hand_grasps, hand: Hand | None = None) -> float:
    """ε of the contacts of ``hand_grasps`` (HandGrasps in the object's frame, as the grasp
    methods return them) about ``obj``'s centre of mass, 0 without force closure: the ranking a
    candidate search can use before it builds a plan. With ``hand`` (the first grasp's; the
    others are its mirror image) the palm's contacts count too, as in :func:`quality`."""
    P = [c.target for hg in hand_grasps for c in hg.contacts]
    if hand is not None:
        for h, hg in enumerate(hand_grasps):
            P.extend(palm_contacts(obj, hand if h == 0 else _other(hand), hg, np.eye(4)))
    if len(P) == 0:
        return 0.0
    P = np.array(P, dtype=float).reshape(-1, 3)
    q = grasp_quality(P, inward_normals(obj, P),
                      mu=skin_friction(getattr(obj, "material", None)),
                      center=obj.center_of_mass)
    return q.epsilon


def score(plan) -> float:
    """The planner's ranking of candidate grasps, larger is better: ε when the grasp is force
    closure, else minus the load's shortfall (0 if the statics hold the load without closure,
    -1 if they cannot)."""
    q = quality(plan)
    if q.force_closure:
        return q.epsilon
    return 0.0 if statics(plan).feasible else -1.0


def gate(plan, **options):
    """The physics check (:func:`.physics.simulate`) as the final test: ``(rollout, "")``,
    ``rollout.held`` saying whether the plan passes, or ``(None, reason)`` when the check cannot
    run here (no MuJoCo, or geometry the scene cannot build)."""
    from handsym.grasp import physics

    if touches(plan):
        return None, TOUCH
    try:
        return physics.simulate(plan, **options), ""
    except physics.PhysicsUnavailable as exc:
        return None, str(exc)


def verify(plan, verdict_only: bool = True):
    """``plan`` with the physics check's rollout (``Plan.physics``) and a line of its
    explanation saying how it went, or that it could not run. ``verdict_only`` (the planner's
    gate): stop at the first drop; False runs every direction."""
    rollout, why = gate(plan, verdict_only=verdict_only)
    if rollout is None:
        line = (f"physics: not checked ({why})" if why == TOUCH
                else f"physics: the check could not run ({why})")
    else:
        w = rollout.worst
        line = (f"physics: {'held' if rollout.held else 'NOT held'} in MuJoCo ("
                f"{sum(r.held for r in rollout.runs)} of {len(rollout.runs)} runs held; worst "
                f"drift {w.drift_mm:.1f} mm, {w.drift_deg:.1f}° under '{w.name}'"
                + ("; the check stops at the first drop" if verdict_only and not rollout.held
                   else "") + ")")
    return replace(plan, physics=rollout, explanation=plan.explanation + "\n" + line)


def prefer_holding(plan, alternatives=(), variants=(), label: str = ""):
    """The planner's last step: ``plan`` verified (:func:`verify`); if the physics check ran and
    the object dropped, first its ``variants`` (``(label, plan)`` pairs: the same grasp made
    the other ways its options list, e.g. a wrap at its file's other obliquities; a str in
    place of the plan says why that one could not be made), verified in their order, then the
    ``alternatives`` (plans of the object's other grasps) ranked by :func:`score` (quality)
    and verified in that order; each may be a callable giving them, called only then. The
    first that holds is returned, its explanation naming the variant or the grasp it
    replaced; else ``plan`` with its verdict and a line naming what was tried. ``label``: how
    ``plan`` itself was made, when it has variants (e.g. "oblique_deg = 30°")."""
    first = verify(plan)
    if first.physics is None or first.physics.held:
        return first
    made = []
    for alt_label, alt in (variants() if callable(variants) else variants):
        if isinstance(alt, str):
            made.append(f"{alt_label}: {alt}")
            continue
        v = verify(alt)
        made.append(f"{alt_label}: {_how(v)}")
        if v.verified:
            w = next((r for r in first.physics.runs if not r.held), first.physics.worst)
            return replace(v, explanation=v.explanation + f"\nvariant: the grasp '{plan.grasp}'"
                           + (f" made with {label}" if label else " as first made")
                           + f" drops the object in MuJoCo (under '{w.name}': {w.drift_mm:.1f} "
                           f"mm, {w.drift_deg:.1f}°); made with {alt_label} it holds")
    if made:
        first = replace(first, explanation=first.explanation + f"\nvariant: no other way of "
                        f"making '{plan.grasp}' holds either: " + "; ".join(made))
    others = list(alternatives() if callable(alternatives) else alternatives)
    if not others:
        return first
    ranked = sorted(others, key=score, reverse=True)
    tried = []
    for alt in ranked:
        v = verify(alt)
        tried.append(f"{alt.grasp} (score {score(alt):.4f}: {_how(v)})")
        if v.verified:
            return replace(v, explanation=v.explanation + f"\nranking: the decision's grasp "
                           f"'{plan.grasp}' drops the object in MuJoCo; of its alternatives "
                           f"ranked by quality, '{alt.grasp}' holds")
    return replace(first, explanation=first.explanation + "\nranking: no alternative grasp "
                   "holds either: " + "; ".join(tried))


def _how(verified_plan) -> str:
    return {True: "held", False: "dropped", None: "not checked"}[verified_plan.verified]


def report(plan, rollout_figure=None) -> tuple[str, dict]:
    """The mechanics of ``plan`` for the command line: (text, JSON-ready dict), with the
    physics check's rollout when the plan was verified; ``rollout_figure`` (a path) draws the
    rollout's worst run."""
    q, s = plan.quality, plan.statics
    lines = [f"quality: {q}", f"statics: {s.verdict}"]
    out = {"quality": q.to_dict(), "statics": s.to_dict()}
    r = getattr(plan, "physics", None)
    if r is not None:
        from handsym.grasp import physics

        lines.append(str(r))
        out["physics"] = r.to_dict()
        if rollout_figure is not None:
            physics.plot_rollout(r, plan, rollout_figure)
            lines.append(f"wrote {rollout_figure} (keyframes of the '{r.worst.name}' run)")
    return "\n".join(lines), out
