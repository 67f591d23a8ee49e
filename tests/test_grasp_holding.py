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
    # the mug moved (heavy: its oblique power grasp, the thumb round the far side; held at
    # HL 165 and 190): the 643 g mug turns in the largest hand under -x and -y
    # (the hand carrying its own weight, mjscene.HAND_GRAVCOMP: -y 5.7 mm 8.3 deg, -x 4.7 mm
    # 5.0 deg; obliquities of 20-27 deg and the grasp point 5 mm higher hold it at 215 at 20,
    # 22 deg and +5 mm, but each loses HL 165 or 190: docs/holding.md)
    (215.0, "mug", "move"): "turned under -y and -x: 5.7 mm 8.3 deg, 4.7 mm 5.0 deg (5 of 7 "
                            "held)",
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

