"""Grasp plans (thesis Chapters 5-6, issue 12): every shipped object x task x hand size, the
body checks and refusals, two hands, mirrored hands, the planner's finger IK."""

from __future__ import annotations

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

from handsym import Hand
from handsym.grasp import (
    GraspError,
    library_names,
    load_object,
    plan,
)
from handsym.grasp.decision import ATTRIBUTES
from handsym.grasp.objects import parse_object
from handsym.model import FINGER_NAMES, FINGERS

HAND = Hand()
# the MuJoCo check of issue 13 (plan's verify=True) is tested in its own module; these tests
# are about the synthesis and the body checks
plan = functools.partial(plan, verify=False)


def table_q1_hand(hand=HAND):
    """A user-built hand with the thumb's CMC ab/ad range as Table 4.1 prints it, 0..60 deg
    (the model reads it as -60..0 deg, docs/model.md): its thumb cannot oppose the fingers."""
    lim = np.array(hand.joint_limits)
    lim[0] = [-lim[0, 1], -lim[0, 0]]
    lim.setflags(write=False)
    return Hand.from_model(dataclasses.replace(hand.model, joint_limits=lim))



# ---------------------------------------------------------------------------------------------
# Synthesis and the plan
# ---------------------------------------------------------------------------------------------

def _axis_clearance(obj, P0, P1, r, n=60):
    """Independent: the object's signed distance along a capsule's axis less its radius."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return float(obj.signed_distance(P0 + s * (P1 - P0)).min() - r)


def _check_plan_geometry(p, obj, hand):
    """Independent checks of a reachable plan: angles in limits, every check passed, contacts
    on the surface and on the pads (the capsule's axis one radius less the compression from
    them, on the segment's palmar side), no capsule inside the object beyond its pad."""
    from handsym.body import body_model

    assert p.reachable and p.feasible and p.q.shape == (25,)
    assert p.checks and all(c.ok for c in p.checks), [str(c) for c in p.checks if not c.ok]
    assert {"penetration", "finger-finger", "finger-palm", "contacts", "joint limits"} <= \
        {c.name for c in p.checks}
    radii = body_model(hand.model).radii
    for hg in p.hand_grasps:
        lim = hand.joint_limits
        assert np.all(hg.q >= lim[:, 0] - 1e-9) and np.all(hg.q <= lim[:, 1] + 1e-9)
        h = hand if hg.side == hand.side else Hand.from_model(
            dataclasses.replace(hand.model, side=hg.side))
        h = h.with_wrist_pose(hg.world_T_wrist)
        caps = {c.name: c for c in h.body(hg.q, frame="world").capsules}
        assert hg.contacts
        tol = 0.3
        for c in hg.contacts:
            local = c.achieved - obj.initial_position
            assert abs(float(obj.signed_distance(local))) < 0.5, (c.finger, c.segment)
            assert c.distance < 0.5 and 0.0 <= c.depth <= 2.0 + 1e-9
            # the pad: the segment's axis (FK) lies its radius less the compression away
            cap = caps[f"{c.finger}_{c.segment}"]
            s = np.linspace(0, 1, 2001)[:, None]
            axis = cap.p0 + s * (cap.p1 - cap.p0)
            d = np.linalg.norm(axis - c.achieved, axis=1).min()
            assert abs(d - (radii[c.finger][c.segment] - c.depth)) < tol, (c.finger, d)
            assert c.face_deg <= 75.0
            if c.face == "palmar" and (c.finger, c.segment) != ("thumb", "distal"):
                # independent: the point of the capsule that touches lies on its palmar side
                # (from the axis point nearest it, within 75° of the body's palmar normal;
                # the thumb's pulp has two normals, the planner's rule)
                out = c.achieved - axis[np.argmin(np.linalg.norm(axis - c.achieved, axis=1))]
                cos = out @ cap.palmar / np.linalg.norm(out)
                assert math.degrees(math.acos(np.clip(cos, -1, 1))) <= 77.0, (c.finger, c.segment)
        for name, cap in caps.items():
            seg = name.split("_", 1)[1]
            allowed = 2.0 if seg == "distal" else 0.5
            P0, P1 = cap.p0 - obj.initial_position, cap.p1 - obj.initial_position
            assert _axis_clearance(obj, P0, P1, cap.r0) > -allowed - 0.05, name


SIZES = ((165.0, 75.0), (190.0, 90.0), (215.0, 100.0))
#: (object, task) that plan with every check passed, per hand size (HL, HB); the others are
#: refused with a countable reason and their nearest grasp's measured checks (docs/grasping.md,
#: "What the body checks changed"; benchmarks/grasp_table.py prints the values)
_EVERY = {(n, t) for n in library_names() for t in load_object(n).tasks}
REFUSED = {
    (165.0, 75.0): set(),
    (190.0, 90.0): set(),
    # the mug's drink plans since branch hook: only the index's middle phalanx fits the handle,
    # the thumb cannot reach the handle's top from there and goes on the rim (docs/grasping.md)
    (215.0, 100.0): set(),
}
PLANS = _EVERY - REFUSED[(190.0, 90.0)]
#: the cases that plan in a few seconds (the fast tier); the rest are marked slow
_QUICK = {("ball", "touch"), ("bottle", "move"), ("bottle", "touch"), ("door_handle", "pull"),
          ("joystick", "pull"), ("joystick", "push"), ("mug", "move")}
CASES = [pytest.param(n, t, marks=() if (n, t) in _QUICK else (pytest.mark.slow,))
         for n, t in sorted(_EVERY)]


@pytest.mark.parametrize("obj,task", CASES)
def test_every_library_grasp(planned, obj, task):
    """HL 190, HB 90: every case in PLANS plans and passes every check (geometry re-measured
    here); the others are refusals with a countable reason and measured checks. (The plans,
    ``strict=False``, are shared with test_grasp_holding: tests/conftest.py ``planned``.)"""
    from handsym.grasp.checks import REASONS

    hand, p = planned(obj, task)
    if (obj, task) not in PLANS:
        assert not p.feasible and p.reason in REASONS and "verdict:" in p.explanation
        return
    assert p.feasible, p.explanation.splitlines()[-1]
    assert p.action and p.fingers and p.explanation.count("\n") >= 5
    assert "checks: " in p.explanation
    _check_plan_geometry(p, load_object(obj), hand)


@pytest.mark.slow
@pytest.mark.parametrize("hl,hb,obj,task", [(hl, hb, n, t) for hl, hb in SIZES
                                            if (hl, hb) != (190.0, 90.0) for n, t in
                                            sorted(_EVERY)])
def test_hand_sizes_give_plans_or_countable_verdicts(planned, hl, hb, obj, task):
    """Every library case for the small and the large hand: a plan that passes every check
    (the geometry re-measured), or a verdict (``feasible=False``) whose reason is one of the
    codes a study can count; which is which is stated in REFUSED."""
    from handsym.grasp.checks import REASONS

    hand, p = planned(obj, task, hl, hb)
    assert p.feasible == ((obj, task) not in REFUSED[(hl, hb)]), \
        p.explanation.splitlines()[-1]
    if p.feasible:
        _check_plan_geometry(p, load_object(obj), hand)
    else:
        assert p.reason in REASONS and p.q is None and "verdict:" in p.explanation


@pytest.mark.slow
def test_a_refusal_shows_its_measured_checks():
    """A refused plan lists its nearest grasp's checks with their values, the failing ones
    among them (the ball's hold by a thumb that cannot oppose: every library case plans at
    the three test sizes; 5 s of CPU)."""
    p = plan(table_q1_hand(), "ball", "hold", strict=False)
    assert not p.feasible and p.reason == "opposition"
    names = {c.name for c in p.checks}
    assert {"penetration", "finger-finger", "contacts", "joint limits"} <= names
    assert any(not c.ok for c in p.checks) and all(
        c.value is None or math.isfinite(c.value) for c in p.checks)
    assert p.to_dict()["checks"] and p.to_dict()["feasible"] is False


@pytest.mark.slow
@pytest.mark.plan("basketball", "hold")
def test_two_hands_oppose_each_other(planned):
    """The basketball between two hands: per hand no thumb opposition is asked; the hands'
    mean contact normals are at least 60° apart (measured here from the contacts)."""
    _, p = planned("basketball", "hold")
    assert p.feasible and p.hands == 2
    both = [c for c in p.checks if c.name == "opposition"]
    assert len(both) == 1 and both[0].side == "both" and both[0].ok
    a, b = (np.mean([c.normal for c in hg.contacts], axis=0) for hg in p.hand_grasps)
    ang = math.degrees(math.acos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))
    assert ang == pytest.approx(both[0].value, abs=1e-6) and ang >= 60.0


