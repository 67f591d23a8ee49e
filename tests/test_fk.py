"""Forward kinematics against an independent plain-numpy implementation written from SPEC §2-4.

Nothing here reads handsym.model's numbers: the D-H tables, the anthropometry and the base
transforms are typed in again from the specification, so a slip in either copy shows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsym import Hand

PI2 = math.pi / 2


def dh(theta, a, alpha, d=0.0):
    """SPEC §3 link transform, vectorised over theta (N,) -> (N, 4, 4)."""
    theta = np.asarray(theta, dtype=float)
    ct, st_ = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    A = np.zeros(theta.shape + (4, 4))
    A[..., 0, :] = np.stack([ct, -ca * st_, sa * st_, a * ct], -1)
    A[..., 1, :] = np.stack([st_, ca * ct, -sa * ct, a * st_], -1)
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = sa, ca, d
    A[..., 3, 3] = 1.0
    return A


def spec_lengths(hl, hb):
    """SPEC §2 (Tables 3.1, 3.2)."""
    return {
        "thumb": [0.251 * hl, 0.196 * hl, 0.158 * hl],
        "index": [0.265 * hl, 0.143 * hl, 0.097 * hl],
        "middle": [0.277 * hl, 0.170 * hl, 0.108 * hl],
        "ring": [math.hypot(0.336 * hl, 0.077 * hb), 0.259 * hl, 0.165 * hl, 0.107 * hl],
        "small": [math.hypot(0.295 * hl, 0.179 * hb), 0.206 * hl, 0.117 * hl, 0.093 * hl],
    }


def spec_bases(hl, hb):
    """SPEC §4 H1..H5 with the project's reading of l_oo2..l_oo5."""
    L = spec_lengths(hl, hb)
    g = np.radians([40, 7, 13, 14, 25])
    c, s = np.cos(g), np.sin(g)
    lio, l2, l3 = 0.118 * hl, 0.463 * hl, 0.446 * hl
    l4, l5 = 0.421 * hl - L["ring"][0], 0.414 * hl - L["small"][0]

    def H(rows):
        M = np.eye(4)
        M[:2, :] = rows
        return M

    return {
        "thumb": H([[c[0], -s[0], 0, -lio * s[0]], [s[0], c[0], 0, lio * c[0]]]),
        "index": H([[c[1], s[1], 0, -l2 * s[1]], [-s[1], c[1], 0, l2 * c[1]]]),
        "middle": H([[c[2], s[2], 0, 0], [-s[2], c[2], 0, l3]]),
        "ring": H([[c[3], s[3], 0, l4 * s[3]], [-s[3], c[3], 0, l4 * c[3]]]),
        "small": H([[c[4], s[4], 0, l5 * s[4]], [-s[4], c[4], 0, l5 * c[4]]]),
    }


def spec_tables(hl, hb):
    """SPEC §3 rows (theta offset, a, alpha) and the q indices (0-based) of each finger."""
    L = spec_lengths(hl, hb)
    t, i, m, r, s = L["thumb"], L["index"], L["middle"], L["ring"], L["small"]

    def six(ls):
        return [(PI2, 0, -PI2), (0, ls[0], PI2), (0, 0, -PI2), (0, ls[1], 0), (0, ls[2], 0),
                (0, ls[3], 0)]

    return {
        "thumb": (range(0, 5), [(PI2, 0, -PI2), (0, t[0], PI2), (0, 0, -PI2), (0, t[1], PI2),
                                (0, t[2], -PI2)]),
        "index": (range(5, 9), [(PI2, 0, -PI2), (0, i[0], 0), (0, i[1], 0), (0, i[2], 0)]),
        "middle": (range(9, 13), [(PI2, 0, -PI2), (0, m[0], 0), (0, m[1], 0), (0, m[2], 0)]),
        "ring": (range(13, 19), six(r)),
        "small": (range(19, 25), six(s)),
    }


