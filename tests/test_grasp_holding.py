"""Every shipped object × task × hand size: force closure where the grasp type implies it, and
held in MuJoCo under the task's load and the six hand-frame directions (issue 13).

A plan the planner refuses (GraspError, its own verdict) is skipped; a plan that does not hold
today is an expected failure (strict: if it starts to hold, the list must be updated) with its
measured drift as the reason (benchmarks/holding_table.py, docs/holding.md). Plans are made
once per process, shared with test_grasp (:func:`cached_plan`).
"""

from __future__ import annotations

import numpy as np
import pytest

from handsym.grasp import GraspError, load_library
from handsym.grasp.physics import simulate

LIBRARY = load_library()


def _grasp(obj, task):
    o = LIBRARY[obj]
    return o.decision.decide(o.decision.encode(task=task)).grasp


CASES = [(o, t) for o, obj in LIBRARY.items() for t in obj.tasks]
#: a touch holds nothing (one finger on an object resting on its support): not simulated
HELD_CASES = [(o, t) for o, t in CASES if LIBRARY[o].grasps[_grasp(o, t)].action != "TO"]
SIZES = [(190.0, 90.0), (165.0, 75.0), (215.0, 100.0)]
#: hook and touch grasps resist a load in one direction only; a two-digit lateral pinch with
#: point contacts cannot resist a twist about the line through its contacts (MLS §5.2)
NOT_CLOSED = {"TO", "PL", "PI"}
#: force closure (with statics that hold the load, or a "too heavy" verdict) implied but not
#: reached by today's plans, with the measured reason (docs/holding.md)
OPEN_TODAY: dict = {}
#: what does not hold today, with its measured worst drift (benchmarks/holding_table.py)
NOT_HELD = {
    # the bottle, the mesh mug and the mug moved: held since the wrap is Napier's oblique power
    # grip with the thumb round the far side (oblique_deg; branch wrap, docs/holding.md)
    # planned since issue 12's planner (branch reach: the curled spread, the hook with the
    # fingers that fit, the wrap clear of the table)
    # the basketball: held at HL 190 and 215 since each thumb presses beside its fingers
    # (thumb_across_deg, the palms 160 mm from the ball's centre: docs/holding.md); before,
    # the two hands' fingertips only, out across the fingers (-x: 102 and 111 mm)
    # measured with NoSlip (docs/holding.md, "Why the rest do not close or hold"); the hook's
    # pad contacts cannot close on the torus handle (branch mughold): a hold needs a contact on
    # the mug's body below the handle or under its lower arc, which no pad reaches
    (190.0, "mug", "drink"): "dropped under the task's load: 82 mm, 100 deg (one finger "
                             "through the handle)",
    # the mug moved at HL 215: held since the planner's gate makes it at the file's second
    # obliquity when the first drops it (GATED)
    # planned since reach's second pass (the fingers curled onto the ball, the thumb's
    # fingertip pulp by IK; the mug's thumb the same way; the hook with fewer fingers through
    # the handle when those that fit cannot pass): not held yet
    # (the 215 ball held once spread recentred its palm; the 190 ball turned 5.8 deg under +z
    # by MuJoCo's soft-contact creep, held since NoSlip: mjscene.NOSLIP_ITERATIONS)
    (165.0, "mug", "drink"): "dropped under the task's load: 57 mm, 56 deg (one finger "
                             "through the handle, as at HL 190)",
    # planned since branch hook (refused before: the thumb cannot reach the handle's top, it
    # goes on the rim); the statics cannot balance the weight with the two contacts
    (215.0, "mug", "drink"): "dropped under the task's load: 96 mm, 119 deg (the index's "
                             "middle phalanx through the handle, the thumb on the rim)",
    # the key's lateral pinch: held at HL 190 and 215 since the hand carries its own weight
    # (mjscene.HAND_GRAVCOMP: the thumb's 71 g no longer sag onto the 16 g key while the
    # fingers close) and the pinch's contacts are where the digits' axes cross
}