@pytest.mark.slow
@pytest.mark.plan("mug", "drink")
def test_mug_handle_takes_the_fingers_that_fit(planned):
    """HL 190: the mug's hook passes the fingers that fit its 44 × 22 mm opening and curls the
    others outside it; every finger through it crosses the opening (independent test)."""
    from handsym.grasp.methods.hook import _in_opening
    from handsym.grasp.synthesis.geometry import chains, phalanges, sample_chain

    hand, p = planned("mug", "drink")
    assert p.feasible and p.part == "handle"
    obj = load_object("mug")
    shape = obj.parts["handle"].shape
    hg = p.hand_grasps[0]
    W = np.eye(4)
    W[:3, 3] = -obj.initial_position
    P = chains(hand, hg.q, (W @ hg.world_T_wrist))
    through = [f for f in ("index", "middle", "ring") if _in_opening(
        shape, sample_chain(phalanges(P[f], f, ("proximal", "middle")))).any()]
    assert through and through == ["index", "middle", "ring"][:len(through)]
    if len(through) < 3:
        assert "fit the opening" in p.explanation


def test_a_failed_check_is_an_error_or_a_verdict_never_a_success():
    """A plan whose grasp fails a check is a GraspError with a reason, or with strict=False
    a plan that says it is not feasible and why."""
    from handsym.grasp.checks import REASONS

    hand = table_q1_hand()  # a quick refusal: its thumb cannot oppose
    with pytest.raises(GraspError) as info:
        plan(hand, "key", "turn")
    assert info.value.reason in REASONS
    p = plan(hand, "key", "turn", strict=False)
    assert not p.feasible and p.reason == info.value.reason and p.q is None
    assert p.to_dict()["feasible"] is False and p.to_dict()["reason"] == p.reason


