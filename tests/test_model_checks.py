"""HandModel validates itself, has a stable digest, and every cache of results is keyed by it
(issue 11, point 3)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from handsym import Hand, HandModel
from handsym.errors import ModelError

MODEL = HandModel.from_anthropometry()


def _with(**changes):
    return dataclasses.replace(MODEL, **changes)


def _params(finger, k, value):
    p = {f: np.array(v) for f, v in MODEL.parameters.items()}
    p[finger][k] = value
    return p


@pytest.mark.parametrize("changes, says", [
    (dict(joint_limits=np.zeros(3)), "joint_limits: expected shape (25, 2), got shape (3,)"),
    (dict(joint_limits=MODEL.joint_limits[:, ::-1]), "lower < upper"),
    (dict(joint_limits=np.where(np.eye(25, 2, dtype=bool), np.nan, MODEL.joint_limits)),
     "joint_limits: expected finite numbers"),
    (dict(neutral_posture=np.zeros(24)), "neutral_posture: expected shape (25,)"),
    (dict(neutral_posture=np.full(25, np.inf)), "neutral_posture: expected finite numbers"),
    (dict(hl=-190.0), "hl must be a positive"),
    (dict(hb=float("nan")), "hb must be a positive"),
    (dict(side="up"), "side 'up'"),
    (dict(parameters={f: v for f, v in MODEL.parameters.items() if f != "ring"}),
     "parameters: expected a mapping of the fingers"),
    (dict(parameters=_params("index", 4, np.nan)), "parameters['index']: expected finite"),
    (dict(parameters=_params("index", 0, 60.0)), "parameters['index'][:3]"),
    (dict(segment_lengths={**MODEL.segment_lengths, "small": {"distal": 10.0}}),
     "segment_lengths['small']"),
])
def test_replace_revalidates(changes, says):
    with pytest.raises(ModelError, match="HandModel") as e:
        _with(**changes)
    assert says in str(e.value)
    assert isinstance(e.value, ValueError)  # the built-in type it was before


def test_fields_are_read_only_copies():
    lim = np.array(MODEL.joint_limits)
    m = _with(joint_limits=lim)
    lim[0, 0] = -3.0  # the caller's array is not the model's
    assert m.joint_limits[0, 0] == MODEL.joint_limits[0, 0]
    with pytest.raises(ValueError):
        m.joint_limits[0, 0] = 1.0
    with pytest.raises(ValueError):
        m.parameters["index"][0] = 1.0


def test_digest_identifies_every_number():
    assert dataclasses.replace(MODEL).digest == MODEL.digest
    assert HandModel.from_anthropometry() == MODEL and len({MODEL, _with()}) == 1
    lim = np.array(MODEL.joint_limits)
    lim[24, 1] += 1e-9
    neutral = np.array(MODEL.neutral_posture)
    neutral[3] += 1e-9
    others = [_with(hl=190.5), _with(side="left"), _with(joint_limits=lim),
              _with(neutral_posture=neutral), _with(parameters=_params("small", 7, 1e-6)),
              HandModel.from_anthropometry(hb=91.0)]
    digests = {MODEL.digest, *(m.digest for m in others)}
    assert len(digests) == len(others) + 1
    assert all(len(d) == 64 and int(d, 16) >= 0 for d in digests)  # sha256 hex


def test_digest_does_not_depend_on_the_hash_seed():
    code = "from handsym.model import HandModel; print(HandModel.from_anthropometry(200).digest)"
    out = set()
    for seed in ("0", "1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out.add(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                               text=True, check=True, cwd=Path(__file__).parents[1]).stdout)
    assert out == {HandModel.from_anthropometry(200).digest + "\n"}


def _moved_index(model, dy=5.0):
    """The model with the index finger's base moved ``dy`` mm along y (one parameter)."""
    return dataclasses.replace(model, parameters=_params("index", 4, model.parameters["index"][4]
                                                         + dy))


