"""The grasping flowchart of thesis Figure 5.7 as one function, :func:`plan`.

object -> task -> decision (perceptrons) -> stability -> hands and fingers -> wrist pose
(x_w = A x_c) -> reachability -> contact targets -> joint angles of every hand -> checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from handsym.grasp import synthesis
from handsym.grasp.checks import Check, hands_opposition
from handsym.grasp.methods import METHODS
from handsym.grasp.object_types import GraspObject
from handsym.grasp.objects import load_object
from handsym.grasp.rules import (
    Action,
    ActionKind,
    final_position_check,
    finger_number,
    hands_needed,
)
from handsym.grasp.sites import find_grasp
from handsym.grasp.stability import TippingCheck, tipping_check
from handsym.grasp.synthesis import Contact, GraspError, HandGrasp
from handsym.hand import Hand
from handsym.model import FINGER_NAMES

__all__ = ["Plan", "other_hand", "OPPOSITION", "plan", "gate_again"]


@dataclass(frozen=True)
class Plan:
    """The outcome of :func:`plan` (world frame, mm, rad).

    ``q``, ``wrist_pose`` and ``contacts`` are the first (right) hand's; ``hand_grasps``
    holds every hand. When ``reachable`` is False the object is out of reach of the fixed
    wrist: ``q`` is None and ``wrist_correction`` (mm, world) says how far and in which
    direction the wrist must move.
    """

    object: str
    task: str
    attributes: dict
    grasp: str  #: the decision's grasp type (e.g. "handle")
    part: str
    action: str  #: e.g. "PH3", "PG"
    hands: int
    fingers: tuple[str, ...]
    reachable: bool
    wrist_pose: np.ndarray | None
    q: np.ndarray | None
    contacts: tuple[Contact, ...]
    explanation: str
    hand_grasps: tuple[HandGrasp, ...] = field(default=(), repr=False)
    wrist_correction: np.ndarray | None = None
    wrist_from_com: np.ndarray | None = field(default=None, repr=False)  #: A of eq. 5.8
    stability: TippingCheck | None = None
    #: every check of every hand with its measured value (:mod:`handsym.grasp.checks`)
    checks: tuple[Check, ...] = field(default=(), repr=False)
    #: False when the hand cannot make the grasp (only with ``plan(..., strict=False)``);
    #: ``reason`` then names why (a code of :data:`handsym.grasp.checks.REASONS`)
    feasible: bool = True
    reason: str | None = None
    #: the object and the (first) hand planned for: what the mechanics of :mod:`.assess` need
    grasp_object: GraspObject | None = field(default=None, repr=False, compare=False)
    hand: object = field(default=None, repr=False, compare=False)
    #: the physics check's :class:`.physics.Rollout` (``plan(..., verify=True)``), else None
    physics: object = field(default=None, repr=False, compare=False)
    #: how the grasp was made when its options list several ways (a wrap's obliquities:
    #: "oblique_deg = 20°"), else ""
    variant: str = ""

    @property
    def verified(self) -> bool | None:
        """Held in the physics check; None when it was not run or could not run."""
        return None if self.physics is None else bool(self.physics.held)

    # ---- mechanics (handsym.grasp.assess; computed once, on first use) -------------------
    @cached_property
    def quality(self):
        """Force closure, Ferrari–Canny ε and hull volume (:class:`.quality.GraspQuality`)."""
        from handsym.grasp import assess

        return assess.quality(self)

    @cached_property
    def statics(self):
        """The least-effort forces holding the task's load (:class:`.statics.Statics`)."""
        from handsym.grasp import assess

        return assess.statics(self)

    @property
    def forces(self):
        """(k, 3) N: each contact's force on the object; None when the load cannot be held."""
        return self.statics.forces

    @property
    def torques(self):
        """(25,) N·mm per hand, τ = Σ Jᵀ F; () when the load cannot be held."""
        return self.statics.torques

    def to_html(self, path, hand: Hand | None = None, obj=None):
        """Write a self-contained 3-D page of this grasp to ``path`` (a viser scene, no server;
        see :func:`handsym.view.static.plan_html`; ``hand``: the hand it was planned for)."""
        from handsym.view.static import plan_html

        return plan_html(self, path, hand=hand, obj=obj)

    def to_dict(self) -> dict:
        def arr(a):
            return None if a is None else np.round(np.asarray(a, dtype=float), 4).tolist()

        return {
            "object": self.object, "task": self.task, "attributes": self.attributes,
            "grasp": self.grasp, "part": self.part, "action": self.action, "hands": self.hands,
            "fingers": list(self.fingers), "variant": self.variant, "reachable": self.reachable,
            "feasible": self.feasible, "reason": self.reason,
            "checks": [{"name": c.name, "value": None if c.value is None else round(c.value, 4),
                        "limit": c.limit, "unit": c.unit, "ok": c.ok, "where": c.where,
                        "side": c.side} for c in self.checks],
            "wrist_correction_mm": arr(self.wrist_correction),
            "explanation": self.explanation,
            "hand": [{
                "side": hg.side, "wrist_pose": arr(hg.world_T_wrist),
                "q_deg": arr(np.degrees(hg.q)),
                "contacts": [{"finger": c.finger, "segment": c.segment,
                              "target_mm": arr(c.target), "achieved_mm": arr(c.achieved),
                              "distance_mm": round(c.distance, 4)} for c in hg.contacts],
            } for hg in self.hand_grasps],
        }