def test_a_thumb_that_cannot_oppose_is_refused_clearly():
    hand = table_q1_hand()
    Q = hand.random_postures(3000, rng=0)
    T = hand.fingertips(Q)
    gap = np.linalg.norm(T[:, None, 0] - T[None, ::3, 1], axis=2).min()
    assert gap > 30.0  # independent: this thumb's fingertip stays far from the index's
    for name, task in (("ball", "hold"), ("key", "turn")):
        with pytest.raises(GraspError, match="cannot oppose the fingers") as info:
            plan(hand, name, task)
        assert "joint limits" in str(info.value) and info.value.reason == "opposition"


def _wrap_grasp():
    """The bottle's power grasp (object frame) and its checks."""
    from handsym.grasp.checks import check_grasp_body

    obj = load_object("bottle")
    p = plan(HAND, obj, "move", verify=False)
    W = np.eye(4)
    W[:3, 3] = -obj.initial_position
    hg = p.hand_grasps[0].moved(W)
    return obj, hg, check_grasp_body(obj, HAND, hg, needs_opposition=True)


def test_crossed_fingers_are_detected():
    """The index and middle finger turned toward each other to their ab/ad limits, straight:
    their skeletons cross (independent FK) and the checks fail."""
    from handsym.grasp.checks import check_grasp_body

    obj, hg, checks = _wrap_grasp()
    assert all(c.ok for c in checks)
    q = np.array(hg.q)
    lim = HAND.joint_limits
    ji, jm = (FINGER_NAMES.index("index"), FINGER_NAMES.index("middle"))
    i_abd = FINGERS["index"].joint_indices[0]
    m_abd = FINGERS["middle"].joint_indices[0]
    q[i_abd], q[m_abd] = lim[i_abd, 0], lim[m_abd, 1]
    for f in ("index", "middle"):  # straight, so that they cross rather than curl
        for j in FINGERS[f].joint_indices[1:]:
            q[j] = 0.0
    P = HAND.joint_positions(q)
    s = np.linspace(0, 1, 200)[:, None]
    seg = lambda A: np.concatenate([A[k] + s * (A[k + 1] - A[k]) for k in range(len(A) - 1)])  # noqa: E731
    gap = np.linalg.norm(seg(P["index"])[:, None] - seg(P["middle"])[None], axis=2).min()
    assert gap < 1.0, gap  # independent: the skeletons meet (the fingers ~19 mm thick)
    crossed = dataclasses.replace(hg, q=q)
    bad = {c.name for c in check_grasp_body(obj, HAND, crossed) if not c.ok}
    assert bad & {"finger-finger", "finger order"}, bad
    assert (ji, jm) == (1, 2)


