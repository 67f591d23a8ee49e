"""docs/export.md: its snippets run, and its coupling elements (URDF ``<mimic>``, MJCF
``<equality>``) say what ``COUPLINGS`` says, checked in the readers that load them.

The files themselves and the readers' agreement with ``Hand`` are in tests/test_export.py.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from handsym import Hand, export
from handsym.model import COUPLINGS, FINGER_NAMES, JOINT_NAMES

TOL_MM = 1e-9
N_POSTURES = 1000  # drawn as tests/test_export.py draws them (the first rows are used)


def reader(module: str):
    return pytest.importorskip(
        module, reason=f"{module} is not installed (optional: pip install 'handsym[test]')")


DOC = Path(__file__).resolve().parents[1] / "docs" / "export.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", DOC.read_text(), flags=re.S)


def _doc_mimics() -> dict[str, ET.Element]:
    """{dependent joint: <mimic>} from the URDF snippet (the joint is named in the comment)."""
    block = next(b for b in _blocks("xml") if "<mimic" in b)
    pairs = re.findall(r"(<mimic [^>]*/>)\s*<!-- in (\w+) -->", block)
    return {dep: ET.fromstring(el) for el, dep in pairs}


def _doc_equality() -> str:
    return next(b for b in _blocks("xml") if "<equality>" in b)


def _coupled(hand, Q):
    """Postures with every coupling of COUPLINGS applied (independent joints as given)."""
    Q = np.array(Q)
    for c in COUPLINGS:
        Q[:, JOINT_NAMES.index(c.dependent)] = c(Q[:, JOINT_NAMES.index(c.independent)])
    return Q


def test_doc_coupling_snippets_match_the_model():
    mimics = _doc_mimics()
    assert sorted(mimics) == sorted(c.dependent for c in COUPLINGS)
    equality = ET.fromstring(_doc_equality())
    eq = {e.get("joint1"): e for e in equality}
    for c in COUPLINGS:
        m = mimics[c.dependent]
        assert m.get("joint") == c.independent
        assert float(m.get("multiplier")) == c.gain
        assert float(m.get("offset")) == -c.gain * c.offset
        e = eq[c.dependent]
        assert e.get("joint2") == c.independent
        assert [float(v) for v in e.get("polycoef").split()] == [-c.gain * c.offset, c.gain,
                                                                 0, 0, 0]


def test_doc_snippets_run(tmp_path, monkeypatch):
    for module in ("pinocchio", "mujoco", "yourdfpy"):
        reader(module)
    monkeypatch.chdir(tmp_path)
    exec(compile("\n".join(_blocks("python")), str(DOC), "exec"), {})
    assert (tmp_path / "hand.urdf").is_file() and (tmp_path / "hand.xml").is_file()


def _urdf_with_mimics(hand) -> str:
    root = ET.fromstring(export.urdf(hand.model))
    mimics = _doc_mimics()
    for j in root.iter("joint"):
        if j.get("name") in mimics:
            j.append(mimics[j.get("name")])
    return ET.tostring(root, "unicode")


@pytest.mark.parametrize("side", ["right", "left"])
def test_doc_mimics_reproduce_the_couplings_in_yourdfpy(tmp_path, side):
    yourdfpy = reader("yourdfpy")
    hand = Hand(side=side)
    path = tmp_path / "coupled.urdf"
    path.write_text(_urdf_with_mimics(hand))
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    free = [n for n in JOINT_NAMES if n not in {c.dependent for c in COUPLINGS}]
    assert sorted(robot.actuated_joint_names) == sorted(free)
    Q = _coupled(hand, hand.random_postures(N_POSTURES, rng=4)[:100])
    tips = []
    for q in Q:
        robot.update_cfg({n: v for n, v in zip(JOINT_NAMES, q) if n in free})
        tips.append([robot.get_transform(f"{f}_tip", "wrist")[:3, 3] * 1000.0
                     for f in FINGER_NAMES])
    assert np.abs(np.array(tips) - hand.fingertips(Q)).max() < TOL_MM


def test_doc_mimics_reproduce_the_couplings_in_pinocchio(tmp_path):
    pin = reader("pinocchio")
    hand = Hand()
    path = tmp_path / "coupled.urdf"
    path.write_text(_urdf_with_mimics(hand))
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    data = model.createData()
    free = [n for n in JOINT_NAMES if n not in {c.dependent for c in COUPLINGS}]
    assert model.nq == len(free)
    idx = [model.joints[model.getJointId(n)].idx_q for n in free]
    Q = _coupled(hand, hand.random_postures(N_POSTURES, rng=5)[:100])
    tips = []
    for q in Q:
        qp = np.zeros(model.nq)
        qp[idx] = [v for n, v in zip(JOINT_NAMES, q) if n in free]
        pin.framesForwardKinematics(model, data, qp)
        tips.append([data.oMf[model.getFrameId(f"{f}_tip")].translation * 1000.0
                     for f in FINGER_NAMES])
    assert np.abs(np.array(tips) - hand.fingertips(Q)).max() < TOL_MM


def test_doc_equality_is_satisfied_by_coupled_postures_in_mujoco():
    mujoco = reader("mujoco")
    hand = Hand()
    text = export.mjcf(hand.model).replace("</worldbody>", "</worldbody>\n" + _doc_equality())
    model = mujoco.MjModel.from_xml_string(text)
    assert model.neq == len(COUPLINGS)
    data = mujoco.MjData(model)
    adr = [model.joint(n).qposadr[0] for n in JOINT_NAMES]
    q = hand.random_postures(N_POSTURES, rng=6)[0]
    for Q, violated in ((_coupled(hand, [q])[0], False), (q, True)):
        data.qpos[adr] = Q
        mujoco.mj_forward(model, data)
        eq_rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        residual = data.efc_pos[eq_rows]
        want = [Q[JOINT_NAMES.index(c.dependent)] - c(Q[JOINT_NAMES.index(c.independent)])
                for c in COUPLINGS]
        np.testing.assert_allclose(residual, want, atol=1e-12)
        assert (np.abs(residual).max() > 1e-3) == violated