#: what the planner's physics gate makes another way because the first way drops the object:
#: the way that holds (``Plan.variant``) and the first's measured drift. Strict: the first must
#: still drop and the named way hold (benchmarks/holding_table.py, docs/holding.md)
GATED = {
    # the mug moved (heavy: its oblique power grasp, the thumb round the far side) at 30° turns
    # in the largest hand under -y and -x (the hand carrying its own weight,
    # mjscene.HAND_GRAVCOMP); 20° holds it (-y 2.7 mm 2.2 deg) but loses HL 165 (no closure,
    # -x 10 mm 15 deg), so mug.toml lists 30, 20 and the gate picks (docs/holding.md)
    (215.0, "mug", "move"): ("oblique_deg = 20°", "30°: turned under -y and -x, 5.7 mm 8.3 "
                             "deg, 4.7 mm 5.0 deg (5 of 7 held)"),
}


def cached_plan(planned, hl, hb, obj, task):
    """The shared plan (tests/conftest.py ``planned``: made once per process, with
    test_grasp's); a refusal, the planner's verdict, leaves no grasp to judge: skipped."""
    _, p = planned(obj, task, hl, hb)
    if isinstance(p, GraspError):
        pytest.skip(f"the planner refuses: {str(p).splitlines()[0][:120]}")
    if not p.feasible:
        pytest.skip(f"the planner refuses: {p.explanation.splitlines()[-1][:120]}")
    return p


def implies_closure(p) -> bool:
    return p.action[:2] not in NOT_CLOSED and p.grasp_object.grasps[p.grasp].method != "hook"


def _closure_cases():
    for hl, hb in SIZES:
        for o, t in CASES:
            marks = [pytest.mark.slow]  # planning every object takes minutes
            if (hl, o, t) in OPEN_TODAY:
                marks.append(pytest.mark.xfail(strict=True, reason=OPEN_TODAY[hl, o, t]))
            yield pytest.param(hl, hb, o, t, marks=marks, id=f"{hl:g}-{o}-{t}")


@pytest.mark.parametrize("hl, hb, obj, task", list(_closure_cases()))
def test_force_closure_where_the_grasp_type_implies_it(planned, hl, hb, obj, task):
    p = cached_plan(planned, hl, hb, obj, task)
    q = p.quality
    if implies_closure(p):
        assert q.force_closure and q.epsilon > 0, q
        assert p.statics.feasible or "too heavy" in p.statics.verdict, p.statics.verdict
    elif p.action[:2] in ("TO", "PI"):  # one or two point contacts can never close
        assert not q.force_closure


@pytest.mark.plan("joystick", "pull")
def test_contact_normals_point_into_the_object(planned):
    from handsym.grasp.assess import contact_set

    p = cached_plan(planned, 190.0, 90.0, "joystick", "pull")
    cs = contact_set(p)
    obj = p.grasp_object
    local = cs.points - obj.initial_position
    inside = obj.signed_distance(local + 0.5 * cs.normals)
    outside = obj.signed_distance(local - 0.5 * cs.normals)
    assert (inside < 0).all() and (outside > 0).all()
    assert np.allclose(np.linalg.norm(cs.normals, axis=1), 1.0)
    # a power grasp's palm touches: its contacts are in the set, on the surface
    palm = [i for i, f in enumerate(cs.fingers) if f == "palm"]
    assert palm and np.abs(obj.signed_distance(local[palm])).max() < 1e-3


@pytest.mark.plan("joystick", "pull")
def test_removing_a_finger_weakens_or_opens_a_plan(planned):
    from handsym.grasp.assess import contact_set
    from handsym.grasp.quality import grasp_quality

    p = cached_plan(planned, 190.0, 90.0, "joystick", "pull")
    cs = contact_set(p)
    full = grasp_quality(cs.points, cs.normals, mu=0.5, center=cs.center)
    assert full.force_closure
    for finger in dict.fromkeys(cs.fingers):
        keep = [i for i, f in enumerate(cs.fingers) if f != finger]
        less = grasp_quality(cs.points[keep], cs.normals[keep], mu=0.5, center=cs.center,
                             torque_radius=full.torque_radius)
        assert not less.force_closure or less.epsilon <= full.epsilon + 1e-12, finger
    # the thumb and the palm oppose the fingers: without both, the stick falls out of the hand
    keep = [i for i, f in enumerate(cs.fingers) if f not in ("thumb", "palm")]
    assert not grasp_quality(cs.points[keep], cs.normals[keep], mu=0.5,
                             center=cs.center).force_closure