def test_a_thumb_alongside_the_fingers_is_detected():
    """Contacts whose thumb normal lies along the fingers' (a thumb laid along a glass
    beside them): the opposition check fails with the angle computed here."""
    from handsym.grasp.checks import OPPOSITION_DEG, check_grasp_body

    obj, hg, checks = _wrap_grasp()
    opp = [c for c in checks if c.name == "opposition"][0]
    fingers = [c for c in hg.contacts if c.finger != "thumb"]
    mean = np.mean([c.normal for c in fingers], axis=0)
    thumb = [dataclasses.replace(c, normal=mean / np.linalg.norm(mean)) for c in hg.contacts
             if c.finger == "thumb"]
    beside = dataclasses.replace(hg, contacts=tuple(thumb + fingers))
    got = [c for c in check_grasp_body(obj, HAND, beside, needs_opposition=True)
           if c.name == "opposition"][0]
    assert not got.ok and got.value == pytest.approx(0.0, abs=1e-6)
    # the plan's own thumb: the angle between its normal and the fingers' mean, by hand
    tn = np.mean([c.normal for c in hg.contacts if c.finger == "thumb"], axis=0)
    ang = math.degrees(math.acos(tn @ mean / np.linalg.norm(tn) / np.linalg.norm(mean)))
    assert opp.ok and opp.value == pytest.approx(ang, abs=1e-6) and ang >= OPPOSITION_DEG


def test_a_contact_normal_at_an_edge_is_the_direction_that_presses():
    """A capsule on the key's bow (a box): over its face the contact normal is the face's
    normal; over its edge it is the direction from the edge to the capsule's axis (the pair's
    witness direction), not the normal of either face, so a pad resting on an edge (a flute's
    lip on the screwdriver) is judged by the side of the capsule that touches it."""
    from handsym.grasp.synthesis.body import contact_normal, object_normal

    key = load_object("key")
    face = np.array([1.25, -11.0, 0.0])  # the bow: x in [-1.25, 1.25], z in [-12, 12]
    axis = face + [8.0, 0.0, 0.0]
    n = contact_normal(key, face, axis, float(key.signed_distance(axis)))
    assert np.allclose(n, [1.0, 0.0, 0.0], atol=1e-6)
    assert np.allclose(n, object_normal(key, face), atol=1e-3)
    edge = np.array([1.25, -11.0, 12.0])
    diag = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    axis = edge + 8.0 * diag
    n = contact_normal(key, edge, axis, float(key.signed_distance(axis)))
    assert np.allclose(n, diag, atol=1e-9)
    assert float(key.signed_distance(axis)) == pytest.approx(8.0, abs=1e-6)  # the edge nearest
    # the axis inside the object (a capsule sunk past its radius): the surface's own normal
    inside = face - [0.5, 0.0, 0.0]
    assert np.allclose(contact_normal(key, face, inside, float(key.signed_distance(inside))),
                       object_normal(key, face))


@pytest.mark.parametrize("name", ["mug", "screwdriver", "bottle"])
def test_the_planners_sites_are_each_tried_once(name):
    """The sites the planner tries when the file's fails: no two the same (u, v) and fingers'
    direction, none the file's own (its (u, v) given to fewer digits than the grid's)."""
    from handsym.grasp.checks import support_plane
    from handsym.grasp.sites import candidate_specs

    obj = load_object(name)
    for spec in obj.grasps.values():
        (u0, u1), (v0, v1) = obj.parts[spec.part].shape.domain
        span = np.array([u1 - u0, v1 - v0])
        seen = [(np.array(spec.at), np.array(spec.fingers_along))]
        for c in candidate_specs(spec, obj.parts[spec.part], support_plane(obj)):
            a, t = np.array(c.at), np.array(c.fingers_along)
            assert not any(np.all(np.abs(a - b) < 1e-6 * span)
                           and t @ d / np.linalg.norm(d) > 0.9998 for b, d in seen), (spec.name,
                                                                                      c.at)
            seen.append((a, t))