def other_hand(hand: Hand):
    """The same hand model (limits and all) on the other side: the mirror image."""
    other = "left" if hand.side == "right" else "right"
    return Hand.from_model(replace(hand.model, side=other))


def _attributes(obj: GraspObject, task: str, given: dict) -> dict:
    enc = obj.decision.encoding
    attrs = {}
    if "task" in enc:
        attrs["task"] = task
    defaults = {"temperature": obj.temperature, "weight": obj.weight_class,
                "fragility": obj.fragility}
    for k, v in defaults.items():
        if k in enc and v is not None and v in enc[k]:
            attrs[k] = v
    for k, v in given.items():
        if v is None:
            continue
        if k not in enc:
            raise ValueError(f"attribute {k!r} is not an input of the {obj.name}'s decision; "
                             f"its inputs: {', '.join(enc) or 'none'}")
        attrs[k] = v
    return attrs


def _action(obj, spec, part, heavy: bool) -> Action:
    text = spec.heavy_action if (heavy and spec.heavy_action) else spec.action
    if len(text) > 2:
        return Action.parse(text)
    kind = ActionKind(text)
    if kind in (ActionKind.PRECISION_HANDLING, ActionKind.PINCH):
        return Action(kind, finger_number(part.rho))
    if kind is ActionKind.PULL:
        return Action(kind, 4)  # PL4, the largest pull of Section 5.5 (docs/grasping.md)
    if kind is ActionKind.PUSH:
        return Action(kind, 5)
    return Action(kind)


def _stability(obj, spec, part, action) -> TippingCheck | None:
    if obj.stability is None or action.kind not in (ActionKind.TOUCH, ActionKind.PULL,
                                                    ActionKind.PUSH, ActionKind.PINCH):
        return None
    # no site given: the highest point of the part (the planner's sites are each checked)
    height = float(part.shape.point(*spec.at)[2]) if spec.at is not None else \
        float(part.shape.mesh().vertices[:, 2].max())
    return tipping_check(obj.weight, obj.stability.base_radius, float(obj.center_of_mass[2]),
                         obj.stability.push_force, max(height, 1e-6))


def _antipodal(spec, part):
    if spec.at is None:  # the planner finds the other hand's site too
        return spec
    u, v = spec.at
    if part.shape.kind == "sphere":
        return replace(spec, at=(u + math.pi, math.pi - v))
    return replace(spec, at=(u + math.pi, v))