@pytest.mark.plan("door_handle", "pull")
def test_the_door_handle_hook_holds_its_pull(planned):
    # fast tier: the task's own load, which decides a pull (0.3 s of CPU)
    r = simulate(cached_plan(planned, 190.0, 90.0, "door_handle", "pull"), directions=("task",))
    assert r.held and r.runs[0].drift_mm < 2.0, str(r)


def _held_cases(sizes):
    for hl, hb in sizes:
        for o, t in HELD_CASES:
            marks = [pytest.mark.slow]
            if (hl, o, t) in NOT_HELD:
                marks.append(pytest.mark.xfail(strict=True, reason=NOT_HELD[hl, o, t]))
            yield pytest.param(hl, hb, o, t, marks=marks, id=f"{hl:g}-{o}-{t}")


@pytest.mark.parametrize("hl, hb, obj, task", list(_held_cases(SIZES)))
def test_plans_hold_in_mujoco(planned, hl, hb, obj, task):
    if (hl, obj, task) in GATED:  # the planner's own answer, its physics gate's pick
        from handsym import Hand
        from handsym.grasp import plan

        way, first = GATED[hl, obj, task]
        p = plan(Hand(hl, hb), obj, task)
        assert p.verified and p.variant == way == p.to_dict()["variant"], p.explanation
        # made so because the first way dropped the object (measured: ``first``)
        assert p.explanation.splitlines()[-1].startswith(f"variant: the grasp '{p.grasp}' made "
                                                         "with "), (first, p.explanation)
        return
    r = simulate(cached_plan(planned, hl, hb, obj, task), verdict_only=True)
    assert r.held, str(r)


@pytest.mark.plan("joystick", "pull")
def test_the_planner_prefers_a_grasp_that_holds(planned):
    from dataclasses import replace
    from types import MappingProxyType

    from handsym import Hand
    from handsym.grasp import plan
    from handsym.grasp.assess import prefer_holding

    # the bottle's wrap square to the palm (oblique_deg 0: the thumb beside the palm, the
    # wrap's far side open), which MuJoCo squeezes out of the hand (112 mm under -y)
    bottle = LIBRARY["bottle"]
    spec = bottle.grasps["move"]
    square = replace(spec, options=MappingProxyType({**spec.options, "oblique_deg": 0.0}))
    drops = plan(Hand(), replace(bottle, grasps=MappingProxyType({**bottle.grasps,
                                                                  "move": square})),
                 "move", verify=False)
    holds = cached_plan(planned, 190.0, 90.0, "joystick", "pull")
    chosen = prefer_holding(drops, lambda: [drops, holds])
    assert chosen.verified and chosen.object == "joystick"
    assert "'move' drops the object" in chosen.explanation.splitlines()[-1]
    kept = prefer_holding(drops, [drops])  # nothing better: the plan with its verdict
    assert kept.verified is False and kept.object == "bottle"
    assert kept.explanation.splitlines()[-1].startswith("ranking: no alternative grasp holds")
    assert prefer_holding(holds, lambda: pytest.fail("alternatives made for a plan that holds"))