def test_nothing_through_the_table():
    """The same grasp lowered 60 mm: the support check measures the drop (the lowest body
    point computed here by FK) and fails."""
    from handsym.grasp.checks import check_grasp_body

    obj, hg, _ = _wrap_grasp()
    table = (np.zeros(3), np.array([0.0, 0.0, 1.0]))
    ok = [c for c in check_grasp_body(obj, HAND, hg, support=table) if c.name == "support"][0]
    caps = HAND.with_wrist_pose(hg.world_T_wrist).body(hg.q, frame="world").capsules
    low = min(min(c.p0[2], c.p1[2]) - c.r0 for c in caps)
    assert ok.ok and ok.value == pytest.approx(low, abs=0.5)
    T = np.array(hg.world_T_wrist)
    T[2, 3] -= 60.0
    low = dataclasses.replace(hg, world_T_wrist=T)
    bad = [c for c in check_grasp_body(obj, HAND, low, support=table) if c.name == "support"][0]
    assert not bad.ok and bad.value == pytest.approx(ok.value - 60.0, abs=0.5)


GEOMETRY_ONLY = """
name = "can"
description = "a drinks can: geometry and tasks only"
density = 0.3
tasks = ["lift"]
[[part]]
name = "body"
shape = "cylinder"
radius = 33.0
height = 115.0
center = [0.0, 0.0, 57.5]
"""


PEN = """
name = "pen"
description = "a ballpoint pen lying on the table: geometry and tasks only"
density = 1.2
tasks = ["pick"]
[[part]]
name = "barrel"
shape = "cylinder"
radius = 5.0
height = 140.0
center = [0.0, 0.0, 5.0]
axis = [1.0, 0.0, 0.0]
"""


@pytest.mark.slow
@pytest.mark.parametrize("hl, hb", [(190.0, 90.0), (215.0, 100.0)])
def test_a_pen_lying_on_the_table_is_picked_up_from_above(hl, hb):
    """Issue 12's pen: no part of the hand below the table (its lowest point by FK of the
    body's capsules here), the thumb and the index on either side of the pen, every check
    passed; at HL 190 it holds in MuJoCo (the contacts 20° above the axis: the line between
    them inside the friction cones)."""
    from handsym.grasp.physics import simulate

    pen = parse_object(PEN, "pen.toml")
    assert pen.grasps["auto"].method == "pinch"
    hand = Hand(hl, hb)
    p = plan(hand, pen, "pick", verify=False)
    assert p.action == "PI1" and all(c.ok for c in p.checks), p.checks
    caps = hand.with_wrist_pose(p.wrist_pose).body(p.q, frame="world").capsules
    assert min(min(c.p0[2] - c.r0, c.p1[2] - c.r1) for c in caps) >= -0.5  # the table: z = 0
    sides = {c.finger: np.sign(c.target[1]) for c in p.contacts}
    assert sides == {"thumb": -1.0, "index": 1.0}
    if hl == 190.0:
        assert simulate(p, verdict_only=True).held


@pytest.mark.slow
def test_an_object_with_geometry_and_tasks_only_plans():
    can = parse_object(GEOMETRY_ONLY, "can.toml")
    spec = can.grasps["auto"]
    assert spec.at is None and spec.fingers_along is None and spec.method == "wrap"
    p = plan(HAND, can, "lift", verify=False)
    assert p.action == "PG" and "found by the planner" in p.explanation
    # no site in the file: the notes do not speak of "the file's site" failing
    site = next(line for line in p.explanation.splitlines() if line.startswith("site: "))
    assert site.startswith("site: the file gives none; found by the planner: at = "), site
    _check_plan_geometry(p, can, HAND)


def test_a_geometry_only_cylinder_is_wrapped_obliquely():
    # the thumb round the far side (a square wrap's meets the near side: a glass dropped in 5
    # of 7 MuJoCo runs); a box's wrap stays square
    spec = parse_object(GEOMETRY_ONLY, "can.toml").grasps["auto"]
    assert (spec.method, dict(spec.options)) == ("wrap", {"oblique_deg": 30.0})
    box = GEOMETRY_ONLY.replace('shape = "cylinder"\nradius = 33.0\nheight = 115.0',
                                'shape = "box"\nextent = [60.0, 40.0, 115.0]')
    spec = parse_object(box, "box.toml").grasps["auto"]
    assert (spec.method, dict(spec.options)) == ("wrap", {})


