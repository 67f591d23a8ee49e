"""The prepared hand–object query (``collision.HandObjectQuery``, MuJoCo's and coal's engine)
against the per-pair path (``hand_collider(hand, q).closest(object_collider(obj, pose))``)
over random postures."""

from __future__ import annotations

import numpy as np
import pytest

from handsym import Hand, collision
from handsym.errors import InputError
from handsym.grasp import load_object
from handsym.grasp.shapes import Sphere

#: mm: how far the two may differ. Both are coal's distances between the same shapes (the
#: palm's hull from the same vertices); a capsule's frame about its own axis differs (the
#: query's rotation is another one taking z to the axis), which moves EPA's penetration depth
#: by up to ~1e-5 mm (its tolerance), GJK's clearances by ~1e-12 mm.
TOL = 1e-3


def _scene(name, side, seed, away=0.0):
    """A hand whose neutral fingertips' centroid sits at the object's centroid (moved
    ``away`` mm in a random direction), turned and shifted at random; postures spread over
    the joints' ranges around the neutral one."""
    rng = np.random.default_rng(seed)
    obj = load_object(name)
    hand = Hand(side=side)
    tips = hand.fingertips(hand.neutral_posture).mean(axis=0)
    com = obj.center_of_mass
    W = np.eye(4)
    a = rng.uniform(-0.4, 0.4, 3)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    W[:3, :3] = np.linalg.qr(np.eye(3) + K)[0] * np.sign(np.diag(np.linalg.qr(np.eye(3) + K)[1]))
    u = rng.normal(size=3)
    W[:3, 3] = com - W[:3, :3] @ tips + rng.uniform(-15, 15, 3) + away * u / np.linalg.norm(u)
    hand = hand.with_wrist_pose(W)
    lo, hi = hand.joint_limits.T
    Q = np.clip(hand.neutral_posture + rng.uniform(-0.5, 0.5, (40, 25)) * (hi - lo), lo, hi)
    return hand, obj, Q


@pytest.mark.parametrize("name,side,engine", [
    ("ball", "right", "mujoco"), ("joystick", "right", "mujoco"), ("mug", "right", "mujoco"),
    ("mug", "left", "mujoco"), ("ball", "right", "coal"), ("joystick", "right", "coal"),
    ("mug", "left", "coal"), ("mug_mesh", "right", "auto")])
def test_query_equals_the_per_pair_path(name, side, engine):
    """Both engines: MuJoCo (primitives; the default for them) and coal per shape (every
    object; the only one for a mesh)."""
    signs = set()
    for away in (0.0, 70.0):
        signs |= _compare(*_scene(name, side, len(name), away), engine=engine)
    assert signs == {True, False}  # both apart and overlapping postures were compared


@pytest.mark.parametrize("name,side", [("joystick", "right"), ("ball", "left")])
def test_the_palm_and_the_fixed_metacarpals_are_asked(name, side):
    """The object at the palm (the shapes on the wrist's bodies, which no joint moves: the
    palm, the index and middle metacarpals), the ring and small CMC beyond their limits
    too: the query finds them nearest where the per-pair path does."""
    rng = np.random.default_rng(7)
    obj = load_object(name)
    hand = Hand(side=side)
    q0 = hand.neutral_posture
    palm = hand.body(q0).palm_vertices.mean(axis=0)
    W = np.eye(4)
    W[:3, 3] = obj.center_of_mass - palm
    hand = hand.with_wrist_pose(W)
    Q = q0 + rng.uniform(-0.6, 0.6, (40, 25))  # not clipped to the joints' ranges
    query = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
    target = collision.object_collider(obj, np.eye(4))
    nearest = set()
    for q in Q:
        want = collision.hand_collider(hand, q).closest(target)
        got = query.closest(q)
        assert abs(got.distance - want.distance) <= TOL
        assert (got.shape_a, got.shape_b) == (want.shape_a, want.shape_b)
        nearest.add(want.shape_a)
    assert "palm" in nearest


def test_the_engine_is_chosen_and_checked():
    hand = Hand()
    assert collision.HandObjectQuery(hand, load_object("ball")).engine == "mujoco"
    assert collision.HandObjectQuery(hand, load_object("mug_mesh")).engine == "coal"
    with pytest.raises(InputError, match="engine='mujoco' takes primitives only"):
        collision.HandObjectQuery(hand, load_object("mug_mesh"), engine="mujoco")
    with pytest.raises(InputError, match="engine must be one of"):
        collision.HandObjectQuery(hand, load_object("ball"), engine="ode")