def numpy_fingertips(Q, hl, hb):
    """(N, 25) -> (N, 5, 3): fingertip = H A1 ... An [0 0 0 1]."""
    Q = np.atleast_2d(Q)
    bases, tables = spec_bases(hl, hb), spec_tables(hl, hb)
    out = []
    for f in ("thumb", "index", "middle", "ring", "small"):
        idx, rows = tables[f]
        T = np.broadcast_to(bases[f], (len(Q), 4, 4))
        for k, (off, a, alpha) in zip(idx, rows):
            T = T @ dh(Q[:, k] + off, a, alpha)
        out.append(T[:, :3, 3])
    return np.stack(out, axis=1)


@pytest.fixture(scope="module")
def hand():
    return Hand(hl=190.0, hb=90.0)


@pytest.mark.parametrize("hl, hb", [(190.0, 90.0), (200.0, 90.0)])
def test_fingertips_match_independent_numpy_product(hl, hb):
    hand = Hand(hl=hl, hb=hb)
    Q = hand.random_postures(1000, rng=1)
    got = hand.fingertips(Q)
    want = numpy_fingertips(Q, hl, hb)
    assert got.shape == (1000, 5, 3)
    assert np.abs(got - want).max() < 1e-9


def test_out_of_limit_postures_match_too(hand):
    Q = np.random.default_rng(2).uniform(-math.pi, math.pi, (200, 25))
    assert np.abs(hand.fingertips(Q) - numpy_fingertips(Q, 190, 90)).max() < 1e-9


def test_section_6_2_example_base_transform():
    # Section 6.2 (HL = 200): index-local [-7.3, 59.9887, 77.4] <-> wrist [-11.22, 152.341, 77.4]
    hand = Hand(hl=200.0)
    H2 = hand.base_transform("index")
    wrist = H2 @ np.array([-7.3, 59.9887, 77.4, 1.0])
    assert np.allclose(wrist[:3], [-11.22, 152.341, 77.4], atol=0.01)
    assert np.allclose(hand.model.parameters["index"][:3], [0.265 * 200, 0.143 * 200, 0.097 * 200])


def test_section_6_2_posture_reaches_the_printed_target():
    # Solving the printed target with the PIP held at 30 deg gives (6.94, 39.48, 30, -8.81)
    # (SPEC §9); with z = -77.4 (misprint 4: flexion moves toward -z).
    hand = Hand(hl=200.0)
    q = hand.neutral_posture.copy()
    q[5:9] = np.radians([6.94, 39.48, 30.0, -8.81])
    tip = hand.fingertip("index", q)
    assert np.allclose(tip, [-11.22, 152.341, -77.4], atol=0.02)


def test_single_posture_shapes(hand):
    q = hand.neutral_posture
    assert hand.fingertips(q).shape == (5, 3)
    assert hand.fingertip("ring", q).shape == (3,)
    assert hand.jacobian("thumb", q).shape == (3, 5)
    assert hand.jacobian("index", q).shape == (3, 4)
    frames = hand.frames(q)
    assert {f: v.shape for f, v in frames.items()} == {
        "thumb": (6, 4, 4), "index": (5, 4, 4), "middle": (5, 4, 4), "ring": (7, 4, 4),
        "small": (7, 4, 4)}


def test_frames_end_at_fingertips_and_start_at_bases(hand):
    Q = hand.random_postures(50, rng=3)
    frames = hand.frames(Q)
    tips = hand.fingertips(Q)
    for k, f in enumerate(hand.fingers):
        assert np.abs(frames[f][:, -1, :3, 3] - tips[:, k]).max() < 1e-9
        assert np.allclose(frames[f][:, 0], hand.base_transform(f))
        # one frame per D-H frame 0..n: the base is not repeated
        assert frames[f].shape[1] == len(hand.finger_joints(f)) + 1
        R = frames[f][:, :, :3, :3]
        assert np.abs(np.einsum("nkij,nkil->nkjl", R, R) - np.eye(3)).max() < 1e-12