def test_a_refusal_says_whose_site_failed(monkeypatch):
    """Every site fails: the reason is the file's own site's when it gives one ("and 4 other
    sites ... fail too"), else the first of the planner's sites' (it said "4 other" of 4)."""
    from handsym.grasp import sites
    from handsym.grasp.methods import METHODS

    calls = []

    def fails(hand, obj, spec, *args):
        calls.append(spec.at)
        exc = GraspError(f"site {len(calls)} fails", "contacts")
        exc.checks = ()  # a grasp made that fails its checks: other sites may repair it
        raise exc

    monkeypatch.setattr(sites, "_attempt", fails)
    can = parse_object(GEOMETRY_ONLY, "can.toml")
    spec = can.grasps["auto"]
    with pytest.raises(GraspError) as e:
        sites.find_grasp(HAND, can, spec, can.parts["body"], (), METHODS["wrap"])
    assert str(e.value) == (f"site 1 fails (at the first of {len(calls)} sites the planner "
                            "tried (the file gives none); the others fail too)")
    assert e.value.reason == "contacts" and len(calls) == sites.MAX_SITES
    calls.clear()
    own = dataclasses.replace(spec, at=(0.0, 1.0), fingers_along=(0.0, 0.0, 1.0))
    with pytest.raises(GraspError) as e:
        sites.find_grasp(HAND, can, own, can.parts["body"], (), METHODS["wrap"])
    assert calls[0] == (0.0, 1.0)
    assert str(e.value) == (f"site 1 fails (and {len(calls) - 1} other sites the planner "
                            "tried fail too)")


@pytest.mark.slow
def test_mug_actions_and_fingers():
    mug = load_object("mug")
    p = plan(HAND, mug, "drink", temperature="hot", strict=False, verify=False)
    assert (p.part, p.action, p.hands) == ("handle", "PH3", 1)
    assert p.fingers == ("thumb", "index", "middle", "ring")  # Section 6.4
    p = plan(HAND, mug, "move", temperature="normal", weight="heavy", verify=False)
    assert (p.part, p.action) == ("side", "PG") and len(p.fingers) == 5
    _check_plan_geometry(p, mug, HAND)
    p = plan(HAND, mug, "move", temperature="hot", strict=False, verify=False)
    assert (p.part, p.action) == ("top", "PH4")
    with pytest.raises(ValueError, match="unknown task"):
        plan(HAND, mug, "throw")


@pytest.mark.slow
def test_a_mesh_mug_gets_the_primitive_mugs_decision():
    """The shipped mesh mug (handsym.grasp.meshes) and the primitive mug moved as a heavy
    mug: the same grasp type, part, action and fingers; each plan passes every check or is
    a verdict with a countable reason."""
    from handsym.grasp.checks import REASONS

    prim = plan(HAND, "mug", "move", weight="heavy", strict=False, verify=False)
    mesh = plan(HAND, "mug_mesh", "move", strict=False, verify=False)
    assert (mesh.grasp, mesh.action, mesh.fingers) == (prim.grasp, prim.action, prim.fingers) \
        == ("side", "PG", FINGER_NAMES)
    for p in (prim, mesh):
        assert (p.feasible and all(c.ok for c in p.checks)) or (
            not p.feasible and p.reason in REASONS)


@pytest.mark.slow
@pytest.mark.plan("basketball", "hold")
def test_two_hands_exactly_when_D_exceeds_HL(planned):
    _, bb = planned("basketball", "hold")
    assert bb.hands == 2
    assert "D = 240 mm > HL = 190 mm" in bb.explanation
    assert plan(HAND, "ball", "touch", verify=False).hands == 1
    assert plan(HAND, "bottle", "move", verify=False).hands == 1


@pytest.mark.slow
def test_left_hand_plans_mirror():
    right = plan(HAND, "bottle", "move", verify=False)
    left = plan(Hand(side="left"), "bottle", "move", verify=False)
    _check_plan_geometry(left, load_object("bottle"), Hand(side="left"))
    assert right.action == left.action
    # the mirror image of the right hand's grasp in the bottle's plane x = 0 (through its axis
    # and the site's normal): the same joint angles, the wrist reflected (world x) and the hand
    # mirrored (wrist x), so the thumb is toward the bottle's top in both
    S = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(left.q, right.q, atol=1e-9)
    np.testing.assert_allclose(left.wrist_pose[:3, :3], S @ right.wrist_pose[:3, :3] @ S,
                               atol=1e-6)
    np.testing.assert_allclose(left.wrist_pose[:3, 3], S @ right.wrist_pose[:3, 3], atol=1e-6)
    assert "left hand: the site's fingers_along reversed" in left.explanation
    from handsym.grasp.physics import simulate

    assert simulate(left, verdict_only=True).held  # it held upside down: 9 mm under +x