def test_every_cache_sees_a_change_of_parameters():
    """Same hl, hb, preset, side and limits; only one parameter differs: no cached result may
    be reused (the grasp caches were keyed without the parameters)."""
    from handsym.grasp import ik as grasp_ik
    from handsym.grasp.synthesis import reach
    from handsym.ik.problem import problem

    a = Hand.from_model(MODEL)
    b = Hand.from_model(_moved_index(MODEL))
    assert (a.hl, a.hb, a.side, a.preset) == (b.hl, b.hb, b.side, b.preset)
    n = 6
    points = grasp_ik.cloud(a)[1][:200, 1] + 2.0  # the same points asked of both hands
    results = {}
    for h in (a, b):
        ws = h.workspace("index")
        results[h] = {
            "workspace surfaces": ws.surfaces(n, "all")[0],
            "posture cloud fingertips": grasp_ik.cloud(h)[1][:, 1],
            "reach voxels": reach._voxels(h, "index")[0],
            "reach depth": reach.reach_depth(h, "index", points),
            "ik problem origin": problem(h, "index", False).origin,
        }
    for what in results[a]:
        ra, rb = results[a][what], results[b][what]
        assert np.shape(ra) != np.shape(rb) or not np.array_equal(ra, rb), what
    # the moved base moves the surfaces by exactly that offset (an independent check)
    assert np.allclose(results[b]["workspace surfaces"] - results[a]["workspace surfaces"],
                       [0.0, 5.0, 0.0], equal_nan=True)
    assert a.workspace("index") is not b.workspace("index")
    assert Hand.from_model(MODEL).workspace("index") is a.workspace("index")  # shared by model


def test_caches_live_outside_the_hand():
    h = Hand.from_model(MODEL)
    before = set(vars(h))
    h.workspace("ring").surfaces(4)
    h.reachable("index", h.fingertip("index", h.neutral_posture))
    h.ik("index", h.fingertip("index", h.neutral_posture) + [0.0, 0.0, 200.0], method="newton")
    from handsym.grasp import ik as grasp_ik

    grasp_ik.cloud(h)
    assert set(vars(h)) == before


def test_workspace_refuses_limits_it_was_not_derived_at():
    lim = np.array(MODEL.joint_limits)
    lim[0] = [-lim[0, 1], -lim[0, 0]]  # the thumb CMC ab/ad range as Table 4.1 prints it
    h = Hand.from_model(_with(joint_limits=lim))
    ws = h.workspace("thumb")
    with pytest.raises(ModelError, match=r"thumb_cmc_abd 0\.\.60 deg, derived at -60\.\.0"):
        ws.counts()
    with pytest.raises(ModelError):
        ws.surfaces(4)
    ok, d = h.reachable("thumb", h.fingertip("thumb", h.neutral_posture))  # still works
    assert ok and d == 0.0
    assert len(h.workspace("index").singular_sets) == len(Hand().workspace("index").singular_sets)


def test_grasp_and_workspace_draw_from_one_posture_cloud_cache():
    """The grasp planner's cloud and a workspace's reach sample are both
    handsym.clouds.posture_cloud: one cache keyed by model digest, chain and size, so hands of
    one model share them; a finger's sample is its draws and the corners of its joint box."""
    import itertools

    from handsym.clouds import posture_cloud
    from handsym.grasp import ik as grasp_ik
    from handsym.workspace.reach import sample_cloud

    a, b = Hand.from_model(MODEL), Hand.from_model(MODEL)
    assert grasp_ik.cloud(a) is posture_cloud(b, "hand", 20000)
    Q, tips = cloud = sample_cloud(b.workspace("index"))
    assert cloud is posture_cloud(a, "index", 4096)
    lims = np.asarray(a.joint_limits)[list(a.finger_joints("index"))]
    assert Q.shape == (4096 + 2 ** len(lims), len(lims))
    assert ((Q >= lims[:, 0]) & (Q <= lims[:, 1])).all()
    assert {tuple(r) for r in Q[4096:]} == set(itertools.product(*lims))
    np.testing.assert_array_equal(tips, a.fingertip("index", Q))
    with pytest.raises(ValueError, match="chain"):
        posture_cloud(a, "wrist", 10)


def test_model_cache_is_an_lru_keyed_by_digest():
    from handsym.cache import ModelCache

    c = ModelCache("test", maxsize=2)
    calls = []

    def compute(x):
        calls.append(x)
        return x

    m2 = _moved_index(MODEL)
    assert c.get(MODEL, ("k",), lambda: compute(1)) == 1
    assert c.get(MODEL, ("k",), lambda: compute(2)) == 1  # cached
    assert c.get(m2, ("k",), lambda: compute(3)) == 3  # another model: computed
    c.get(MODEL, ("j",), lambda: compute(4))  # evicts the least recently used (MODEL, k)
    assert c.get(m2, ("k",), lambda: compute(5)) == 3
    assert c.get(MODEL, ("k",), lambda: compute(5)) == 5
    assert calls == [1, 3, 4, 5] and len(c) == 2