def test_finger_angles_alone_give_the_same_fingertip(hand):
    Q = hand.random_postures(20, rng=4)
    idx = list(hand.finger_joints("ring"))
    assert np.allclose(hand.fingertip("ring", Q), hand.fingertip("ring", Q[:, idx]))


@pytest.mark.parametrize("finger", ["thumb", "index", "middle", "ring", "small"])
def test_jacobian_matches_central_differences(hand, finger):
    rng = np.random.default_rng(5)
    idx = list(hand.finger_joints(finger))
    h = 1e-6
    for q in hand.random_postures(20, rng=rng):
        J = hand.jacobian(finger, q)
        fd = np.empty_like(J)
        for c, j in enumerate(idx):
            qp, qm = q.copy(), q.copy()
            qp[j] += h
            qm[j] -= h
            fd[:, c] = (hand.fingertip(finger, qp) - hand.fingertip(finger, qm)) / (2 * h)
        assert np.abs(J - fd).max() < 1e-5


def test_batch_jacobian_equals_single(hand):
    Q = hand.random_postures(10, rng=6)
    J = hand.jacobian("small", Q)
    assert J.shape == (10, 3, 6)
    for k in range(10):
        assert np.allclose(J[k], hand.jacobian("small", Q[k]), atol=1e-12)


angles = arrays(np.float64, 25, elements=st.floats(-math.pi, math.pi, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(st.lists(angles, min_size=1, max_size=6))
def test_batch_equals_per_posture(qs):
    hand = Hand()
    Q = np.array(qs)
    batch = hand.fingertips(Q)
    for k, q in enumerate(Q):
        assert np.array_equal(batch[k], hand.fingertips(q))


@settings(max_examples=60, deadline=None)
@given(angles, st.floats(120, 260), st.floats(60, 130))
def test_left_hand_mirrors_right(q, hl, hb):
    right, left = Hand(hl, hb), Hand(hl, hb, side="left")
    r, l_ = right.fingertips(q), left.fingertips(q)
    assert np.allclose(l_, r * [-1, 1, 1], atol=1e-12)
    Jr, Jl = right.jacobian("thumb", q), left.jacobian("thumb", q)
    assert np.allclose(Jl, Jr * np.array([[-1], [1], [1]]), atol=1e-12)
    Fl = left.frames(q)["ring"]
    assert np.allclose(np.linalg.det(Fl[:, :3, :3]), 1.0)  # still right-handed frames


@settings(max_examples=60, deadline=None)
@given(angles, st.floats(120, 260), st.floats(60, 130))
def test_segment_lengths_preserved_under_any_posture(q, hl, hb):
    hand = Hand(hl, hb)
    frames = hand.frames(q)
    L = spec_lengths(hl, hb)
    for f, T in frames.items():
        origins = T[:, :3, 3]
        steps = np.linalg.norm(np.diff(origins, axis=0), axis=1)
        links = steps[steps > 1e-9]  # zero-length D-H links coincide
        assert np.allclose(links, L[f], atol=1e-9)


def test_world_frame_applies_the_wrist_pose():
    c, s = math.cos(0.3), math.sin(0.3)
    T = np.array([[c, -s, 0, 10.0], [s, c, 0, -5.0], [0, 0, 1, 100.0], [0, 0, 0, 1]])
    hand = Hand(wrist_pose=T)
    q = hand.neutral_posture
    tips_w = hand.fingertips(q, frame="world")
    tips = hand.fingertips(q)
    assert np.allclose(tips_w, tips @ T[:3, :3].T + T[:3, 3])
    assert np.allclose(hand.jacobian("index", q, frame="world"),
                       T[:3, :3] @ hand.jacobian("index", q))
    assert np.allclose(hand.frames(q, frame="world")["thumb"][-1, :3, 3], tips_w[0])
    moved = Hand().with_wrist_pose(T)
    assert np.allclose(moved.fingertips(q, frame="world"), tips_w)


def test_model_is_immutable(hand):
    with pytest.raises(ValueError):
        hand.joint_limits[0, 0] = 1.0
    with pytest.raises(ValueError):
        hand.neutral_posture[0] = 1.0
    with pytest.raises(AttributeError):
        hand.model.hl = 3.0


def test_limits_and_neutral_posture_in_radians(hand):
    assert hand.joint_limits.shape == (25, 2)
    assert np.all(hand.joint_limits[:, 0] < hand.joint_limits[:, 1])
    lo, hi = np.degrees(hand.joint_limits[hand.joint_names.index("index_mcp_abd")])
    assert (round(lo), round(hi)) == (-13, 42)  # Section 3.5
    assert np.degrees(hand.neutral_posture[hand.joint_names.index("small_cmc_flex")]) == \
        pytest.approx(5.0)
    assert hand.check_limits(hand.neutral_posture).ok


# ---- errors ------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, value", [("hl", -1.0), ("hl", 0.0), ("hb", float("nan")),
                                       ("hb", float("inf")), ("hl", "big"), ("hl", True)])
