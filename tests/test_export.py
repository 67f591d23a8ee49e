"""URDF and MJCF export, verified by the libraries that read the files.

Three readers (Pinocchio for URDF, MuJoCo for MJCF, yourdfpy for URDF) must place every
fingertip where :meth:`Hand.fingertips` does, to 1e-9 mm, on 1000 random postures of two hand
sizes and both sides, with the joints mapped by name. Each reader's test skips, saying why,
only when its package cannot be imported (they are in the ``test`` extra). A fourth check
needs no reader: it walks the URDF with the format's own rules (``origin`` = translation then
``Rz(yaw) Ry(pitch) Rx(roll)``, joint = rotation about ``axis``), written out here.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from handsym import Hand, export
from handsym.cli import main
from handsym.model import FINGER_NAMES, FINGERS, JOINT_NAMES

TOL_MM = 1e-9
N_POSTURES = 1000
SIZES = [(190.0, 90.0), (163.5, 72.25)]  # the thesis's default hand, and an odd small one
CASES = [(hl, hb, side) for hl, hb in SIZES for side in ("right", "left")]
CASE_IDS = [f"HL{hl:g}-HB{hb:g}-{side}" for hl, hb, side in CASES]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Both files of every case, written once: {(hl, hb, side): (urdf path, mjcf path)}."""
    d = tmp_path_factory.mktemp("export")
    out = {}
    for hl, hb, side in CASES:
        hand = Hand(hl, hb, side=side)
        stem = d / f"{side}_{hl:g}_{hb:g}"
        out[hl, hb, side] = (hand.to_urdf(stem.with_suffix(".urdf")),
                             hand.to_mjcf(stem.with_suffix(".xml")))
    return out


def postures(hand, seed=0):
    return hand.random_postures(N_POSTURES, rng=seed)


def reader(module: str):
    return pytest.importorskip(
        module, reason=f"{module} is not installed (optional: pip install 'handsym[test]')")


# --------------------------------------------------------------------------------------------
# The files themselves (no reader needed)
# --------------------------------------------------------------------------------------------

def _rpy_matrix(r, p, y):
    cr, sr, cp, sp_, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                               math.cos(y), math.sin(y))
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _axis_angle(u, q):
    u = np.asarray(u, dtype=float)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def urdf_fingertips_by_hand(text: str, q: np.ndarray) -> np.ndarray:
    """Fingertips (5, 3) in mm by walking the URDF with the format's rules."""
    root = ET.fromstring(text)
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}
    angle = dict(zip(JOINT_NAMES, q))

    def pose(link):
        if link not in joints:
            return np.eye(4)
        j = joints[link]
        o = j.find("origin")
        T = np.eye(4)
        T[:3, :3] = _rpy_matrix(*map(float, o.get("rpy").split()))
        T[:3, 3] = [float(v) for v in o.get("xyz").split()]
        if j.get("type") == "revolute":
            J = np.eye(4)
            J[:3, :3] = _axis_angle([float(v) for v in j.find("axis").get("xyz").split()],
                                    angle[j.get("name")])
            T = T @ J
        return pose(j.find("parent").get("link")) @ T

    return np.array([pose(f"{f}_tip")[:3, 3] for f in FINGER_NAMES]) * 1000.0


@pytest.mark.parametrize("hl,hb,side", CASES, ids=CASE_IDS)
def test_urdf_walked_by_its_own_rules_gives_the_fingertips(files, hl, hb, side):
    hand = Hand(hl, hb, side=side)
    text = files[hl, hb, side][0].read_text()
    Q = postures(hand, seed=1)[:100]  # pure-Python walk: a hundred postures suffice
    got = np.array([urdf_fingertips_by_hand(text, q) for q in Q])
    assert np.abs(got - hand.fingertips(Q)).max() < TOL_MM


