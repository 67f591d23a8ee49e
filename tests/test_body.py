"""The hand's body (handsym.body) and its distances (handsym.collision, coal).

Distances are checked against formulas written here (point-segment distance for capsules,
the plane's equation for a support), not against the module's own geometry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from handsym import Hand, body, collision
from handsym.grasp.shapes import Box, Sphere, Torus, frame_from_axis

M = np.diag([-1.0, 1.0, 1.0])


@pytest.fixture(scope="module")
def hand():
    return Hand(190.0, 90.0)


def segment_distance(p, a, b):
    """Distance of point p from the segment a-b (independent of coal)."""
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_radii_scale_with_hb_and_lengths_with_hl():
    q = np.zeros(25)
    big, narrow, short = Hand(190.0, 90.0), Hand(190.0, 72.0), Hand(152.0, 90.0)
    for a, b, c in zip(big.body(q).capsules, narrow.body(q).capsules, short.body(q).capsules):
        assert b.r0 == pytest.approx(0.8 * a.r0, rel=1e-12)
        assert c.r0 == pytest.approx(a.r0, rel=1e-12)
        if a.segment != "metacarpal" or a.finger in ("thumb", "middle"):
            # phalanges and the HL-only metacarpals: length proportional to HL
            assert c.length == pytest.approx(0.8 * a.length, rel=1e-9)
    # an index proximal phalanx of an adult man: about 20 mm thick (the cited breadths)
    r = big.body(q).capsule("index_proximal").r0
    assert 9.0 < r < 11.5
    t = np.ptp(big.body(q).palm_vertices[:, 2])
    assert t == pytest.approx(32.9 * 90.0 / 89.6, rel=1e-9)  # Garrett 1970 hand thickness


def test_left_hand_mirrors(hand):
    left = Hand(190.0, 90.0, side="left")
    q = hand.random_postures(1, rng=3)[0]
    R, L = hand.body(q), left.body(q)
    for a, b in zip(R.capsules, L.capsules):
        np.testing.assert_allclose(b.p0, M @ a.p0, atol=1e-9)
        np.testing.assert_allclose(b.p1, M @ a.p1, atol=1e-9)
        np.testing.assert_allclose(b.palmar, M @ a.palmar, atol=1e-9)
    def rows(v):  # the same points (a mirror swaps the two sides of each metacarpal)
        v = np.round(v, 6)
        return v[np.lexsort(v.T)]

    np.testing.assert_allclose(rows(L.palm_vertices), rows(R.palm_vertices @ M), atol=1e-6)
    np.testing.assert_allclose(L.palm_pad.center, M @ R.palm_pad.center, atol=1e-9)


def test_palmar_normals_face_the_palm(hand):
    b = hand.body(np.zeros(25))
    for c in b.capsules:
        assert abs(c.palmar @ (c.p1 - c.p0)) < 1e-9 * c.length  # perpendicular to the axis
        if c.finger != "thumb":
            np.testing.assert_allclose(c.palmar, [0.0, 0.0, -1.0], atol=1e-9)
    # flexing a finger moves its tip along its distal pad's normal side (palmar)
    q = np.zeros(25)
    q[hand.joint_names.index("index_dip_flex")] = 0.2
    tip0, tip1 = hand.fingertip("index", np.zeros(25)), hand.fingertip("index", q)
    assert (tip1 - tip0) @ b.capsule("index_distal").palmar > 0
    assert len(b.pads) == 6 and b.palm_pad.normal @ [0, 0, -1] > 0.99
    for p in b.pads[:5]:  # on the capsule's surface
        c = b.capsule(p.shape)
        assert segment_distance(p.center, c.p0, c.p1) == pytest.approx(c.r0, abs=1e-9)
        assert p.depth == 2.0


def test_meshes_are_watertight(hand):
    meshes = hand.body(hand.neutral_posture).meshes(sections=8)
    assert set(meshes) == set(body.shape_names()) | {"palm"}
    assert all(m.is_watertight for m in meshes.values())


@pytest.mark.parametrize("offset", [30.0, 12.0, 5.0, -3.0])
def test_sphere_capsule_distance_is_analytic(hand, offset):
    c = hand.body(hand.neutral_posture).capsule("index_middle")
    mid = (c.p0 + c.p1) / 2
    R = 6.0
    centre = mid + (c.r0 + R + offset) * c.palmar + np.array([0.0, 0.0, 0.0])
    ball = collision.primitive_collider("ball", Sphere(centre, np.eye(3), radius=R))
    d = collision.hand_collider(hand, hand.neutral_posture).distances(
        ball, [("index_middle", "ball")])[0]
    expected = segment_distance(centre, c.p0, c.p1) - c.r0 - R
    assert d.distance == pytest.approx(expected, abs=1e-6)
    assert d.distance == pytest.approx(offset, abs=1e-6)
    np.testing.assert_allclose(np.linalg.norm(d.normal), 1.0, atol=1e-9)
    if offset > 0:  # separated: the witness points are `distance` apart along the normal
        np.testing.assert_allclose(d.point_b - d.point_a, d.distance * d.normal, atol=1e-6)


def test_plane_capsule_distance_is_analytic(hand):
    q = hand.random_postures(1, rng=7)[0]
    b = hand.body(q)
    n = np.array([0.2, -0.3, 0.93])
    n /= np.linalg.norm(n)
    point = np.array([0.0, 50.0, -40.0])
    table = collision.plane_collider(point, n, name="table")
    ds = collision.hand_collider(hand, q).distances(table)
    for c, d in zip(b.capsules, ds):
        expected = min(n @ (c.p0 - point), n @ (c.p1 - point)) - c.r0
        assert d.distance == pytest.approx(expected, abs=1e-6)
    palm = min(n @ (v - point) for v in b.palm_vertices)
    assert ds[-1].shape_a == "palm" and ds[-1].distance == pytest.approx(palm, abs=1e-6)
    closest = collision.hand_support_distance(hand, q, table)
    assert closest.distance == pytest.approx(min(d.distance for d in ds), abs=1e-12)


def test_the_palm_is_measured_where_it_is_not_where_a_palm_near_it_was(hand):
    """The palm's hull is cached by its vertices: a palm 1e-11 mm higher is measured 1e-11 mm
    farther from the table below, not handed the hull of the palm measured before it (the
    rounded key did that: the answer depended on what had been measured earlier)."""
    q = hand.neutral_posture
    table = collision.plane_collider((0.0, 0.0, -200.0), (0.0, 0.0, 1.0), name="table")

    def palm(h):
        return collision.hand_collider(h, q).distances(table, [("palm", "table")])[0].distance

    before = palm(hand)
    for dz in (1e-11, 3e-11):
        T = np.eye(4)
        T[2, 3] = dz
        assert palm(hand.with_wrist_pose(T)) - before == pytest.approx(dz, abs=1e-13)


def test_box_penetration_depth(hand):
    # a fingertip pressed 4 mm into a box face: the depth EPA gives is 4 mm
    c = hand.body(np.zeros(25)).capsule("middle_distal")
    depth = 4.0
    face = c.p1[2] - c.r0 + depth  # the box's top face is above the capsule's bottom
    box = Box(np.array([c.p1[0], c.p1[1], face - 10.0]), np.eye(3), extent=(60.0, 60.0, 20.0))
    d = collision.hand_collider(hand, np.zeros(25)).distances(
        collision.primitive_collider("box", box), [("middle_distal", "box")])[0]
    assert d.distance == pytest.approx(-depth, abs=1e-6)


def test_torus_pieces_distance_within_their_stated_bound():
    """A finger-sized ball (8 mm) near a handle: coal on the convex pieces gives the analytic
    distance (ball centre to the tube's centre arc, minus both radii) within the stated bulge,
    clear of it and pressed up to 5 mm into it."""
    R, r, rho = 30.0, 6.0, 8.0
    torus = Torus(np.zeros(3), frame_from_axis((0.0, 1.0, 0.0)), major_radius=R,
                  minor_radius=r, arc=math.radians(200))
    tol = (R + r) * (1 / math.cos(math.radians(7.5)) - 1) + r * (1 / math.cos(math.pi / 48) - 1)
    col = collision.primitive_collider("handle", torus)
    rng = np.random.default_rng(0)
    for _ in range(40):
        phi, v, gap = rng.uniform(-1.6, 1.6), rng.uniform(0, 2 * math.pi), rng.uniform(-5, 10)
        # the torus's local frame: z is its axis (world y here), the arc centred on local +x
        radial = np.array([math.cos(phi), math.sin(phi), 0.0])
        local = R * radial + (r + rho + gap) * (math.cos(v) * radial + [0, 0, math.sin(v)])
        centre = torus.rotation @ local
        ball = collision.primitive_collider("ball", Sphere(centre, np.eye(3), radius=rho))
        d = ball.distances(col)[0].distance
        exact = float(torus.signed_distance(centre)) - rho
        assert exact == pytest.approx(gap, abs=1e-9)
        assert exact - tol - 1e-6 <= d <= exact + 1e-6  # the pieces contain the torus


def test_self_distances_find_crossed_fingers(hand):
    allowance = collision.self_allowance(hand)
    assert set(allowance) == set(collision.self_pairs())

    def worst(q):
        return min(d.distance + allowance[d.shape_a, d.shape_b]
                   for d in collision.self_distances(hand, q))

    assert worst(hand.neutral_posture) > -1.5  # the neutral hand: fingers side by side
    crossed = hand.neutral_posture.copy()
    crossed[hand.joint_names.index("index_mcp_abd")] = math.radians(-13)  # ulnar
    crossed[hand.joint_names.index("middle_mcp_abd")] = math.radians(35)  # radial
    assert worst(crossed) < -8.0
    # the middle finger curled to its limits just clears the palm (2 mm); curled 10 deg
    # further at MCP and PIP (beyond its range) its tip is in the palm
    fist = hand.neutral_posture.copy()
    j = hand.joint_names.index("middle_mcp_flex")

    def palm(q):
        return {(d.shape_a, d.shape_b): d.distance
                for d in collision.self_distances(hand, q)}["middle_distal", "palm"]

    fist[j:j + 3] = np.radians([80, 100, 90])
    assert 0 < palm(fist) < 5
    fist[j:j + 3] = np.radians([90, 110, 90])
    assert palm(fist) < -5


@pytest.mark.slow
def test_figures_show_the_body_the_object_and_the_contacts(tmp_path):
    from handsym.grasp import load_object, plan
    from handsym.grasp.plotting import plot_body, plot_plan

    hand = Hand()
    bottle = load_object("bottle")  # a power grasp that passes every body check
    p = plan(hand, bottle, "move", verify=False)
    fig = plot_plan(p, bottle, hand, path=tmp_path / "bottle.png")
    assert (tmp_path / "bottle.png").stat().st_size > 20_000
    assert [ax.name for ax in fig.axes] == ["3d"] * 4
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:5] == list(body.FINGER_NAMES) and "contact target" in labels
    for ax in fig.axes:  # each view marks every contact twice (target and reached point)
        assert len(ax.collections) >= 1 + 2 * len(p.contacts)
    fig = plot_body(hand, path=tmp_path / "body.png")
    assert len(fig.axes) == 3 and (tmp_path / "body.png").stat().st_size > 20_000


def test_a_plan_measured_in_its_world_frame(hand):
    """The door handle sits 1 m up (initial_position): placed by initial_pose, the hand of its
    plan is near it and on the door's side of the wall (the support)."""
    from handsym.grasp import load_object, plan

    door = load_object("door_handle")
    p = plan(hand, door, "pull", verify=False)
    h = hand.with_wrist_pose(p.hand_grasps[0].world_T_wrist)
    pose = collision.initial_pose(door)
    near = min(d.distance for d in collision.hand_object_distances(h, p.q, door, pose=pose))
    assert near < 1.0  # the fingers are on the lever (skeleton contacts: even inside it)
    wall = collision.hand_collider(h, p.q).closest(collision.support_collider(door, pose))
    # independent: the body's lowest point along the wall's normal (-y), from the posed body
    b = h.body(p.q, frame="world")
    y = max(max(c.p0[1], c.p1[1]) + c.r0 for c in b.capsules)
    y = max(y, b.palm_vertices[:, 1].max())
    assert wall.distance == pytest.approx(-(y - pose[1, 3]), abs=1e-6)
    assert collision.support_collider(load_object("key")) is None
