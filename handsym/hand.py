"""``Hand``: forward kinematics of one hand through the generated CasADi functions.

A :class:`Hand` pairs an immutable :class:`~handsym.model.HandModel` (the numbers of one hand)
with the wrist's pose in a world frame. Every computation takes joint angles in and returns new
arrays; nothing on the hand changes. Batches of postures are evaluated in one call of the
generated function (CasADi maps it over the columns), never in a Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsym import _functions
from handsym.model import (
    FINGER_NAMES,
    FINGERS,
    JOINT_NAMES,
    JOINTS,
    N_JOINTS,
    HandModel,
    check_name,
)

FRAMES = ("wrist", "world")

# Mirror in the wrist frame's x = 0 plane: the left hand is the right one reflected.
_MIRROR3 = np.diag([-1.0, 1.0, 1.0])
_MIRROR4 = np.diag([-1.0, 1.0, 1.0, 1.0])


def as_postures(q, n: int = N_JOINTS, name: str = "q") -> tuple[np.ndarray, bool]:
    """``q`` as a float array of shape (N, n), and whether it was a single posture.

    Raises ``ValueError`` stating the expected shape, or naming non-finite entries.
    """
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of joint angles in radians of shape ({n},) "
                         f"or (N, {n}); got {q!r}") from exc
    single = a.ndim == 1
    if a.ndim not in (1, 2) or a.shape[-1] != n or a.size == 0:
        raise ValueError(f"{name} must have shape ({n},) or (N, {n}) (joint angles in radians), "
                         f"got shape {a.shape}")
    a = a.reshape(-1, n)
    bad = ~np.isfinite(a)
    if bad.any():
        rows, cols = np.nonzero(bad)
        raise ValueError(f"{name} must be finite; non-finite value at posture {rows[0]}, "
                         f"joint {cols[0]}")
    return a, single


def as_rigid_transform(T, name: str = "wrist_pose") -> np.ndarray:
    """A validated 4×4 rigid transform (rotation orthonormal with det +1, last row 0 0 0 1)."""
    try:
        a = np.array(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 4×4 homogeneous transform, got {T!r}") from exc
    if a.shape != (4, 4):
        raise ValueError(f"{name} must be a 4×4 homogeneous transform, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite")
    R = a[:3, :3]
    if (not np.allclose(a[3], [0, 0, 0, 1], atol=1e-12)
            or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0):
        raise ValueError(f"{name} must be a rigid transform: orthonormal rotation with det +1 "
                         "and last row [0, 0, 0, 1]")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class LimitViolation:
    """One joint outside its range of motion (angles in radians)."""

    posture: int
    joint: str
    value: float
    bound: str  #: "lower" or "upper"
    limit: float

    def __str__(self) -> str:
        cmp = "<" if self.bound == "lower" else ">"
        return (f"posture {self.posture}: {self.joint} = {np.degrees(self.value):.2f} deg "
                f"{cmp} {self.bound} limit {np.degrees(self.limit):.2f} deg")


@dataclass(frozen=True)
class LimitReport:
    """Result of :meth:`Hand.check_limits`: empty ``violations`` means every joint is in range."""

    violations: tuple[LimitViolation, ...]

    @property
    def ok(self) -> bool:
        return not self.violations

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if self.ok:
            return "all joints within their limits"
        return "\n".join(str(v) for v in self.violations)


class Hand:
    """A 25-DOF hand of length ``hl`` and breadth ``hb`` (mm).

    >>> hand = Hand(hl=190.0, hb=90.0)
    >>> hand.fingertips(hand.neutral_posture).shape
    (5, 3)

    Parameters
    ----------
    hl, hb : float, optional
        Hand length and breadth in mm (default: the preset's, 190 and 90 for ``"thesis"``).
    preset : str
        Which numbers to use (``handsym.model.PRESETS``).
    side : ``"right"`` or ``"left"``
        The left hand is the right hand mirrored in the wrist frame's x = 0 plane.
    wrist_pose : (4, 4) array, optional
        ``world_T_wrist``: places the wrist frame in a world frame (default identity).

    Joint angles are radians, ordered q1..q25 as in :data:`handsym.model.JOINT_NAMES`.
    """

    def __init__(self, hl: float | None = None, hb: float | None = None, *,
                 preset: str = "thesis", side: str = "right", wrist_pose=None):
        self._model = HandModel.from_anthropometry(hl, hb, preset=preset, side=side)
        self._wrist_pose = as_rigid_transform(np.eye(4) if wrist_pose is None else wrist_pose)
        self._p_all = self._model.all_parameters

    @classmethod
    def from_model(cls, model: HandModel, wrist_pose=None) -> Hand:
        hand = cls.__new__(cls)
        hand._model = model
        hand._wrist_pose = as_rigid_transform(np.eye(4) if wrist_pose is None else wrist_pose)
        hand._p_all = model.all_parameters
        return hand

    def __repr__(self) -> str:
        return (f"Hand(hl={self.hl:g}, hb={self.hb:g}, preset={self.preset!r}, "
                f"side={self.side!r})")

    # ---- the static description --------------------------------------------------------
    model = property(lambda self: self._model, doc="The immutable :class:`HandModel`.")
    hl = property(lambda self: self._model.hl, doc="Hand length (mm).")
    hb = property(lambda self: self._model.hb, doc="Hand breadth (mm).")
    side = property(lambda self: self._model.side, doc='"right" or "left".')
    preset = property(lambda self: self._model.preset, doc="Name of the preset.")
    fingers = FINGER_NAMES
    joint_names = JOINT_NAMES
    joints = JOINTS

    @property
    def joint_limits(self) -> np.ndarray:
        """(25, 2) lower and upper bound of every joint, rad."""
        return self._model.joint_limits

    @property
    def neutral_posture(self) -> np.ndarray:
        """(25,) the neutral posture of thesis Table 3.3, rad."""
        return self._model.neutral_posture

    @property
    def wrist_pose(self) -> np.ndarray:
        """(4, 4) ``world_T_wrist``."""
        return self._wrist_pose

    def with_wrist_pose(self, wrist_pose) -> Hand:
        """The same hand with its wrist placed at ``wrist_pose`` (``world_T_wrist``)."""
        return Hand.from_model(self._model, wrist_pose)

    def finger_joints(self, finger: str) -> tuple[int, ...]:
        """Positions in q of the joints of ``finger``."""
        check_name("finger", finger, FINGER_NAMES)
        return FINGERS[finger].joint_indices

    def parameters(self, finger: str) -> np.ndarray:
        """The model-parameter vector of ``finger`` (what the generated functions take)."""
        check_name("finger", finger, FINGER_NAMES)
        return self._model.parameters[finger]

    def base_transform(self, finger: str, frame: str = "wrist") -> np.ndarray:
        """(4, 4) pose of the finger's base frame (``wrist_T_base`` or ``world_T_base``)."""
        T = self._model.base_transform(finger)
        if self.side == "left":
            T = _MIRROR4 @ T @ _MIRROR4
        return self._to_frame_T(T, frame)

    # ---- frames ---------------------------------------------------------------------------
    def _to_frame_points(self, p: np.ndarray, frame: str) -> np.ndarray:
        """Points (..., 3) from the right-hand wrist frame to the requested frame and side."""
        check_name("frame", frame, FRAMES)
        if self.side == "left":
            p = p @ _MIRROR3
        if frame == "world":
            R, t = self._wrist_pose[:3, :3], self._wrist_pose[:3, 3]
            p = p @ R.T + t
        return p

    def _to_frame_vectors(self, v: np.ndarray, frame: str, axis: int) -> np.ndarray:
        """Direction vectors stacked along ``axis`` (size 3): mirror and rotate only."""
        check_name("frame", frame, FRAMES)
        M = np.eye(3)
        if self.side == "left":
            M = _MIRROR3
        if frame == "world":
            M = self._wrist_pose[:3, :3] @ M
        return np.moveaxis(np.tensordot(M, np.moveaxis(v, axis, 0), axes=1), 0, axis)

    def _to_frame_T(self, T: np.ndarray, frame: str) -> np.ndarray:
        check_name("frame", frame, FRAMES)
        return self._wrist_pose @ T if frame == "world" else T

    # ---- forward kinematics ---------------------------------------------------------------
    def fingertips(self, q, frame: str = "wrist") -> np.ndarray:
        """Fingertip positions (mm): (5, 3) for q of shape (25,), (N, 5, 3) for (N, 25).

        Rows are thumb, index, middle, ring, small; ``frame`` is ``"wrist"`` or ``"world"``.
        """
        Q, single = as_postures(q)
        out = np.asarray(_functions.function("hand_fingertips")(Q.T, self._p_all))
        tips = out.T.reshape(-1, 5, 3)
        tips = self._to_frame_points(tips, frame)
        return tips[0] if single else tips

    def _finger_q(self, finger: str, q) -> tuple[np.ndarray, bool]:
        """Accept q of shape (25,)/(N, 25) or (n_finger,)/(N, n_finger) for one finger."""
        check_name("finger", finger, FINGER_NAMES)
        chain = FINGERS[finger]
        try:
            whole_hand = np.shape(q)[-1:] == (N_JOINTS,)
        except ValueError:  # ragged input: let as_postures explain
            whole_hand = True
        if whole_hand:
            Q, single = as_postures(q)
            return Q[:, list(chain.joint_indices)], single
        return as_postures(q, chain.n_joints,
                           name=f"q (for the {finger}: {N_JOINTS} or {chain.n_joints} angles)")

    def fingertip(self, finger: str, q, frame: str = "wrist") -> np.ndarray:
        """One fingertip (mm): (3,) or (N, 3). ``q``: the 25 angles or the finger's own."""
        Q, single = self._finger_q(finger, q)
        out = np.asarray(_functions.function(f"{finger}_fingertip")(
            Q.T, self._model.parameters[finger])).T
        out = self._to_frame_points(out, frame)
        return out[0] if single else out

    def jacobian(self, finger: str, q, frame: str = "wrist") -> np.ndarray:
        """d fingertip / d q of ``finger`` (mm/rad): (3, n) or (N, 3, n).

        ``q`` is the 25 angles (or the finger's own n angles); columns follow the finger's
        joints in chain order (``hand.finger_joints(finger)``).
        """
        Q, single = self._finger_q(finger, q)
        n = FINGERS[finger].n_joints
        _, J = _functions.function(f"{finger}_jacobian")(Q.T, self._model.parameters[finger])
        J = np.asarray(J).reshape(3, -1, n).transpose(1, 0, 2)  # (N, 3, n)
        J = self._to_frame_vectors(J, frame, axis=1)
        return J[0] if single else J

    def frames(self, q, frame: str = "wrist") -> dict[str, np.ndarray]:
        """Every frame of every finger: ``{finger: (n + 1, 4, 4)}`` or ``(N, n + 1, 4, 4)``.

        Per finger: entry 0 is the base frame (D-H frame 0), entry k the frame after its k-th
        joint (D-H frame k); the last is the fingertip frame, whose origin is the fingertip.
        Poses are ``wrist_T_k`` or ``world_T_k``.
        """
        Q, single = as_postures(q)
        out = {}
        for finger, chain in FINGERS.items():
            k = chain.n_joints + 1
            M = np.asarray(_functions.function(f"{finger}_frames")(
                Q[:, list(chain.joint_indices)].T, self._model.parameters[finger]))
            T = M.reshape(4, -1, k, 4).transpose(1, 2, 0, 3)  # (N, k, 4, 4)
            if self.side == "left":
                T = _MIRROR4 @ T @ _MIRROR4
            if frame == "world":
                T = self._wrist_pose @ T
            else:
                check_name("frame", frame, FRAMES)
            out[finger] = T[0] if single else T
        return out

    # ---- limits ---------------------------------------------------------------------------
    def check_limits(self, q, tol: float = 0.0) -> LimitReport:
        """Which joints of ``q`` ((25,) or (N, 25), rad) exceed which bound (beyond ``tol``)."""
        Q, _ = as_postures(q)
        lo, hi = self.joint_limits[:, 0], self.joint_limits[:, 1]
        out = []
        for k, j in zip(*np.nonzero((Q < lo - tol) | (Q > hi + tol))):
            below = Q[k, j] < lo[j]
            out.append(LimitViolation(int(k), JOINT_NAMES[j], float(Q[k, j]),
                                      "lower" if below else "upper",
                                      float(lo[j] if below else hi[j])))
        return LimitReport(tuple(out))

    def clip_to_limits(self, q) -> np.ndarray:
        """``q`` with every angle clipped into its range of motion."""
        Q, single = as_postures(q)
        Q = np.clip(Q, self.joint_limits[:, 0], self.joint_limits[:, 1])
        return Q[0] if single else Q

    # ---- inverse kinematics (handsym.ik) ---------------------------------------------------
    def ik(self, finger: str, target, method: str = "ipopt", objective: str = "distance",
           coupled: bool = False, q0=None, frame: str = "wrist", tol: float = 1e-6,
           weights=None, hold=()):
        """Joint angles that put the fingertip of ``finger`` on ``target`` (thesis 3.5, 6.2).

        ``target``: (3,) mm, or (N, 3) for a batch (then an :class:`~handsym.ik.IKBatchResult`);
        ``frame``: ``"wrist"``, ``"world"`` (through ``wrist_pose``) or ``"local"`` (the
        finger's base frame, as the thesis's examples). ``method``: ``"ipopt"`` or
        ``"newton"``; ``objective``: ``"distance"`` (eq. 6.4) or ``"discomfort"`` (fingertip
        on target, least range-normalised deviation from the neutral posture, per-joint
        ``weights``); ``coupled``: impose eqs. 6.1-6.3. ``q0``: start (the finger's n angles or
        all 25, rad; default neutral); ``hold``: joint names kept at their start value.
        ``success`` means within ``tol`` mm and every joint
        within its limits, checked on the returned ``q``. See :mod:`handsym.ik`.
        """
        from handsym import ik

        return ik.solve(self, finger, target, method=method, objective=objective,
                        coupled=coupled, q0=q0, frame=frame, tol=tol, weights=weights,
                        hold=hold)


    def ik_hand(self, targets, q=None, frame: str = "wrist", q0=None, **options):
        """Inverse kinematics for any subset of the fingertips at once (e.g. a grasp).

        ``targets``: ``{finger: (3,) mm}`` in the ``"wrist"`` or ``"world"`` frame; ``q``: the
        posture (25,) rad kept by the fingers without a target (default neutral); ``q0``: a
        start (25,) for the targeted fingers. ``options`` as for :meth:`ik` (``method``,
        ``objective``, ``coupled``, ``tol``, ``weights`` for each targeted finger's joints).
        Returns a :class:`~handsym.ik.HandIKResult` with all 25 angles.
        """
        from handsym import ik

        return ik.solve_hand(self, targets, q=q, frame=frame, q0=q0, **options)

    # ---- workspace (handsym.workspace) ----------------------------------------------------

    # ---- export (handsym.export) ----------------------------------------------------------
    def to_urdf(self, path, finger_diameter: float | None = None):
        """Write the hand as URDF to ``path`` (metres, radians; root link ``wrist``).

        The file is in the wrist frame (a URDF has no world: attach ``wrist`` with a fixed
        joint of your own). ``finger_diameter`` (mm) sizes the capsules, default 0.2 HB.
        Returns the path. See :mod:`handsym.export` and ``docs/export.md``.
        """
        from handsym import export

        return export.write(export.urdf(self._model, finger_diameter), path)

    def to_mjcf(self, path, finger_diameter: float | None = None):
        """Write the hand as MJCF (MuJoCo) to ``path``; the ``wrist`` body is placed at
        :attr:`wrist_pose`, tip frames are sites ``<finger>_tip``. Returns the path.
        """
        from handsym import export

        return export.write(export.mjcf(self._model, self._wrist_pose, finger_diameter), path)


    # ---- sampling ---------------------------------------------------------------------------
    def random_postures(self, n: int, rng=None) -> np.ndarray:
        """(n, 25) postures drawn uniformly within the joint limits."""
        rng = np.random.default_rng(rng)
        lo, hi = self.joint_limits[:, 0], self.joint_limits[:, 1]
        return lo + (hi - lo) * rng.random((int(n), N_JOINTS))
