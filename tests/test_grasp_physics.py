"""The MuJoCo physics check (handsym.grasp.physics): the scene, a control that must hold and
fall, and the plans of the shipped objects."""

from __future__ import annotations

import dataclasses
import functools
from types import MappingProxyType

import mujoco
import numpy as np
import pytest

from handsym import Hand
from handsym.grasp import load_object, plan
from handsym.grasp.object_types import Part
from handsym.grasp.physics import MAX_DRIFT_MM, scene_xml, simulate
from handsym.grasp.shapes import Box
from handsym.grasp.synthesis import HandGrasp

HAND = Hand()


@functools.cache
def joystick_pull():
    """The joystick's pull, planned once per process (verify=False)."""
    return plan(HAND, "joystick", "pull", verify=False)


def tray_plan(hand=HAND):
    """A 70 × 50 × 8 mm wooden plate resting on the straight fingers of an upturned hand (palm
    up): a plan whose answer is known without the simulator -- under gravity into the palm it
    rests (held), under gravity away from the palm or along it nothing holds it. The plate is
    dropped from 0.3 mm above the hand (its height from rays cast down onto the scene's hand,
    whatever its geometry) and the plan placed where it came to rest."""
    W = np.eye(4)
    W[:3, :3] = np.diag([-1.0, 1.0, -1.0])  # the palmar side (-z of the wrist) faces up
    q = hand.clip_to_limits(np.zeros(25))
    pts = hand.with_wrist_pose(W).joint_positions(q, frame="world")
    P = np.concatenate([pts[f][-3:] for f in ("index", "middle", "ring", "small")])
    xy = P[:, :2].mean(axis=0)
    box = Box(center=np.zeros(3), rotation=np.eye(3), extent=(70.0, 50.0, 8.0))
    base = plan(hand, "ball", "touch", verify=False)

    def at(z, pose=None):
        pose = np.eye(4) if pose is None else pose
        placed = dataclasses.replace(box, rotation=pose[:3, :3], center=pose[:3, 3])
        obj = dataclasses.replace(load_object("key"), density=0.6,
                                  parts=MappingProxyType({"plate": Part("plate", placed, 4.0)}),
                                  initial_position=np.r_[xy, z])
        return dataclasses.replace(base, grasp_object=obj, wrist_pose=W, q=q, task="hold",
                                   action="PH", hand_grasps=(HandGrasp("right", W, q, ()),))

    far = at(1000.0)
    m = mujoco.MjModel.from_xml_string(scene_xml(far, [hand], far.hand_grasps))
    d = mujoco.MjData(m)
    d.qpos[:25] = q
    mujoco.mj_forward(m, d)
    plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    top = -np.inf
    for dx in np.linspace(-35.0, 35.0, 15):
        for dy in np.linspace(-25.0, 25.0, 11):
            start = np.r_[xy + (dx, dy), 500.0] / 1000.0
            hit = np.zeros((1, 1), dtype=np.int32)
            dist = mujoco.mj_ray(m, d, start, np.array([0.0, 0.0, -1.0]), None, 1, plate, hit)
            if dist >= 0:
                top = max(top, 500.0 - dist * 1000.0)
    dropped = at(top + 0.3 + 4.0)
    rest = simulate(dropped, squeeze=0.0, directions=("task",), keyframes=(2.0,))
    T = rest.runs[0].keyframes[-1][1]  # world_T_object at rest
    T[:3, 3] -= dropped.grasp_object.initial_position
    return at(dropped.grasp_object.initial_position[2], T)


def test_a_plate_on_the_flat_hand_rests_and_falls_off_otherwise():
    p = tray_plan()
    r = simulate(p, squeeze=0.0)
    runs = {x.name: x for x in r.runs}
    assert runs["task"].held and runs["task"].drift_mm < 2.0
    # the hand's +z is the world's -z here: the same load as the task's
    assert runs["+z"].held
    for name in ("-z", "+x", "-x", "+y", "-y"):
        assert not runs[name].held and runs[name].drift_mm > MAX_DRIFT_MM
    assert not r.held and r.penetration_mm < 1.0  # resting: MuJoCo's soft contact sinks it a little
    assert [k[0] for k in runs["task"].keyframes] == [0.0, 0.25, 0.5, 1.0, 2.0]


