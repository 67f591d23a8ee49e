"""The compiled Newton loop (handsym.ik.compiled, handsym.ik.fast) against the CasADi path."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from handsym.hand import Hand
from handsym.ik import IKBatchResult, compiled
from handsym.model import FINGER_NAMES


@pytest.fixture(scope="module")
def hand():
    return Hand(190.0, 90.0)


def _targets(hand, finger, seed):
    """Round trips (random in-limit postures and corners of the joint box), provably
    unreachable points and points behind the palm (out of reach, not provably so)."""
    idx = list(hand.finger_joints(finger))
    lim = hand.joint_limits[idx]
    Q = hand.random_postures(12, rng=seed)
    corners = np.tile(hand.neutral_posture, (4, 1))
    for k in range(4):  # every joint at a limit, alternating
        corners[k, idx] = np.where((np.arange(len(idx)) + k) % 2, lim[:, 0], lim[:, 1])
    reach_T = hand.fingertip(finger, np.vstack([Q, corners]))
    origin = hand.base_transform(finger)[:3, 3]
    tip0 = hand.fingertip(finger, hand.neutral_posture)
    back = hand.base_transform(finger)[:3, :3] @ np.array([0.0, -1.0, 0.0])
    out_T = np.array([origin + 3.0 * (tip0 - origin), origin + 40.0 * back, origin])
    return reach_T, out_T


def _fk_distance(hand, finger, q, t):
    Q = hand.neutral_posture.copy()
    Q[list(hand.finger_joints(finger))] = q
    return np.linalg.norm(hand.fingertips(Q)[FINGER_NAMES.index(finger)] - t)


@pytest.mark.parametrize("coupled", [False, True])
@pytest.mark.parametrize("finger", FINGER_NAMES)
def test_compiled_matches_casadi_path(hand, finger, coupled):
    """Same statuses, angles to 1e-9 rad, iterations equal; round trips all succeed (checked by
    forward kinematics here), out-of-reach targets never do, joints stay within limits."""
    reach_T, out_T = _targets(hand, finger, [7, FINGER_NAMES.index(finger), coupled])
    T = np.vstack([reach_T, out_T])
    c = hand.ik(finger, T, method="newton", coupled=coupled, backend="compiled")
    v = hand.ik(finger, T, method="newton", coupled=coupled, backend="vm")
    assert c.status == v.status
    assert np.array_equal(c.iterations, v.iterations)
    np.testing.assert_allclose(c.q, v.q, atol=1e-9)
    np.testing.assert_allclose(c.distance, v.distance, atol=1e-9)
    lim = hand.joint_limits[list(hand.finger_joints(finger))]
    assert np.all(c.q >= lim[:, 0]) and np.all(c.q <= lim[:, 1])
    n = len(reach_T)
    if not coupled:  # a coupled finger cannot reach every posture of the free one
        assert c.success[:n].all(), [str(r) for r in c if not r.success]
    for r, t in zip(c, T):
        d = _fk_distance(hand, finger, r.q, t)
        assert np.isclose(r.distance, d, atol=1e-12)
        assert r.success == (d <= 1e-6)
    assert not c.success[n:].any()
    assert set(c.status[n:]) <= {"unreachable", "max_iterations"}


@pytest.mark.parametrize("method", ["newton", "ipopt"])
@pytest.mark.parametrize("finger", FINGER_NAMES)
def test_one_target_fast_path_is_the_general_path(hand, finger, method):
    """A (3,) float64 target takes the one-target path; a list takes the general one: the
    same result, field by field."""
    reach_T, out_T = _targets(hand, finger, [8, FINGER_NAMES.index(finger)])
    for t in [*reach_T[:3], *out_T]:
        a = hand.ik(finger, t, method=method)
        b = hand.ik(finger, t.tolist(), method=method)
        assert (a.status, a.success, a.iterations, a.message) == \
            (b.status, b.success, b.iterations, b.message)
        np.testing.assert_allclose(a.q, b.q, atol=1e-12)
        np.testing.assert_allclose(a.fingertip, b.fingertip, atol=1e-12)
        assert abs(a.distance - b.distance) <= 1e-12
        assert not a.q.flags.writeable


def test_batch_result_columns(hand):
    T = np.vstack(_targets(hand, "index", [9]))
    b = hand.ik("index", T, method="newton")
    assert isinstance(b, IKBatchResult) and len(b) == len(T)
    rows = list(b)
    assert [r.status for r in rows] == list(b.status)
    assert np.array_equal(np.array([r.q for r in rows]), b.q)
    assert np.array_equal(np.array([r.distance for r in rows]), b.distance)
    assert b[-1].status == rows[-1].status and b[3].iterations == rows[3].iterations
    with pytest.raises(IndexError):
        b[len(T)]
    assert b.success.sum() == len(T) - 3
    c = pickle.loads(pickle.dumps(b))  # e.g. between Dask workers
    assert c.status == b.status and np.array_equal(c.q, b.q) and c[2].message == b[2].message


def test_backend_choice(hand):
    assert compiled.kernel("index", False, "vm") is None
    kern = compiled.kernel("index", False, "compiled")
    with pytest.raises(ValueError, match="C-contiguous float64"):
        kern.run_rows(np.zeros((2, kern.nx + 1))[:, ::2])  # C reads raw memory: refused
    with pytest.raises(ValueError, match="backend"):
        hand.ik("index", hand.fingertip("index", hand.neutral_posture), method="newton",
                backend="gpu")


def test_without_a_compiler_auto_falls_back(hand, fresh_cache, monkeypatch):
    from handsym.backend import CompileError

    t = Hand(190.0, 90.0, backend="vm").fingertip("middle", hand.random_postures(1, rng=3))
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.warns(RuntimeWarning, match="Newton loop unavailable"):
        r = hand.ik("middle", t, method="newton", backend="auto")
    assert r.success and r.distance <= 1e-6
    with pytest.raises(CompileError, match="CC"):
        hand.ik("middle", t, method="newton", backend="compiled")


@pytest.mark.parametrize("finger", ["index", "middle"])
def test_coupled_roots_batch_is_one_by_one(hand, finger):
    """The coupled reduced system solved for a batch at once (the bisection vectorised over
    targets) gives each target's roots as solving it alone does, and they are on target."""
    from handsym.ik.closed_form import _abd_from_local, _coupled_roots_many, coupled_closed_form
    from handsym.ik.frames import to_base_frame

    Q = hand.random_postures(12, rng=[11, finger == "index"])
    T = hand.fingertip(finger, Q)
    idx = list(hand.finger_joints(finger))
    lim = hand.joint_limits[idx]
    D = to_base_frame(hand, finger, T)
    many = _coupled_roots_many(hand, finger, D, _abd_from_local(finger, D, lim[0]), lim)
    found = 0
    for t, sols in zip(T, many):
        one = coupled_closed_form(hand, finger, t)
        # the same roots; the vectorised and the one-point evaluation may differ in the last bit
        # (a few 1e-16 rad seen on one machine, none on another)
        assert sols.shape == one.shape
        np.testing.assert_allclose(sols, one, rtol=0, atol=1e-12)
        for q in sols:
            assert _fk_distance(hand, finger, q, t) < 1e-6
            found += 1
    assert found >= 1