def test_bad_anthropometry_names_the_parameter(kw, value):
    with pytest.raises(ValueError, match=kw):
        Hand(**{kw: value})


@pytest.mark.parametrize("kw, value, valid", [("preset", "huge", "thesis"),
                                              ("side", "middle", "right, left")])
def test_unknown_names_list_the_valid_ones(kw, value, valid):
    with pytest.raises(ValueError, match=valid):
        Hand(**{kw: value})


def test_unknown_finger_lists_the_valid_ones(hand):
    with pytest.raises(ValueError, match="thumb, index, middle, ring, small"):
        hand.jacobian("pinky", hand.neutral_posture)


@pytest.mark.parametrize("q", [np.zeros(24), np.zeros((3, 26)), np.zeros((2, 5, 25)),
                               np.zeros((0, 25)), "abc", [[0.0] * 25, [0.0]]])
def test_bad_posture_shape_states_the_expected_shape(hand, q):
    with pytest.raises(ValueError, match=r"\(25,\) or \(N, 25\)"):
        hand.fingertips(q)


def test_non_finite_posture_is_rejected(hand):
    q = hand.neutral_posture.copy()
    q[7] = np.nan
    with pytest.raises(ValueError, match="finite.*joint 7"):
        hand.fingertips(q)


def test_bad_wrist_pose(hand):
    with pytest.raises(ValueError, match="wrist_pose.*4×4"):
        Hand(wrist_pose=np.eye(3))
    with pytest.raises(ValueError, match="rigid"):
        Hand(wrist_pose=np.diag([1.0, 1.0, -1.0, 1.0]))


def test_unknown_frame(hand):
    with pytest.raises(ValueError, match="wrist, world"):
        hand.fingertips(hand.neutral_posture, frame="palm")


def test_check_limits_reports_each_violation(hand):
    q = hand.neutral_posture.copy()
    q[hand.joint_names.index("index_pip_flex")] = math.radians(120)
    q[hand.joint_names.index("thumb_cmc_abd")] = math.radians(-65)
    report = hand.check_limits(q)
    assert not report.ok
    got = {(v.joint, v.bound) for v in report.violations}
    assert got == {("index_pip_flex", "upper"), ("thumb_cmc_abd", "lower")}
    assert {v.limit for v in report.violations} == {math.radians(100), math.radians(-60)}
    assert "index_pip_flex = 120.00 deg > upper limit 100.00 deg" in str(report)
    # computed anyway
    assert np.isfinite(hand.fingertips(q)).all()


def test_joint_positions_are_the_skeleton(hand):
    q = hand.random_postures(1, rng=7)[0]
    skeleton = hand.joint_positions(q)
    L = spec_lengths(190, 90)
    for f, P in skeleton.items():
        assert np.allclose(np.linalg.norm(np.diff(P, axis=0), axis=1), L[f], atol=1e-9)
        assert np.allclose(P[-1], hand.fingertip(f, q))
        assert np.allclose(P[0], hand.base_transform(f)[:3, 3])
    with pytest.raises(ValueError, match="one posture"):
        hand.joint_positions(hand.random_postures(2, rng=8))