def test_scene_matches_the_hand_and_the_object():
    p = joystick_pull()
    m = mujoco.MjModel.from_xml_string(scene_xml(p, [HAND], p.hand_grasps))
    d = mujoco.MjData(m)
    d.qpos[:25] = p.q
    mujoco.mj_forward(m, d)
    tips = HAND.with_wrist_pose(p.wrist_pose).fingertips(p.q, frame="world")
    for i, f in enumerate(("thumb", "index", "middle", "ring", "small")):
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"h0_{f}_tip")
        assert np.allclose(d.site_xpos[site] * 1000, tips[i], atol=1e-6)
    obj = p.grasp_object
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    assert m.body_mass[body] == pytest.approx(obj.mass * 1e-3)
    assert np.sort(m.body_inertia[body]) == pytest.approx(
        np.sort(np.linalg.eigvalsh(obj.inertia * 1e-9)), rel=1e-6)
    assert np.allclose(d.xpos[body] * 1000, obj.initial_position + obj.center_of_mass)
    # every joint's servo aims at the plan's angle (the squeeze is a torque: see below)
    assert np.allclose(m.actuator_user[:, 0], p.q)
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == 10.0
    # MuJoCo's NoSlip post-processing against the soft contacts' creep inside the cones
    assert m.opt.noslip_iterations == 3


def test_the_squeeze_presses_every_contact_without_pushing_the_object():
    from handsym.grasp.assess import contact_set
    from handsym.grasp.physics import MIN_PRESS, squeeze_forces

    p = joystick_pull()
    cs = contact_set(p)
    F, how = squeeze_forces(p)
    assert "internal forces" in how
    # no net force or moment on the object (computed here, not by the LP's matrix)
    assert np.abs(F.sum(axis=0)).max() < 1e-6 * np.abs(F).sum()
    moment = np.cross(cs.points - cs.center, F).sum(axis=0)
    assert np.abs(moment).max() < 1e-6 * np.abs(F).sum() * 100.0
    fn = np.einsum("ki,ki->k", F, cs.normals)
    assert (fn >= MIN_PRESS - 1e-6).all()
    # inside the friction cones (μ = 0.5)
    ft = np.linalg.norm(F - fn[:, None] * cs.normals, axis=1)
    assert (ft <= 0.5 * fn + 1e-6).all()
    F0, how0 = squeeze_forces(p, 0.0)
    assert not F0.any() and how0 == "no squeeze"


def test_directions_and_bad_input():
    p = tray_plan()
    r = simulate(p, squeeze=0.0, directions=("task",), duration=0.1)
    assert [x.name for x in r.runs] == ["task"]
    with pytest.raises(ValueError, match="directions"):
        simulate(p, directions=("up",))
    with pytest.raises(ValueError, match="duration"):
        simulate(p, duration=-1.0)


def _summary(r):
    return [(x.name, x.held, x.drift_mm, x.drift_deg, len(x.keyframes)) for x in r.runs]


def test_the_runs_side_by_side_give_the_sequential_answer():
    p = tray_plan()
    one = simulate(p, squeeze=0.0, workers=1)
    two = simulate(p, squeeze=0.0, workers=2)
    held = [x.held for x in one.runs]
    assert held[0] and not all(held)  # the tray: some directions hold, some drop it
    assert _summary(two) == _summary(one) and two.held == one.held
    assert two.penetration_mm == one.penetration_mm
    # the planner's gate: the runs up to the first drop, in order, then nothing
    first = held.index(False)
    for w in (1, 2, 3):
        v = simulate(p, squeeze=0.0, workers=w, verdict_only=True)
        assert _summary(v) == _summary(one)[:first + 1] and not v.held
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="workers"):
            simulate(p, workers=bad)


@pytest.mark.slow
def test_the_verdicts_do_not_depend_on_the_timestep():
    p = tray_plan()
    a = simulate(p, squeeze=0.0, timestep=0.002)
    b = simulate(p, squeeze=0.0, timestep=0.001)
    assert [x.held for x in a.runs] == [x.held for x in b.runs]