def test_the_gate_makes_the_files_other_obliquities_only_when_the_first_drops(monkeypatch):
    """The mug's move (oblique_deg = [30, 20]) with a stand-in physics check (no MuJoCo: the
    verdict the test sets per obliquity): held at 30°, the 20° wrap is never made; dropped at
    30°, it is made next and returned, its explanation naming both (the real check at HL 215:
    test_plans_hold_in_mujoco, GATED)."""
    from types import SimpleNamespace

    from handsym import Hand
    from handsym.grasp import assess, plan, planner

    made, gated, grasps = [], [], {}
    find = planner.find_grasp

    def spy(hand, obj, spec, *args, **kwargs):
        # each wrap made once (the same hand, mug and angle give the same grasp each time)
        made.append(spec.options["oblique_deg"])
        if made[-1] not in grasps:
            grasps[made[-1]] = find(hand, obj, spec, *args, **kwargs)
        return grasps[made[-1]]

    def gate(drops):
        def check(p, **options):
            gated.append(p.variant)
            run = SimpleNamespace(held=p.variant not in drops, drift_mm=0.0 if p.variant not in
                                  drops else 9.0, drift_deg=1.0, name="-y")
            return SimpleNamespace(held=run.held, runs=(run,), worst=run), ""
        return check

    monkeypatch.setattr(planner, "find_grasp", spy)
    hand = Hand(190.0, 90.0)
    monkeypatch.setattr(assess, "gate", gate(drops=()))
    p = plan(hand, "mug", "move")
    assert (made, gated, p.variant, p.verified) == ([30.0], ["oblique_deg = 30°"],
                                                   "oblique_deg = 30°", True)
    made.clear(), gated.clear()
    monkeypatch.setattr(assess, "gate", gate(drops=("oblique_deg = 30°",)))
    p = plan(hand, "mug", "move")
    assert (made, gated, p.variant, p.verified) == ([30.0, 20.0], ["oblique_deg = 30°",
                                                    "oblique_deg = 20°"], "oblique_deg = 20°",
                                                   True)
    assert "variant: oblique_deg = 20° (2 of the grasp's 2" in p.explanation
    assert p.explanation.splitlines()[-1] == (
        "variant: the grasp 'side' made with oblique_deg = 30° drops the object in MuJoCo "
        "(under '-y': 9.0 mm, 1.0°); made with oblique_deg = 20° it holds")
    # every way drops: the first plan with its verdict and what was tried (a way that could
    # not be made is said so)
    made.clear()
    monkeypatch.setattr(assess, "gate", gate(drops=("oblique_deg = 30°", "oblique_deg = 20°")))
    kept = plan(hand, "mug", "move")
    assert (made, kept.variant, kept.verified) == ([30.0, 20.0], "oblique_deg = 30°", False)
    assert kept.explanation.splitlines()[-1] == (
        "variant: no other way of making 'side' holds either: oblique_deg = 20°: dropped")
    again = assess.prefer_holding(kept, variants=[("oblique_deg = 25°", "refused (reach): x")])
    assert again.explanation.splitlines()[-1] == (
        "variant: no other way of making 'side' holds either: oblique_deg = 25°: refused "
        "(reach): x")


def test_a_refused_first_obliquity_makes_the_next(monkeypatch):
    """The mug's move (oblique_deg = [30, 20]) with the 30° wrap refused by its checks (a
    stand-in refusal): the 20° wrap is made and returned, its explanation naming the refusal;
    both refused, the plan is refused as the first was (strict) or says so (not strict)."""
    from handsym import Hand
    from handsym.grasp import plan, planner

    made = []
    find = planner.find_grasp

    def refusing(angles):
        def spy(hand, obj, spec, *args, **kwargs):
            made.append(spec.options["oblique_deg"])
            if made[-1] in angles:
                raise GraspError("the index goes through the table by 3.0 mm", "support")
            return find(hand, obj, spec, *args, **kwargs)
        return spy

    hand = Hand(190.0, 90.0)
    monkeypatch.setattr(planner, "find_grasp", refusing({30.0}))
    p = plan(hand, "mug", "move", verify=False)
    assert (made, p.variant, p.reachable) == ([30.0, 20.0], "oblique_deg = 20°", True)
    assert all(c.ok for c in p.checks)
    assert p.explanation.splitlines()[-1] == (
        "variant: the grasp 'side' made with oblique_deg = 30° is refused (support: the index "
        "goes through the table by 3.0 mm); made with oblique_deg = 20° it passes the checks")
    made.clear()
    monkeypatch.setattr(planner, "find_grasp", refusing({30.0, 20.0}))
    with pytest.raises(GraspError, match="through the table"):
        plan(hand, "mug", "move", verify=False)
    assert made == [30.0, 20.0]
    refused = plan(hand, "mug", "move", verify=False, strict=False)
    assert (refused.feasible, refused.reason, refused.variant) == (False, "support",
                                                                   "oblique_deg = 30°")