#: the grasp types whose thumb must oppose the fingers (issue 12)
OPPOSITION = (ActionKind.POWER_GRASP, ActionKind.PRECISION_HANDLING, ActionKind.PINCH)


def _translate(T, t):
    M = np.array(T, dtype=float)
    M[:3, 3] += t
    return M


def plan(hand: Hand, obj, task: str, *, place_wrist: bool = True, strict: bool = True,
         verify: bool = True, _grasp: str | None = None, _variant: int | None = None,
         **attributes) -> Plan:
    """Plan the grasp of ``obj`` (a :class:`GraspObject` or a library name) for ``task``.

    ``attributes`` are the decision's inputs by name (``temperature="hot"``,
    ``weight="heavy"``); the object's own values are the defaults. With ``place_wrist``
    (default) the wrist is put where the grasp needs it; with ``place_wrist=False`` the
    hand's current ``wrist_pose`` is kept and the plan says whether the object is within
    reach, and if not, how far the wrist must move.

    Every grasp is checked (``Plan.checks``: penetration, finger–finger, finger–palm,
    support, contacts on the pads, joint limits, thumb opposition for PG/PH/PI); a grasp
    site that fails is replaced by the best one the planner finds (:mod:`.sites`).

    Raises ``ValueError`` for an unknown task or attribute and :class:`GraspError` (with a
    ``reason`` code) when no grasp passes every check. With ``strict=False`` such a plan is
    returned instead, ``feasible=False`` and ``reason`` set (for population studies).

    With ``verify`` (default) the grasp is checked in MuJoCo (:func:`.physics.simulate`):
    ``Plan.physics`` holds the rollout and ``Plan.verified`` the verdict (None when the check
    could not run; the explanation says why). The gate stops at the first dropped run;
    ``handsym.grasp.assess.verify(plan, verdict_only=False)`` runs every direction. When the
    chosen grasp drops the object, the object's other grasps of the same kind are planned,
    ranked by quality (:func:`.assess.score`) and gated in that order; the first that holds is
    the plan (the explanation names the grasps tried), else the chosen grasp with its verdict.
    A grasp whose options list several ways of making it (a wrap's ``oblique_deg`` as a list
    of angles, :func:`.methods.wrap.variants`) is planned the first way; only when that drops
    the object are the others made, in the file's order and before the other grasps, the first
    that holds being the plan (its explanation names it).

    """
    if not isinstance(hand, Hand):
        raise ValueError(f"hand must be a handsym.Hand, got {hand!r}")
    if isinstance(obj, str):
        obj = load_object(obj)
    if not isinstance(obj, GraspObject):
        raise ValueError(f"obj must be a GraspObject or a library name, got {obj!r}")
    if task not in obj.tasks:
        raise ValueError(f"unknown task {task!r} for the {obj.name}; it affords: "
                         f"{', '.join(obj.tasks)}")
    steps = [f"object: {obj.name} ({obj.description}); W = V·γ = {obj.weight:.2f} N"]
    attrs = _attributes(obj, task, attributes)
    steps.append("task: " + task + "; attributes: "
                 + (", ".join(f"{k} = {v}" for k, v in attrs.items()) or "none"))
    z = obj.decision.encode(**attrs)
    decision = obj.decision.decide(z)
    steps.append(f"decision: z = {[int(x) if x == int(x) else x for x in z[:3]]}…; "
                 f"{decision.explain()} -> grasp '{decision.grasp}'")

    order = list(obj.decision.grasp_types) + [g for g in obj.grasps
                                              if g not in obj.decision.grasp_types]
    candidates = [decision.grasp] + [g for g in order if g != decision.grasp]
    if _grasp is not None:  # the verify step's alternative (see the end)
        candidates = [_grasp]
    heavy = attrs.get("weight") in ("heavy",)
    chosen = None
    stab = None
    for g in candidates:
        spec = obj.grasps[g]
        part = obj.parts[spec.part]
        action = _action(obj, spec, part, heavy)
        if g != decision.grasp:
            first = _action(obj, obj.grasps[decision.grasp],
                            obj.parts[obj.grasps[decision.grasp].part], heavy)
            if action.kind is not first.kind:
                continue
        check = _stability(obj, spec, part, action)
        if check is not None and not check.stays:
            steps.append(f"stability: {str(action)} on the {part.name}: {check.verdict}; "
                         "refused")
            continue
        if check is not None:
            steps.append(f"stability: {str(action)} on the {part.name}: {check.verdict}")
        chosen, stab = (g, spec, part, action), check
        break
    if chosen is None:
        raise GraspError(f"every {obj.name} grasp for task {task!r} would tip it over: "
                         + "; ".join(steps[-1:]), "stability")
    g, spec, part, action = chosen
    D = part.shape.size
    n_hands = hands_needed(D, hand.hl)
    steps.append(f"hands: D = {D:g} mm {'>' if n_hands == 2 else '<='} HL = {hand.hl:g} mm "
                 f"-> {n_hands} hand{'s' if n_hands == 2 else ''}")
    fingers = tuple(spec.fingers) if spec.fingers else action.fingers
    rule = ""
    if action.kind in (ActionKind.PRECISION_HANDLING, ActionKind.PINCH) and len(spec.action) == 2:
        plural = "s" if action.n > 1 else ""
        rule = f" (ρ = {part.rho:g} mm -> {action.n} finger{plural} and the thumb)"
    steps.append(f"action: {action}{rule}; fingers: {', '.join(fingers)}")

    use_heavy = heavy and spec.heavy_action is not None
    method = METHODS[spec.heavy_method if use_heavy and spec.heavy_method else spec.method]
    # the ways of making this grasp that its options list (a wrap's obliquities), in order:
    # the first is planned; the next only when the checks refuse it (below) or the physics
    # gate drops the object
    variants = method.variants(spec) if method.variants is not None else (("", spec),)
    k = _variant or 0
    label, spec = variants[k]
    if len(variants) > 1:
        steps.append(f"variant: {label} ({k + 1} of the grasp's {len(variants)}: "
                     + ", ".join(v[0] for v in variants)
                     + ("; the physics gate makes the others only if this one drops the "
                        "object in MuJoCo)" if k == 0 else ")"))
    hands = [hand]
    specs = [spec]
    if n_hands == 1 and hand.side == "left" and method.mirrors_site \
            and spec.fingers_along is not None:
        # the file's site is the right hand's (the thesis's virtual human is right-handed): a
        # left hand's wrap is its mirror image in the plane of the palm's normal and the thumb's
        # side, the fingers the other way round the part and the thumb on the same side (toward
        # the part's top). Two hands mirror each other across the plane between them instead
        # (the other hand's site antipodal, below); the hook mirrors its own site.
        specs = [replace(spec, fingers_along=tuple(-np.asarray(spec.fingers_along, float)))]
        steps.append("left hand: the site's fingers_along reversed (the right hand's mirror "
                     "image)")
    if n_hands == 2:
        hands.append(other_hand(hand))
        specs.append(_antipodal(spec, part))
    grasps, checks = [], []
    # two hands oppose each other (Section 5.7: a basketball between the palms), one hand's
    # thumb its fingers: with two, the check is between the hands' contacts (below)
    opposed = action.kind in OPPOSITION and "thumb" in fingers and n_hands == 1
    for h, s in zip(hands, specs):
        try:
            hg, cs, site = find_grasp(
                h, obj, s, part, fingers, method, side=h.side, needs_opposition=opposed,
                site_ok=lambda c: (_stability(obj, c, part, action) is None
                                   or _stability(obj, c, part, action).stays))
        except GraspError as exc:
            exc.reason = exc.reason or "geometry"  # every refusal has a countable reason
            if _variant is None and len(variants) > 1:
                # the file's other ways of making the grasp, in its order, before a refusal
                for k2 in range(1, len(variants)):
                    try:
                        other = plan(hand, obj, task, place_wrist=place_wrist, strict=True,
                                     verify=verify, _grasp=g, _variant=k2, **attributes)
                    except GraspError:
                        continue
                    return replace(other, explanation=other.explanation + (
                        f"\nvariant: the grasp '{g}' made with {label} is refused "
                        f"({exc.reason}: {str(exc).splitlines()[0]}); made with "
                        f"{variants[k2][0]} it passes the checks"))
            if strict:
                raise
            steps.append(f"verdict: the {h.side} hand cannot make the grasp ({exc.reason}): "
                         f"{exc}")
            # the nearest grasp's measured checks (that hand's), so that the verdict shows them
            return Plan(obj.name, task, attrs, g, part.name, str(action), n_hands, fingers,
                        False, None, None, (), "\n".join(steps), (), None, None, stab,
                        checks=tuple(checks) + tuple(getattr(exc, "measured", ()) or ()),
                        feasible=False, reason=exc.reason, grasp_object=obj,
                        hand=hand, variant=label if len(variants) > 1 else "")
        grasps.append(replace(hg, notes=hg.notes + (site,)))
        checks.extend(cs)
    for hg in grasps:  # two hands' identical notes are said once
        steps.extend(n for n in hg.notes if n not in steps)
    if n_hands == 2 and action.kind in OPPOSITION:
        checks.append(hands_opposition(grasps))
        if not checks[-1].ok:
            exc = GraspError(f"the two hands do not oppose each other: {checks[-1]}",
                             "opposition")
            if strict:
                raise exc
            steps.append(f"verdict: the hands cannot make the grasp (opposition): {exc}")
            return Plan(obj.name, task, attrs, g, part.name, str(action), n_hands, fingers,
                        False, None, None, (), "\n".join(steps), (), None, None, stab,
                        checks=tuple(checks), feasible=False, reason="opposition",
                        grasp_object=obj, hand=hand,
                        variant=label if len(variants) > 1 else "")

    world_T_obj = np.eye(4)
    world_T_obj[:3, 3] = obj.initial_position
    com_T_wrist = _translate(grasps[0].world_T_wrist, -obj.center_of_mass)
    ideal = world_T_obj @ grasps[0].world_T_wrist
    correction = None
    reachable = True
    if not place_wrist:
        current = hand.wrist_pose
        moved = current[:3, 3] - ideal[:3, 3]
        turned = math.degrees(math.acos(np.clip((np.trace(current[:3, :3].T @ ideal[:3, :3])
                                                 - 1) / 2, -1, 1)))
        # reachability first: the targets seen from the wrist where it is now
        obj_T_cur = np.linalg.inv(world_T_obj) @ current
        far = []
        # the fingertips where the grasp puts them (the pads' contacts lie one pad radius
        # off the skeleton's fingertips)
        g0 = grasps[0]
        tips = hand.fingertips(g0.q) @ g0.world_T_wrist[:3, :3].T + g0.world_T_wrist[:3, 3]
        for f in dict.fromkeys(c.finger for c in g0.contacts):
            pw = np.linalg.solve(obj_T_cur, np.append(tips[FINGER_NAMES.index(f)], 1.0))[:3]
            ok, dist = _reachable(hand, f, pw)
            if not ok:
                far.append((f, dist))
        if far or turned > 1.0:
            reachable = False
            correction = ideal[:3, 3] - current[:3, 3]
            what = ", ".join(f"{f} {d:.0f} mm" for f, d in far) or "orientation"
            dist = float(np.linalg.norm(correction))
            direction = np.round(correction / max(dist, 1e-9), 3).tolist()
            steps.append(f"reachability: from the current wrist the contacts are out of reach "
                         f"({what}); move the wrist {dist:.0f} mm along {direction} "
                         f"and turn it {turned:.0f}°")
        else:
            steps.append(f"reachability: the wrist is {np.linalg.norm(moved):.1f} mm from the "
                         "grasp pose: within reach")
    else:
        steps.append("reachability: the wrist is placed for the grasp (x_w = A x_c)")

    # eq. 5.10; a method's grasp is in the object's frame (its world_T_wrist is object_T_wrist)
    steps.append(final_position_check(obj, grasps[0].world_T_wrist).verdict)
    world_grasps = tuple(hg.moved(world_T_obj) for hg in grasps)
    if reachable:
        worst = max((c.distance for hg in grasps for c in hg.contacts), default=0.0)
        steps.append(f"grasp: all 25 angles of {n_hands} hand{'s' if n_hands > 1 else ''} "
                     f"within limits; {sum(len(hg.contacts) for hg in grasps)} pad contacts on "
                     f"the surface (worst {worst:.3f} mm off its target)")
        steps.append("checks: " + "; ".join(str(c) for c in checks))
    first = world_grasps[0]
    result = Plan(obj.name, task, attrs, g, part.name, str(action), n_hands, fingers, reachable,
                  first.world_T_wrist if reachable else None, first.q if reachable else None,
                  first.contacts if reachable else (), "\n".join(steps),
                  world_grasps if reachable else (), correction, com_T_wrist, stab,
                  checks=tuple(checks), grasp_object=obj, hand=hand,
                  variant=label if len(variants) > 1 else "")
    if verify and reachable:
        from handsym.grasp import assess

        def alternatives():
            # the object's other grasps of the same kind, for the case the chosen one drops
            for g2 in candidates:
                if g2 == g:
                    continue
                try:
                    yield plan(hand, obj, task, place_wrist=place_wrist, verify=False,
                               _grasp=g2, **attributes)
                except GraspError:
                    continue

        def other_variants():
            # the grasp made the file's other ways (only when the first drops the object)
            for k2, (label2, _) in enumerate(variants):
                if k2 == k:
                    continue
                try:
                    yield label2, plan(hand, obj, task, place_wrist=place_wrist, verify=False,
                                       _grasp=g, _variant=k2, **attributes)
                except GraspError as exc:
                    yield label2, f"refused ({exc.reason}): {str(exc).splitlines()[0]}"

        return assess.prefer_holding(result, alternatives,
                                     variants=other_variants if _variant is None else (),
                                     label=label)
    return result


