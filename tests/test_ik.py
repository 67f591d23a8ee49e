"""Inverse kinematics: round trips, unreachable targets, couplings, frames, the contract."""

from __future__ import annotations

import numpy as np
import pytest

from handsym.hand import Hand
from handsym.ik import IKBatchResult, IKResult
from handsym.model import FINGER_NAMES

METHODS = ("ipopt", "newton")


@pytest.fixture(scope="module")
def hand():
    return Hand(190.0, 90.0)


def _in_limits(hand, finger, q):
    lim = hand.joint_limits[list(hand.finger_joints(finger))]
    return bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("finger", FINGER_NAMES)
def test_round_trip(hand, finger, method):
    """Random in-limit posture -> fingertip -> IK -> fingertip, to 1e-6 mm, within limits."""
    Q = hand.random_postures(25, rng=hash((finger, method)) % 2**32)
    T = hand.fingertip(finger, Q)
    batch = hand.ik(finger, T, method=method)
    assert isinstance(batch, IKBatchResult) and len(batch) == 25
    for k, r in enumerate(batch):
        assert r.success, str(r)
        assert r.status == "converged"
        assert _in_limits(hand, finger, r.q)
        # independent check: forward kinematics of the returned angles
        q = hand.neutral_posture.copy()
        q[list(hand.finger_joints(finger))] = r.q
        tip = hand.fingertips(q)[FINGER_NAMES.index(finger)]
        assert np.linalg.norm(tip - T[k]) <= 1e-6
        assert np.isclose(r.distance, np.linalg.norm(tip - T[k]), atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("finger", FINGER_NAMES)
def test_unreachable_never_succeeds(hand, finger, method):
    origin = hand.base_transform(finger)[:3, 3]
    tip0 = hand.fingertip(finger, hand.neutral_posture)
    back = hand.base_transform(finger)[:3, :3] @ np.array([0.0, -1.0, 0.0])
    targets = np.array([
        origin + 10.0 * (tip0 - origin),  # beyond full reach
        origin + 40.0 * back,  # behind the palm, toward the wrist
        [0.0, 0.0, 0.0],  # the wrist origin
        origin + [0.0, 0.0, 60.0],  # dorsal: fingers cannot hyper-extend that far
    ])
    batch = hand.ik(finger, targets, method=method)
    for r, t in zip(batch, targets):
        assert not r.success
        assert r.status in ("unreachable", "max_iterations")
        assert r.distance > 1e-3
        assert _in_limits(hand, finger, r.q)
        # the reported distance is that of the returned posture
        q = hand.neutral_posture.copy()
        q[list(hand.finger_joints(finger))] = r.q
        assert np.isclose(np.linalg.norm(hand.fingertip(finger, q) - t), r.distance)


def test_nan_target_is_an_error(hand):
    with pytest.raises(ValueError, match="target must be finite"):
        hand.ik("index", [np.nan, 100.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        hand.ik("index", [1.0, 2.0])
    with pytest.raises(ValueError, match="unknown method"):
        hand.ik("index", [0.0, 150.0, -50.0], method="bfgs")
    with pytest.raises(ValueError, match="unknown finger"):
        hand.ik("thumbs", [0.0, 150.0, -50.0])


def test_single_result_fields(hand):
    q = hand.neutral_posture
    t = hand.fingertip("index", q)
    r = hand.ik("index", t)
    assert isinstance(r, IKResult)
    assert r.q.shape == (4,) and r.iterations > 0
    assert r.success and r.distance <= 1e-6 and np.allclose(r.fingertip, t, atol=1e-6)