@pytest.mark.parametrize("side", ["right", "left"])
def test_files_carry_the_joint_names_and_limits(files, side):
    hand = Hand(side=side)
    urdf_path, mjcf_path = files[190.0, 90.0, side]
    urdf = ET.parse(urdf_path).getroot()
    revolute = [j for j in urdf.iter("joint") if j.get("type") == "revolute"]
    assert [j.get("name") for j in revolute] == list(JOINT_NAMES)
    limits = [(float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
              for j in revolute]
    np.testing.assert_array_equal(limits, hand.joint_limits)  # repr round-trips exactly
    fixed = {j.get("name") for j in urdf.iter("joint") if j.get("type") == "fixed"}
    assert fixed == {f"{f}_{k}_joint" for f in FINGER_NAMES for k in ("base", "tip")}
    assert urdf.find("link").get("name") == "wrist"

    mjcf = ET.parse(mjcf_path).getroot()
    hinges = list(mjcf.iter("joint"))[1:]  # the first is the <default> one
    assert [j.get("name") for j in hinges] == list(JOINT_NAMES)
    np.testing.assert_array_equal([[float(v) for v in j.get("range").split()] for j in hinges],
                                  hand.joint_limits)
    assert mjcf.find("compiler").get("angle") == "radian"  # MJCF's default is degrees
    sites = list(mjcf.iter("site"))[1:]  # after the <default> one
    assert [s.get("name") for s in sites] == [f"{f}_tip" for f in FINGER_NAMES]


@pytest.mark.parametrize("side", ["right", "left"])
def test_capsules_span_the_segments(side):
    hand = Hand(side=side)
    diameter = 17.0
    urdf = ET.fromstring(export.urdf(hand.model, finger_diameter=diameter))
    mjcf = ET.fromstring(export.mjcf(hand.model, finger_diameter=diameter))
    mjcf_geoms = {g.get("name"): g for g in mjcf.iter("geom") if g.get("name")}
    for finger, chain in FINGERS.items():
        for segment in chain.segments:
            name = f"{finger}_{segment}"
            length_m = hand.model.segment_lengths[finger][segment] / 1000.0
            link = next(lk for lk in urdf.iter("link") if lk.get("name") == name)
            cylinder = link.find("collision/geometry/cylinder")
            assert float(cylinder.get("length")) == pytest.approx(length_m, rel=1e-15)
            assert float(cylinder.get("radius")) == pytest.approx(diameter / 2000.0)
            assert len(link.findall("collision")) == 3  # cylinder + two end spheres
            # The cylinder (along its own z) spans the link origin to (+-length, 0, 0).
            o = link.find("collision/origin")
            c = np.array(o.get("xyz").split(), dtype=float)
            u = _rpy_matrix(*map(float, o.get("rpy").split()))[:, 2]
            ends = sorted([tuple(c - u * length_m / 2), tuple(c + u * length_m / 2)])
            sign = 1.0 if side == "right" else -1.0
            np.testing.assert_allclose(ends, sorted([(0, 0, 0), (sign * length_m, 0, 0)]),
                                       atol=1e-15)
            fromto = np.array(mjcf_geoms[name].get("fromto").split(), dtype=float)
            assert np.linalg.norm(fromto[3:] - fromto[:3]) == pytest.approx(length_m,
                                                                              rel=1e-15)
            # The capsule runs along the link's x axis: +x on the right, -x on the left.
            assert np.sign(fromto[3]) == (1.0 if side == "right" else -1.0)


@pytest.mark.parametrize("side", ["right", "left"])
def test_default_geometry_is_the_body(side, tmp_path):
    """Without finger_diameter the files carry handsym.body's shapes: each segment's capsule
    with its radius and end points as Hand.body(q) poses them, the fixed metacarpals, the palm."""
    hand = Hand(hb=80.0, side=side)
    mjcf_text = export.mjcf(hand.model)
    mjcf = ET.fromstring(mjcf_text)
    geoms = {g.get("name"): g for g in mjcf.iter("geom") if g.get("name")}
    body = hand.body(np.zeros(len(JOINT_NAMES)))
    for c in body.capsules:
        assert float(geoms[c.name].get("size")) == pytest.approx(c.r0 / 1000.0, rel=1e-12)
    assert geoms["palm"].get("type") == "mesh"
    assert float(geoms["index_metacarpal"].get("size")) == pytest.approx(
        body.capsule("index_metacarpal").r0 / 1000.0)
    # MuJoCo poses the capsules where Hand.body does (q = 0): the geoms' end points
    mujoco = reader("mujoco")
    m = mujoco.MjModel.from_xml_string(mjcf_text)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for c in body.capsules:
        g = m.geom(c.name)
        centre = d.geom_xpos[g.id] * 1000.0
        axis = d.geom_xmat[g.id].reshape(3, 3)[:, 2]
        half = m.geom_size[g.id][1] * 1000.0
        ends = sorted([tuple(np.round(centre - half * axis, 6)),
                       tuple(np.round(centre + half * axis, 6))])
        np.testing.assert_allclose(ends, sorted([tuple(np.round(c.p0, 6)),
                                                 tuple(np.round(c.p1, 6))]), atol=1e-6)
    # the palm export computes from the model is the palm Hand.body poses, in metres
    np.testing.assert_array_equal(export.palm_vertices(hand.model), body.palm_vertices / 1000.0)
    # the palm's hull in MuJoCo has the volume of the body's palm
    palm_volume = body.palm_mesh().volume / 1e9
    urdf = ET.fromstring(export.urdf(hand.model, palm_file="p.stl"))
    link = next(lk for lk in urdf.iter("link") if lk.get("name") == "index_distal")
    r = float(link.find("collision/geometry/sphere").get("radius"))
    assert r == pytest.approx(body.capsule("index_distal").r0 / 1000.0, rel=1e-12)
    assert urdf.find("link/collision/geometry/mesh").get("filename") == "p.stl"
    path = hand.to_urdf(tmp_path / "h.urdf")
    import trimesh

    palm = trimesh.load(tmp_path / "h.urdf.palm.stl")
    # STL stores float32 coordinates: about 1e-7 of relative precision
    assert palm.is_watertight and palm.volume == pytest.approx(palm_volume, rel=1e-6)
    assert path.read_text() == export.urdf(hand.model, palm_file="h.urdf.palm.stl")


def test_export_depends_on_the_model_not_on_hand():
    """The exporters take a HandModel and evaluate it through handsym.functions: writing both
    formats (the palm's mesh included) imports no handsym.hand (issue 10, point 5)."""
    code = ("import sys; from handsym import export; from handsym.model import HandModel; "
            "m = HandModel.from_anthropometry(190.0, 90.0, side='left'); "
            "export.mjcf(m); export.urdf(m, palm_file='p.stl'); export.palm_stl(m); "
            "assert 'handsym.hand' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_output_is_deterministic(tmp_path):
    a, b = Hand(side="left").to_urdf(tmp_path / "a.urdf"), Hand(side="left").to_urdf(
        tmp_path / "b.urdf")
    assert a.read_text().replace("a.urdf.palm", "b.urdf.palm") == b.read_text()
    assert (tmp_path / "a.urdf.palm.stl").read_bytes() == (tmp_path / "b.urdf.palm.stl"
                                                           ).read_bytes()
    assert export.mjcf(Hand().model) == export.mjcf(Hand().model)
    assert export.urdf(Hand(191).model) != export.urdf(Hand(190).model)


@pytest.mark.parametrize("seed", range(5))
def test_rpy_and_quaternion_reproduce_the_rotation(seed):
    rng = np.random.default_rng(seed)
    A = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R = A * np.sign(np.linalg.det(A))
    cases = [R, _rpy_matrix(0.3, math.pi / 2, -1.1), _rpy_matrix(-0.2, -math.pi / 2, 0.4),
             _rpy_matrix(math.pi, 0, 0), np.diag([-1.0, -1.0, 1.0]), np.diag([1.0, -1.0, -1.0])]
    for M in cases:
        np.testing.assert_allclose(_rpy_matrix(*export.rpy(M)), M, atol=1e-12)
        w, x, y, z = export.quaternion(M)
        v = np.array([x, y, z])
        Rq = (w * w - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * w * np.array(
            [[0, -z, y], [z, 0, -x], [-y, x, 0]])
        np.testing.assert_allclose(Rq, M, atol=1e-12)


@pytest.mark.parametrize("bad", [0, -3.0, float("nan"), "thick", True])
def test_bad_finger_diameter_is_named(tmp_path, bad):
    with pytest.raises(ValueError, match="finger_diameter"):
        Hand().to_urdf(tmp_path / "h.urdf", finger_diameter=bad)


def test_missing_folder_and_bad_wrist_pose_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        Hand().to_mjcf(tmp_path / "no" / "h.xml")
    with pytest.raises(ValueError, match="wrist_pose"):
        export.mjcf(Hand().model, wrist_pose=np.diag([-1.0, 1, 1, 1]))  # a mirror


def test_cli_export_writes_both_formats(tmp_path, capsys):
    u, m = tmp_path / "h.urdf", tmp_path / "h.xml"
    assert main(["export", "urdf", "--hl", "200", "--hb", "95", "--side", "left",
                 "-o", str(u)]) == 0
    assert main(["export", "mjcf", "-o", str(m), "--finger-diameter", "15"]) == 0
    assert u.read_text() == export.urdf(Hand(200, 95, side="left").model,
                                        palm_file="h.urdf.palm.stl")
    assert m.read_text() == export.mjcf(Hand().model, finger_diameter=15)
    assert "wrote" in capsys.readouterr().out
    assert main(["export", "mjcf", "-o", str(tmp_path / "no" / "h.xml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["export", "sdf", "-o", str(u)])


# --------------------------------------------------------------------------------------------
# The readers
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("hl,hb,side", CASES, ids=CASE_IDS)
def test_pinocchio_agrees(files, hl, hb, side, capfd):
    pin = reader("pinocchio")
    hand = Hand(hl, hb, side=side)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = pin.buildModelFromUrdf(str(files[hl, hb, side][0]))
        geometry = pin.buildGeomFromUrdf(model, str(files[hl, hb, side][0]),
                                         pin.GeometryType.COLLISION,
                                         package_dirs=[str(files[hl, hb, side][0].parent)])
    assert capfd.readouterr() == ("", ""), "Pinocchio printed while loading"
    n_segments = sum(len(c.segments) for c in FINGERS.values())
    n_knuckles = len(JOINT_NAMES) - n_segments
    # each segment a cylinder and two balls, a ball per knuckle, the index and middle
    # metacarpals likewise, and the palm's mesh
    assert geometry.ngeoms == 3 * n_segments + n_knuckles + 3 * 2 + 1
    data = model.createData()
    # Pinocchio orders its configuration depth-first by its own rules: map by name.
    idx_q = [model.joints[model.getJointId(n)].idx_q for n in JOINT_NAMES]
    assert model.nq == len(JOINT_NAMES)
    np.testing.assert_array_equal(model.lowerPositionLimit[idx_q], hand.joint_limits[:, 0])
    np.testing.assert_array_equal(model.upperPositionLimit[idx_q], hand.joint_limits[:, 1])
    tip_ids = [model.getFrameId(f"{f}_tip") for f in FINGER_NAMES]
    Q = postures(hand)
    tips, tip_R, joint_origins = [], [], []
    for q in Q:
        qp = np.zeros(model.nq)
        qp[idx_q] = q
        pin.framesForwardKinematics(model, data, qp)
        tips.append([data.oMf[i].translation * 1000.0 for i in tip_ids])
        tip_R.append([data.oMf[i].rotation.copy() for i in tip_ids])
        joint_origins.append([data.oMi[model.getJointId(n)].translation * 1000.0
                              for n in JOINT_NAMES])
    dev = np.abs(np.array(tips) - hand.fingertips(Q)).max()
    print(f"Pinocchio {pin.__version__}, HL {hl:g} HB {hb:g} {side}: max |tip - handsym| = "
          f"{dev:.3g} mm over {len(Q)} postures")
    assert dev < TOL_MM
    # The tip frames' orientations and every joint's origin match handsym's frames too.
    frames = hand.frames(Q)
    want_R = np.stack([frames[f][:, -1, :3, :3] for f in FINGER_NAMES], axis=1)
    assert np.abs(np.array(tip_R) - want_R).max() < 1e-12
    # frames[f] = D-H frames 0..n (0 = base): joint k sits at D-H frame k-1.
    want_o = np.concatenate([frames[f][:, :-1, :3, 3] for f in FINGER_NAMES], axis=1)
    assert np.abs(np.array(joint_origins) - want_o).max() < TOL_MM


@pytest.mark.parametrize("hl,hb,side", CASES, ids=CASE_IDS)
def test_mujoco_agrees(files, hl, hb, side, capfd):
    mujoco = reader("mujoco")
    pose = np.eye(4)
    pose[:3, :3] = np.linalg.qr(np.random.default_rng(7).normal(size=(3, 3)))[0]
    pose[:3, :3] *= np.linalg.det(pose[:3, :3])
    pose[:3, 3] = (120.0, -35.5, 410.25)
    hand = Hand(hl, hb, side=side, wrist_pose=pose)  # MJCF places the wrist in the world
    path = hand.to_mjcf(files[hl, hb, side][1].with_name(f"posed_{side}_{hl:g}.xml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = mujoco.MjModel.from_xml_path(str(path))
    assert capfd.readouterr() == ("", ""), "MuJoCo printed while loading"
    # Nothing in the model may move a joint away from the angle it is given.
    assert not model.dof_armature.any() and not model.dof_damping.any()
    assert not model.jnt_stiffness.any() and not model.qpos0.any()
    data = mujoco.MjData(model)
    adr = [model.joint(n).qposadr[0] for n in JOINT_NAMES]
    np.testing.assert_array_equal(model.jnt_range[[model.joint(n).id for n in JOINT_NAMES]],
                                  hand.joint_limits)
    sites = [model.site(f"{f}_tip").id for f in FINGER_NAMES]
    Q = postures(hand, seed=2)
    tips, tip_R = [], []
    for q in Q:
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        tips.append(data.site_xpos[sites] * 1000.0)
        tip_R.append(data.site_xmat[sites].reshape(-1, 3, 3))
    dev = np.abs(np.array(tips) - hand.fingertips(Q, frame="world")).max()
    print(f"MuJoCo {mujoco.__version__}, HL {hl:g} HB {hb:g} {side}: max |tip - handsym| = "
          f"{dev:.3g} mm over {len(Q)} postures")
    assert dev < TOL_MM
    frames = hand.frames(Q, frame="world")
    want_R = np.stack([frames[f][:, -1, :3, :3] for f in FINGER_NAMES], axis=1)
    assert np.abs(np.array(tip_R) - want_R).max() < 1e-9  # MuJoCo stores quaternions


@pytest.mark.slow
@pytest.mark.parametrize("hl,hb,side", CASES, ids=CASE_IDS)
def test_yourdfpy_agrees(files, hl, hb, side, caplog):
    yourdfpy = reader("yourdfpy")
    hand = Hand(hl, hb, side=side)
    with warnings.catch_warnings(), caplog.at_level("WARNING"):
        warnings.simplefilter("error")
        robot = yourdfpy.URDF.load(str(files[hl, hb, side][0]), load_meshes=False,
                                   build_collision_scene_graph=False)
        assert robot.validate()
    assert not caplog.records, [r.getMessage() for r in caplog.records]
    assert sorted(robot.actuated_joint_names) == sorted(JOINT_NAMES)
    Q = postures(hand, seed=3)
    tips = []
    for q in Q:
        robot.update_cfg(dict(zip(JOINT_NAMES, q)))
        tips.append([robot.get_transform(f"{f}_tip", "wrist")[:3, 3] * 1000.0
                     for f in FINGER_NAMES])
    dev = np.abs(np.array(tips) - hand.fingertips(Q)).max()
    print(f"yourdfpy {yourdfpy.__version__}, HL {hl:g} HB {hb:g} {side}: max |tip - handsym| "
          f"= {dev:.3g} mm over {len(Q)} postures")
    assert dev < TOL_MM


def test_demo_step_writes_both_files(tmp_path):
    from handsym.cli.demo import STEPS

    step = dict(STEPS)["export URDF and MJCF"]
    hand = Hand(side="left")
    step(hand, tmp_path)
    assert (tmp_path / "hand.urdf").read_text() == export.urdf(
        hand.model, palm_file="hand.urdf.palm.stl")
    assert (tmp_path / "hand.urdf.palm.stl").read_bytes() == export.palm_stl(hand.model)
    assert (tmp_path / "hand.xml").read_text() == export.mjcf(hand.model)


def test_mjcf_simulates(files):
    """The MJCF is a usable simulation model: positive masses, finite states under gravity."""
    mujoco = reader("mujoco")
    model = mujoco.MjModel.from_xml_path(str(files[190.0, 90.0, "left"][1]))
    assert (model.body_mass[model.jnt_bodyid] > 0).all()
    data = mujoco.MjData(model)
    data.qpos[:] = Hand(side="left").neutral_posture[
        [JOINT_NAMES.index(model.joint(i).name) for i in range(model.njnt)]]
    mujoco.mj_step(model, data, nstep=200)
    assert np.isfinite(data.qpos).all() and data.time > 0
    assert data.ncon == 0  # the hand does not collide with itself
    # ... but it does touch the scene: a floor (default contype/conaffinity) through the palm.
    text = Path(files[190.0, 90.0, "left"][1]).read_text().replace(
        "<worldbody>", '<worldbody>\n<geom name="floor" type="plane" size="1 1 0.1"/>')
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # q = 0: the straight fingers lie in the plane z = 0
    assert data.ncon > 0