def _compare(hand, obj, Q, engine="auto"):
    pose = np.eye(4)
    query = collision.HandObjectQuery(hand, obj, pose, engine=engine)
    target = collision.object_collider(obj, pose)
    signs = set()
    for q in Q:
        want = collision.hand_collider(hand, q).closest(target)
        got = query.closest(q)
        assert abs(got.distance - want.distance) <= TOL
        assert abs(query.distance(q) - want.distance) <= TOL
        assert (got.shape_a, got.shape_b) == (want.shape_a, want.shape_b)
        # witness points need not be unique (a capsule along a cylinder or a box's face touches
        # along a line; deep inside, EPA's move with the capsule's frame by ~0.01 mm): apart,
        # they are the distance apart along the same normal
        if want.distance > 0:
            assert np.isclose(np.linalg.norm(got.point_b - got.point_a), got.distance,
                              atol=TOL)
            assert got.normal @ want.normal > np.cos(np.radians(1.0))
        signs.add(bool(want.distance < 0))
    return signs


def test_the_witness_points_lie_on_the_two_shapes():
    """The hand and the object moved together 1.5 m from the world's origin (MuJoCo's model
    has its origin at the palm: the answers are moved back): the distance unchanged, and the
    witness points on the nearest hand shape and on the object part (a 1e-3 mm ball at each
    is that far inside it), apart and overlapping."""
    far = np.eye(4)
    far[:3, 3] = [1500.0, -700.0, 1200.0]
    probe = 1e-3
    signs = set()
    for away in (0.0, 70.0):
        hand, obj, Q = _scene("mug", "right", 3, away)
        moved = hand.with_wrist_pose(far @ np.asarray(hand.wrist_pose))
        query = collision.HandObjectQuery(moved, obj, far, engine="mujoco")
        near = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
        target = collision.object_collider(obj, far)
        for q in Q[:10]:
            got, ref = query.closest(q), near.closest(q)
            assert (got.shape_a, got.shape_b) == (ref.shape_a, ref.shape_b)
            assert abs(got.distance - ref.distance) <= TOL
            body = collision.hand_collider(moved, q)
            for point, other, shape in ((got.point_a, body, got.shape_a),
                                        (got.point_b, target, got.shape_b)):
                ball = collision.primitive_collider(
                    "probe", Sphere(center=point, rotation=np.eye(3), radius=probe))
                d = ball.distances(other, [("probe", shape)])[0].distance
                assert abs(d + probe) <= TOL, (shape, d)
            signs.add(bool(got.distance < 0))
    assert signs == {True, False}


def test_query_rejects_a_batch():
    hand = Hand()
    query = collision.HandObjectQuery(hand, load_object("ball"))
    with pytest.raises(InputError, match="q must have shape"):
        query.distance(np.zeros((2, 25)))


def _palm_off_the_object(obj, seed: int, mm: float) -> Hand:
    """A hand whose palm's centre (neutral posture) is ``mm`` from the object's centre of
    mass, in a random direction of ``seed``."""
    hand = Hand()
    u = np.random.default_rng(seed).normal(size=3)
    W = np.eye(4)
    W[:3, 3] = obj.center_of_mass - hand.body(hand.neutral_posture).palm_vertices.mean(axis=0) \
        + mm * u / np.linalg.norm(u)
    return hand.with_wrist_pose(W)


@pytest.mark.parametrize("name,seed,palm_nearest", [("joystick", 2, True),
                                                    ("mug", 1, False)])