def gate_again(p: Plan, hand: Hand, obj, task: str, *, place_wrist: bool = True,
               **attributes) -> Plan | None:
    """For a plan ``p`` made with ``verify=False`` whose physics check the caller ran and saw
    drop the object: when ``p``'s grasp lists other ways of making it (``Plan.variant``: a
    wrap's obliquities), the planner's own gated plan, ``plan(..., verify=True)`` (the other
    ways in the file's order, then the object's other grasps), if it holds; else None. What
    ``handsym grasp --simulate``, the population's verdict and the holding table do with a
    drop, so that they agree with ``plan()``. (The gate plans ``p``'s own way again first.)"""
    if not p.variant:
        return None
    gated = plan(hand, obj, task, place_wrist=place_wrist, **attributes)
    return gated if gated.verified else None


def _reachable(hand: Hand, finger, point_wrist) -> tuple[bool, float]:
    """Is ``point_wrist`` (wrist frame, mm) in the finger's workspace? (bool, distance mm)."""
    if hasattr(hand, "reachable"):
        try:
            ok, d = hand.reachable(finger, point_wrist)
            return bool(ok), float(d)
        except (TypeError, ValueError):
            pass
    base = hand.base_transform(finger)[:3, 3]
    gap = float(np.linalg.norm(point_wrist - base)) - synthesis.finger_reach(hand, finger)
    if gap > 0:
        return False, gap
    from handsym.grasp.ik import solve_finger

    sol = solve_finger(hand, finger, point_wrist, tol=0.5)
    return sol.distance < 0.5, sol.distance