@pytest.mark.slow
def test_out_of_reach_gives_the_wrist_correction():
    bottle = load_object("bottle")
    placed = plan(HAND, bottle, "move", verify=False)
    far = dataclasses.replace(bottle, initial_position=np.array([600.0, 200.0, 0.0]))
    # the wrist stays at the world origin
    p = plan(HAND, far, "move", place_wrist=False, verify=False)
    assert not p.reachable and p.q is None and p.contacts == ()
    expected = placed.wrist_pose[:3, 3] + np.array([600.0, 200.0, 0.0])
    np.testing.assert_allclose(p.wrist_correction, expected, atol=1e-9)
    assert "move the wrist" in p.explanation
    at_grasp = HAND.with_wrist_pose(placed.wrist_pose)
    ok = plan(at_grasp, bottle, "move", place_wrist=False, verify=False)
    assert ok.reachable and ok.wrist_correction is None


@pytest.mark.slow
def test_cli_grasp_and_objects(capsys, tmp_path):
    from handsym.cli import main

    assert main(["grasp", "bottle", "--task", "move", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["part"] == "body" and out["action"] == "PG" and len(out["hand"][0]["q_deg"]) == 25
    assert out["feasible"] is True and all(c["ok"] for c in out["checks"])
    png = tmp_path / "door.png"
    assert main(["grasp", "door_handle", "--task", "pull", "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    capsys.readouterr()
    assert main(["objects"]) == 0
    listing = capsys.readouterr().out
    assert all(n in listing for n in library_names())
    assert main(["grasp", "mug", "--task", "juggle"]) == 2
    assert "unknown task" in capsys.readouterr().err
    assert ATTRIBUTES[0] == "task"


def test_penetration_and_limits_are_errors_not_results():
    from handsym.grasp.synthesis import HandGrasp, check_grasp

    bottle = load_object("bottle")
    good = plan(HAND, bottle, "move", verify=False)
    hg = good.hand_grasps[0]
    check_grasp(bottle, HAND, hg)  # the plan's own grasp passes
    # the same posture with the wrist pushed 30 mm into the bottle along the palm's normal
    T = np.array(hg.world_T_wrist)
    T[:3, 3] -= 30.0 * T[:3, 2]
    with pytest.raises(GraspError, match="penetrates the object"):
        check_grasp(bottle, HAND, HandGrasp("right", T, hg.q, ()))
    q = np.array(hg.q)
    q[7] = HAND.joint_limits[7, 1] + 0.1
    with pytest.raises(GraspError, match="outside their limits"):
        check_grasp(bottle, HAND, HandGrasp("right", hg.world_T_wrist, q, ()))


@pytest.mark.slow
@pytest.mark.plan("key", "turn")
def test_the_key_is_pinched_across_its_bow(planned):
    """HL 190: the lateral pinch's two contacts face each other across the bow, on its faces
    (the bow's face normal, not an edge's), the thumb's within 1 mm of across from the
    index's. Where each capsule lies along a face the contact is where the two axes cross; the
    first nearest point of each put the thumb on the bow's edge, 45° off the face and 10.7 mm
    across it from the index, and the squeeze pushed the key along its face."""
    from handsym.grasp.assess import contact_set, world_T_object

    _, p = planned("key", "turn")
    assert p.feasible and p.action == "PI1"
    cs = contact_set(p)
    assert sorted(cs.fingers) == ["index", "thumb"]
    t, i = cs.fingers.index("thumb"), cs.fingers.index("index")
    key = load_object("key")
    # the bow's thin axis (world): its faces' normal
    face = world_T_object(p)[:3, :3] @ key.parts["bow"].shape.rotation[:, 0]
    for k in (t, i):
        assert abs(cs.normals[k] @ face) > 0.999, cs.normals[k]
    assert cs.normals[t] @ cs.normals[i] < -0.999
    d = cs.points[t] - cs.points[i]
    assert np.linalg.norm(d - (d @ face) * face) < 1.0, d


def test_lateral_postures_fit_a_finger_with_a_cmc():
    """The lateral pinch's trial postures are built from the finger's joints in the model:
    a ring finger (6 joints, CMC ab/ad and flexion) gets 6-angle rows, its CMC neutral."""
    from handsym.grasp.methods.lateral_pinch import _lateral_postures

    for f in ("index", "ring"):
        Q = _lateral_postures(HAND, f)
        idx = list(FINGERS[f].joint_indices)
        assert Q.shape[1] == len(idx) and len(Q) > 0
        lim = HAND.joint_limits[idx]
        assert np.all(Q >= lim[:, 0] - 1e-12) and np.all(Q <= lim[:, 1] + 1e-12)
        names = FINGERS[f].joints
        dip, pip = names.index(f"{f}_dip_flex"), names.index(f"{f}_pip_flex")
        np.testing.assert_allclose(Q[:, dip], 2.0 / 3.0 * Q[:, pip])
        for k, n in enumerate(names):
            if "cmc" in n:
                np.testing.assert_allclose(Q[:, k], HAND.neutral_posture[idx[k]])


def test_methods_are_one_module_each():
    import pkgutil

    import handsym.grasp.methods as m

    files = {i.name for i in pkgutil.iter_modules(m.__path__)} - {"base"}
    assert set(m.METHODS) == files
    assert all(m.METHODS[n].name == n for n in m.METHODS)




@pytest.mark.slow
def test_palm_normal_orientation():
    from handsym.grasp.synthesis import palm_normal

    n = np.array([0.0, 0.6, 0.8])
    np.testing.assert_allclose(palm_normal(n), -n)  # the palm faces the surface: ε = -1
    np.testing.assert_allclose(palm_normal(n, np.array([[2.0, 1.0], [0.0, 3.0]])), n)
    with pytest.raises(ValueError, match="singular"):
        palm_normal(n, np.zeros((2, 2)))
    # the plan's palm (-z of the wrist) points along N_H = -N_o at the grasp point
    mug = load_object("mug")
    p = plan(HAND, mug, "move", weight="heavy", verify=False)
    spec = mug.grasps["side"]
    N = mug.parts["side"].shape.normal(*spec.at)
    np.testing.assert_allclose(-p.wrist_pose[:3, 2], -N, atol=1e-9)


def test_finger_ik_is_the_lsq_core():
    """The planner's finger IK (handsym.lsq underneath): FK-made targets are reached (checked
    by FK here), a pad point's Jacobian matches finite differences, and a target beyond the
    finger's reach is reported with the distance left, never as reached."""
    from handsym.grasp.ik import finger_reach, pad_point, solve_finger, solve_pad

    for side in ("right", "left"):
        hand = HAND if side == "right" else Hand(side="left")
        Q = hand.random_postures(4, rng=11)
        for f in ("thumb", "index", "ring"):
            idx = list(hand.finger_joints(f))
            for q in Q:
                t = hand.fingertip(f, q)
                sol = solve_finger(hand, f, t, tol=1e-3)
                assert sol.distance < 1e-3
                assert np.linalg.norm(hand.fingertip(f, sol.q) - t) < 1e-3
            P, J = pad_point(hand, f, Q, (0.6, 5.0))
            for c in range(len(idx)):
                Qh = Q.copy()
                Qh[:, idx[c]] += 1e-6
                fd = (pad_point(hand, f, Qh, (0.6, 5.0))[0] - P) / 1e-6
                np.testing.assert_allclose(fd, J[:, :, c], atol=1e-3)
            # the pad of a posture, facing the way it faces there: reached, facing it
            P1, _ = pad_point(hand, f, Q[:1], (0.6, 1.0))
            P0, _ = pad_point(hand, f, Q[:1], (0.6, 0.0))
            sol = solve_pad(hand, f, P[0], -(P1[0] - P0[0]), (0.6, 5.0))
            assert sol.distance < 1e-2
    base = HAND.base_transform("index")[:3, 3]
    far = base + np.array([0.0, 1.0, 0.0]) * (finger_reach(HAND, "index") + 30.0)
    sol = solve_finger(HAND, "index", far, tol=1e-3)
    assert sol.distance > 25.0