def test_cli_simulate_json_and_rollout_figure(tmp_path, capsys):
    import json

    from handsym.cli import main

    out = tmp_path / "roll.png"
    assert main(["grasp", "joystick", "--task", "pull", "--json", "--simulate", "--rollout",
                 str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["quality"]["force_closure"] is True and d["quality"]["cone_edges"] == 4
    assert d["statics"]["feasible"] and d["statics"]["most_loaded"]["joint"]
    assert [r["name"] for r in d["physics"]["runs"]] == ["task", "+x", "-x", "+y", "-y", "+z",
                                                         "-z"]
    # a pull: the task's own load decides (the six directions are reported)
    assert d["physics"]["decisive"] == ["task"]
    assert d["physics"]["held"] == d["physics"]["runs"][0]["held"]
    assert out.stat().st_size > 10_000
    assert main(["grasp", "joystick", "--task", "pull", "--rollout", str(out)]) == 2
    assert "--simulate" in capsys.readouterr().err


def test_plan_verifies_by_default_and_says_when_it_could_not(monkeypatch):
    from handsym.grasp import physics

    p = plan(HAND, "joystick", "pull")
    assert p.physics is not None and p.verified is p.physics.held
    assert p.explanation.splitlines()[-1].startswith("physics: ")
    assert plan(HAND, "joystick", "pull", verify=False).verified is None

    def unavailable(*a, **k):
        raise physics.PhysicsUnavailable("no MuJoCo here")

    monkeypatch.setattr(physics, "simulate", unavailable)
    q = plan(HAND, "joystick", "pull")
    assert q.verified is None and q.physics is None
    assert "could not run (no MuJoCo here)" in q.explanation


def test_a_touch_holds_nothing_and_is_not_simulated():
    p = plan(HAND, "bottle", "touch")
    assert p.statics.feasible and "touch holds nothing" in p.statics.verdict
    assert np.allclose(p.forces, 0.0) and p.verified is None
    assert p.explanation.splitlines()[-1].startswith("physics: not checked")


@pytest.mark.slow
def test_a_mesh_part_is_collided_as_convex_pieces_not_its_hull(tmp_path, monkeypatch):
    import trimesh
    from scipy.spatial import Delaunay

    from handsym.grasp.mjscene import convex_pieces

    monkeypatch.setenv("HANDSYM_CACHE_DIR", str(tmp_path))
    ring = trimesh.creation.torus(major_radius=30.0, minor_radius=8.0, major_sections=24,
                                  minor_sections=12)
    pieces = convex_pieces(ring)
    hole = np.zeros((1, 3))  # the centre of the ring: inside its hull, outside the ring
    assert Delaunay(np.asarray(ring.vertices)).find_simplex(hole)[0] >= 0
    assert len(pieces) > 1 and all(Delaunay(V).find_simplex(hole)[0] < 0 for V in pieces)
    # every piece lies on the ring: its vertices within the tube (8 mm about the centre line)
    for V in pieces:
        tube = np.hypot(np.hypot(V[:, 0], V[:, 1]) - 30.0, V[:, 2])
        assert tube.max() < 8.0 + 0.5
    assert [p.tolist() for p in convex_pieces(ring)] == [p.tolist() for p in pieces]  # cached
    assert list(tmp_path.glob("convex/*.npz"))


def test_one_process_decomposes_a_mesh_the_others_read_its_file(tmp_path, monkeypatch):
    """Two processes (here: this test and a thread) needing the same decomposition on a cold
    cache: one holds the key's lock and decomposes, the other waits and reads its file."""
    import threading
    import time

    import trimesh

    coacd = pytest.importorskip("coacd")
    from handsym.backend_cache import key_lock
    from handsym.grasp import mjscene

    monkeypatch.setenv("HANDSYM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: pytest.fail("decomposed again"))
    box = trimesh.creation.box((10.0, 20.0, 30.0))
    key = mjscene._decomposition_key(box.vertices, box.faces)
    folder = tmp_path / "convex"
    folder.mkdir()
    made = np.arange(12.0).reshape(4, 3)  # the other process's pieces
    got = []
    with key_lock(folder, "convex", key):  # the other process is decomposing
        waiter = threading.Thread(target=lambda: got.append(mjscene.convex_pieces(box)))
        waiter.start()
        time.sleep(0.5)  # the waiter has found no file and waits for the lock
        assert not got
        np.savez(folder / f"{key}.npz", **{"0": made})
    waiter.join(30)
    assert len(got) == 1 and len(got[0]) == 1 and np.array_equal(got[0][0], made)


def test_the_palm_pad_spheres_touch_the_palmar_face_from_inside():
    from scipy.spatial import ConvexHull

    from handsym.grasp.mjscene import PALM_PAD_RADIUS, palm_pad_spheres

    body = HAND.body(np.zeros(25))
    hull = ConvexHull(body.palm_vertices)
    n = body.palm_pad.normal
    spheres = palm_pad_spheres(HAND)
    assert len(spheres) >= 4
    for c, r in spheres:
        assert r == PALM_PAD_RADIUS
        # the sphere's outermost point along the palmar normal lies on the hull's surface,
        # and the sphere stays inside the palm's slab (no facet's plane is crossed by it)
        top = c + r * n
        assert np.abs(hull.equations[:, :3] @ top + hull.equations[:, 3]).min() < 1e-6
        assert (hull.equations[:, :3] @ top + hull.equations[:, 3]).max() < 1e-6
    # in the scene: one sphere geom per pad sphere, on the wrist body
    p = joystick_pull()
    m = mujoco.MjModel.from_xml_string(scene_xml(p, [HAND], p.hand_grasps))
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(m.ngeom)]
    assert sum(n_.startswith("h0_palm_pad") for n_ in names) == len(spheres)


def test_pulls_pushes_and_hooks_resist_one_way():
    import dataclasses

    from handsym.grasp.assess import one_way

    door = plan(HAND, "door_handle", "pull", verify=False)
    p = joystick_pull()
    assert one_way(door) and one_way(p)  # a pull (hooked PL4, and a power grasp pulled)
    obj = load_object("bottle")
    bottle = dataclasses.replace(p, task="move", action="PG", grasp="move", grasp_object=obj)
    assert not one_way(bottle)
    hooked = dataclasses.replace(obj, grasps=MappingProxyType(
        {**obj.grasps, "move": dataclasses.replace(obj.grasps["move"], method="hook")}))
    assert one_way(dataclasses.replace(bottle, grasp_object=hooked))


def test_the_hand_carries_its_own_weight():
    """The scene's hand is weightless (mjscene.HAND_GRAVCOMP, as DexGraspNet's validator takes
    the hand's gravity away): with its servos off (as while the fingers close on the object)
    and the object far away, no joint moves under gravity along any axis; the same scene
    without the compensation lets the fingers fall (a control that the test can fail)."""
    import re

    p = plan(HAND, "ball", "touch", verify=False)
    obj = dataclasses.replace(p.grasp_object, initial_position=np.array([0.0, 0.0, 1000.0]))
    far = dataclasses.replace(p, grasp_object=obj)
    xml = scene_xml(far, [HAND], far.hand_grasps)

    def moved(xml, g):
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        d.qpos[:25] = far.hand_grasps[0].q
        m.actuator_gainprm[:, 0] = 0.0
        m.actuator_biasprm[:, 1] = 0.0
        m.opt.gravity[:] = g
        mujoco.mj_step(m, d, nstep=100)  # 0.2 s, the settle's length
        return np.degrees(np.abs(d.qpos[:25] - far.hand_grasps[0].q)).max()

    for g in 9.81 * np.vstack([np.eye(3), -np.eye(3)]):
        assert moved(xml, g) < 0.1, moved(xml, g)
    assert moved(re.sub(r' gravcomp="[^"]*"', "", xml), [0.0, 0.0, -9.81]) > 2.0


def test_rollout_figure_has_a_legend_and_no_negative_zero():
    # a synthetic rollout (the figure reads the runs' keyframes and the plan's object only)
    from types import SimpleNamespace

    from handsym.grasp.physics import Rollout, Run, plot_rollout

    T = np.eye(4)
    T[:3, 3] = (0.0, 0.0, -30.0)
    segs = np.array([[[60.0, 0.0, 40.0], [60.0, 0.0, 90.0]]])  # (k, 2, 3) capsule axes
    run = Run("-z", np.array([-9.81, -0.0, -1e-9]), False, 30.0, 0.0,
              keyframes=((0.0, np.eye(4), segs), (0.2, T, segs)))
    rollout = Rollout(False, (run,), 0.002, 2.0, 2.0, "")
    plan_ = SimpleNamespace(object="ball", task="hold", grasp_object=load_object("ball"))
    fig = plot_rollout(rollout, plan_)
    assert "load along [-1.0, 0.0, 0.0], world) -> dropped" in fig._suptitle.get_text()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["the hand's collision capsules (axes)", "the object's surface"]
    assert [ax.get_title() for ax in fig.axes] == ["t = 0.00 s\ndrift 0.0 mm",
                                                   "t = 0.20 s\ndrift 30.0 mm"]