def test_the_palms_bounds_kept_over_small_steps(name, seed, palm_nearest):
    """Postures in small steps (a planner's), the object 40 mm off the palm's centre: the
    palm's bounds and distance at one set of ring and small CMC angles are kept for the next
    postures while its vertices cannot have moved enough to be nearer than the best pair,
    and made anew when they can; the answers stay the per-pair path's (the palm nearest at
    most joystick steps, at none of the mug's)."""
    obj = load_object(name)
    hand = _palm_off_the_object(obj, seed, 40.0)
    q0 = hand.neutral_posture
    steps = np.cumsum(np.random.default_rng(3).uniform(-0.01, 0.01, (80, 25)), axis=0)
    query = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
    path = query._mj
    path._c = None  # the Python loop, whose steps these are (the C loop's: the same answers)
    path._palm_box = None  # the kept bounds alone (not those for every posture of the box)
    made = []
    palm = path._palm
    path._palm = lambda key, inside: made.append(1) or palm(key, inside)
    target = collision.object_collider(obj, np.eye(4))
    nearest = []
    for q in q0 + steps:  # ~0.3 deg a step per joint
        want = collision.hand_collider(hand, q).closest(target)
        got = query.closest(q)
        assert abs(got.distance - want.distance) <= TOL
        assert abs(query.distance(q) - want.distance) <= TOL
        assert (got.shape_a, got.shape_b) == (want.shape_a, want.shape_b)
        nearest.append(want.shape_a)
    assert 0 < len(made) < len(steps)  # the bounds were made, and kept for some steps
    assert ("palm" in nearest) == palm_nearest


@pytest.mark.parametrize("name,seed", [("joystick", 2), ("mug", 1)])
def test_the_palms_bounds_for_every_posture_of_the_box(name, seed):
    """The palm's lower bounds per object piece for every ring and small CMC angle in a box
    (their limits widened; computed once): below the palm's distance to each part at
    random angles of the box and at its corners, and within 5 mm of the nearest of them for
    some part (a bound, not -inf)."""
    obj = load_object(name)
    hand = _palm_off_the_object(obj, seed, 40.0)
    query = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
    path = query._mj
    (lo, hi), low = path._palm_box, np.array(path._palm_static) * 1000.0
    parts = np.array(path._parts)
    bound = {p: low[parts == p].min() for p in obj.parts}
    cmc = [k for k, n in enumerate(hand.joint_names) if n.startswith(("ring_cmc", "small_cmc"))]
    rng = np.random.default_rng(seed)
    corners = np.array(np.meshgrid(*zip(lo, hi))).reshape(4, -1).T
    angles = np.vstack([corners, rng.uniform(lo, hi, (24, 4))])
    target = collision.object_collider(obj, np.eye(4))
    nearest = dict.fromkeys(obj.parts, np.inf)
    for a in angles:
        q = hand.neutral_posture.copy()
        q[cmc] = a
        assert path._in_box(tuple(a))
        for d in collision.hand_collider(hand, q).distances(target, [("palm", p) for p in
                                                                     obj.parts]):
            assert d.distance >= bound[d.shape_b], (d.shape_b, d.distance, bound[d.shape_b])
            nearest[d.shape_b] = min(nearest[d.shape_b], d.distance)
    assert min(nearest[p] - bound[p] for p in obj.parts) < 5.0
    q = hand.neutral_posture.copy()
    q[cmc] = np.asarray(hi) + 0.01
    assert not path._in_box(tuple(q[cmc]))


@pytest.mark.parametrize("name,seed", [("joystick", 2), ("ball", 1)])
def test_the_palms_kept_bounds_follow_the_cmc(name, seed):
    """Only the ring and small CMC turning, in steps of 0.6 deg to beyond their limits, the
    object 60 mm off the palm's centre: a finger is nearest first, then the palm as it
    arches. The bounds kept between steps are lowered by how far its vertices can have
    moved (with them not lowered, 42 of the joystick's and 46 of the ball's 60 answers were
    wrong)."""
    obj = load_object(name)
    hand = _palm_off_the_object(obj, seed, 60.0)
    q0 = hand.neutral_posture
    cmc = [k for k, n in enumerate(hand.joint_names) if n.startswith(("ring_cmc", "small_cmc"))]
    Q = np.repeat(q0[None], 60, axis=0)
    Q[:, cmc] += np.linspace(0.0, 0.6, 60)[:, None]
    query = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
    target = collision.object_collider(obj, np.eye(4))
    nearest = []
    for q in Q:
        want = collision.hand_collider(hand, q).closest(target)
        assert abs(query.distance(q) - want.distance) <= TOL
        got = query.closest(q)
        assert (got.shape_a, got.shape_b) == (want.shape_a, want.shape_b)
        nearest.append(want.shape_a)
    assert nearest[0] != "palm" and nearest[-1] == "palm"


def _loop_scenes():
    """(query, postures) of objects of one piece, three parts, and tori's many pieces, the
    palm nearest in some: random postures about a grasp-like one and a planner's small steps."""
    rng = np.random.default_rng(11)
    for name, side, away in (("ball", "left", 0.0), ("joystick", "right", 40.0),
                             ("mug", "right", 0.0), ("mug", "left", 70.0)):
        hand, obj, Q = _scene(name, side, 5, away)
        steps = Q[0] + np.cumsum(rng.uniform(-0.01, 0.01, (60, 25)), axis=0)
        yield hand, obj, np.vstack([Q, steps])
    obj = load_object("joystick")
    hand = _palm_off_the_object(obj, 2, 40.0)
    yield hand, obj, hand.neutral_posture + np.cumsum(rng.uniform(-0.01, 0.01, (60, 25)), 0)


def test_the_loop_in_c_gives_the_python_loops_answers():
    """The query's loop compiled (:mod:`handsym.collision.compiled`, the default where a C
    compiler is) and its Python loop: the same distances, shapes, parts and witness points,
    to the bit, posture after posture (the two keep the same bounds and margins)."""
    from handsym import backend
    from handsym.collision import compiled

    try:
        backend.find_compiler()
    except backend.CompileError:
        pytest.skip("no C compiler: the Python loop is all there is")
    assert compiled.extension() is not None  # a compiler, so the loop must build and load
    palm = 0
    for hand, obj, Q in _loop_scenes():
        fast = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
        slow = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
        assert fast._mj._c is not None
        slow._mj._c = None
        for q in Q:
            a, b = fast.closest(q), slow.closest(q)
            assert (a.shape_a, a.shape_b, a.distance) == (b.shape_a, b.shape_b, b.distance)
            assert np.array_equal(a.point_a, b.point_a) and np.array_equal(a.point_b, b.point_b)
            assert (a.normal is None) == (b.normal is None)
            assert fast.distance(q) == slow.distance(q)
            palm += a.shape_a == "palm"
    assert palm > 0


@pytest.mark.parametrize("loop", ["c", "python", "coal"])
def test_a_non_finite_posture_is_refused(loop):
    """A NaN or an infinite angle is an InputError naming q, by either loop and engine (MuJoCo
    placed the body at NaN and named a fixed metacarpal nearest, 10.5 mm deep)."""
    q = collision.HandObjectQuery(Hand(), load_object("mug"), np.eye(4),
                                  engine="coal" if loop == "coal" else "mujoco")
    if loop == "python":
        q._mj._c = None
    for bad in (np.nan, np.inf):
        posture = Hand().neutral_posture.copy()
        posture[7] = bad
        for ask in (q.closest, q.distance):
            with pytest.raises(InputError, match="q must be finite.*joint 7"):
                ask(posture)
    assert np.isfinite(q.distance(Hand().neutral_posture))


def test_without_the_compiled_loop_the_python_loop_answers(monkeypatch):
    """``HANDSYM_FASTCALL=0`` (as with no compiler): no compiled loop, and the query's answers
    are still the per-pair path's."""
    from handsym.collision import compiled

    monkeypatch.setenv("HANDSYM_FASTCALL", "0")
    compiled._reset()
    try:
        assert compiled.extension() is None
        hand, obj, Q = _scene("joystick", "right", 3)
        query = collision.HandObjectQuery(hand, obj, np.eye(4), engine="mujoco")
        assert query._mj._c is None
        target = collision.object_collider(obj, np.eye(4))
        for q in Q[:10]:
            want = collision.hand_collider(hand, q).closest(target)
            assert abs(query.distance(q) - want.distance) <= TOL
    finally:
        monkeypatch.delenv("HANDSYM_FASTCALL")
        compiled._reset()


def test_a_damaged_compiled_loop_is_compiled_again(fresh_cache, damaged_cache):
    """A cached loop library cut short (its record intact) is compiled again, and loads."""
    from handsym import backend
    from handsym.collision import compiled

    try:
        backend.find_compiler()
    except backend.CompileError:
        pytest.skip("no C compiler")
    compiled._reset()
    try:
        assert compiled.extension() is not None
        so = next(fresh_cache.glob("nearest-*.so"))
        other = damaged_cache(so, 300)
        compiled._reset()
        assert compiled.extension() is not None
        assert (other / so.name).stat().st_size == so.stat().st_size
    finally:
        compiled._reset()
