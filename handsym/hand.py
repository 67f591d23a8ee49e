"""``Hand``: forward kinematics of one hand through the generated CasADi functions.

A :class:`Hand` pairs an immutable :class:`~handsym.model.HandModel` (the numbers of one hand)
with the wrist's pose in a world frame. Every computation takes joint angles in and returns new
arrays; nothing on the hand changes. Batches of postures are evaluated in one call of the
generated function (CasADi maps it over the columns), never in a Python loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from handsym import fastcall, functions, kinematics
from handsym.arrays import FINGER_SLICES as _FINGER_SLICES
from handsym.arrays import as_finger_postures, as_postures, as_rigid_transform, uniform_postures
from handsym.cache import ModelCache
from handsym.frames import HAND_FRAMES, MIRROR, Frame, mirror_points, mirror_pose
from handsym.limits import LimitReport, LimitViolation, check_limits, clip_to_limits
from handsym.model import (
    FINGER_NAMES,
    FINGERS,
    JOINT_NAMES,
    JOINTS,
    N_JOINTS,
    HandModel,
    check_name,
)

if TYPE_CHECKING:
    from pathlib import Path

    from handsym.body import PosedBody
    from handsym.ik import HandIKResult, IKBatchResult, IKResult, Objective
    from handsym.workspace import Workspace

__all__ = ["Hand", "LimitReport", "LimitViolation", "FRAMES"]

#: The frames of the whole hand (``"wrist"``, ``"world"``).
FRAMES = HAND_FRAMES


#: Workspaces by (model digest, backend, finger): kept here, not inside the immutable Hand.
_WORKSPACES = ModelCache("workspaces", maxsize=20)


#: Batches of more postures than this are evaluated in pieces of this many, into one output:
#: the extra memory (converted inputs, outputs not returned, frame changes) is one piece's.
CHUNK = 1 << 16


def _is_long(q) -> bool:
    return type(q) is np.ndarray and q.ndim == 2 and q.shape[0] > CHUNK


def _in_chunks(q: np.ndarray, evaluate_rows) -> np.ndarray:
    """``evaluate_rows(q[i:i + CHUNK], i)`` over the pieces of a long batch, stacked."""
    head = evaluate_rows(q[:CHUNK], 0)
    out = np.empty((len(q), *head.shape[1:]))
    out[:CHUNK] = head
    del head  # one piece's results alive at a time
    for i in range(CHUNK, len(q), CHUNK):
        out[i:i + CHUNK] = evaluate_rows(q[i:i + CHUNK], i)
    return out


def _no_entry(*args):
    return None


class _FastEntries(dict):
    """Per backend: ``"tips"`` and ``"<finger>"`` (its Jacobian) -> the one-posture entry of
    :mod:`handsym.fastcall` (``None`` from it, or from :func:`_no_entry` where there is none,
    means: take the general path). Looked up on first use."""

    def __init__(self, backend: str):
        super().__init__()
        self.backend = backend

    def __missing__(self, key: str):
        if key == "tips":
            fn = fastcall.entry("hand_fingertips", self.backend, transpose=True)
        elif key == "tips_batch":
            fn = _batch_tips(fastcall.batch_entry("hand_fingertips", self.backend))
        elif key in FINGERS:
            start = _FINGER_SLICES[key].start
            fn = fastcall.entry(f"{key}_jacobian", self.backend, output=1,
                                full=(N_JOINTS, start))
        else:
            return _no_entry  # an unknown finger: the general path names the mistake
        self[key] = fn = fn or _no_entry
        return fn

    def __reduce__(self):  # a pickled Hand refers to the receiving process's entries
        return _fast_entries, (self.backend,)


def _batch_tips(checked):
    """(N, 25) postures -> (N, 5, 3) fingertips through ``checked`` (finiteness checked in C,
    no chunks needed: nothing but the result is allocated), or None: the general path."""
    if checked is None:
        return None

    def tips(q, p):
        out = checked(q, p)
        return None if out is None else out[0].swapaxes(-1, -2)

    return tips


def _fast_entries(backend: str) -> _FastEntries:
    return _FAST[backend]


_FAST = {b: _FastEntries(b) for b in functions.BACKENDS}
functions.RESET_HOOKS.append(lambda: [entries.clear() for entries in _FAST.values()])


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
    backend : ``"auto"``, ``"compiled"`` or ``"vm"``, optional
        How the generated functions run (:mod:`handsym.functions`): compiled C (built once
        per user and cached), CasADi's virtual machine, or compiled when a C compiler works
        (default: ``$HANDSYM_BACKEND``, else ``"auto"``). The numbers are the same.

    Joint angles are radians, ordered q1..q25 as in :data:`handsym.model.JOINT_NAMES`.
    """

    def __init__(self, hl: float | None = None, hb: float | None = None, *,
                 preset: str = "thesis", side: str = "right", wrist_pose: ArrayLike | None = None,
                 backend: str | None = None):
        self._setup(HandModel.from_anthropometry(hl, hb, preset=preset, side=side),
                    wrist_pose, backend)

    @classmethod
    def from_model(cls, model: HandModel, wrist_pose: ArrayLike | None = None,
                   backend: str | None = None) -> Hand:
        """The hand of an existing :class:`HandModel` (e.g. one with edited numbers)."""
        hand = cls.__new__(cls)
        hand._setup(model, wrist_pose, backend)
        return hand

    def _setup(self, model: HandModel, wrist_pose: ArrayLike | None, backend: str | None) -> None:
        """The one place a Hand's state is set (``__init__`` and ``from_model`` come here)."""
        self._model = model
        self._wrist_pose = as_rigid_transform(np.eye(4) if wrist_pose is None else wrist_pose)
        self._p_all = model.all_parameters
        self._backend = functions.check_backend(backend)
        # the one-posture fast entries apply where no frame change is needed
        self._fast = _FAST[self._backend] if model.side == "right" else None

    def __repr__(self) -> str:
        return (f"Hand(hl={self.hl:g}, hb={self.hb:g}, preset={self.preset!r}, "
                f"side={self.side!r})")

    # ---- the static description --------------------------------------------------------
    model = property(lambda self: self._model, doc="The immutable :class:`HandModel`.")
    hl = property(lambda self: self._model.hl, doc="Hand length (mm).")
    hb = property(lambda self: self._model.hb, doc="Hand breadth (mm).")
    side = property(lambda self: self._model.side, doc='"right" or "left".')
    preset = property(lambda self: self._model.preset, doc="Name of the preset.")
    backend = property(lambda self: self._backend,
                       doc='The backend asked for: "auto", "compiled" or "vm".')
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

    def with_wrist_pose(self, wrist_pose: ArrayLike) -> Hand:
        """The same hand with its wrist placed at ``wrist_pose`` (``world_T_wrist``)."""
        return Hand.from_model(self._model, wrist_pose, backend=self._backend)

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
            T = mirror_pose(T)
        return self._to_frame_T(T, frame)

    # ---- frames ---------------------------------------------------------------------------
    def _to_frame_points(self, p: np.ndarray, frame: str) -> np.ndarray:
        """Points (..., 3) from the right-hand wrist frame to the requested frame and side."""
        if frame == Frame.WRIST and self._model.side == "right":
            return p  # nothing to move (the common case first: microsecond calls)
        check_name("frame", frame, FRAMES)
        if self.side == "left":
            p = mirror_points(p)
        if frame == Frame.WORLD:
            R, t = self._wrist_pose[:3, :3], self._wrist_pose[:3, 3]
            p = p @ R.T + t
        return p

    def _to_frame_vectors(self, v: np.ndarray, frame: str, axis: int) -> np.ndarray:
        """Direction vectors stacked along ``axis`` (size 3): mirror and rotate only."""
        if frame == Frame.WRIST and self._model.side == "right":
            return v  # nothing to turn (the common case first: microsecond calls)
        check_name("frame", frame, FRAMES)
        M = np.eye(3)
        if self.side == "left":
            M = MIRROR
        if frame == Frame.WORLD:
            M = self._wrist_pose[:3, :3] @ M
        return np.moveaxis(np.tensordot(M, np.moveaxis(v, axis, 0), axes=1), 0, axis)

    def _to_frame_T(self, T: np.ndarray, frame: str) -> np.ndarray:
        check_name("frame", frame, FRAMES)
        return self._wrist_pose @ T if frame == Frame.WORLD else T

    # ---- forward kinematics ---------------------------------------------------------------
    def fingertips(self, q: ArrayLike, frame: str = "wrist") -> np.ndarray:
        """Fingertip positions (mm): (5, 3) for q of shape (25,), (N, 5, 3) for (N, 25).

        Rows are thumb, index, middle, ring, small; ``frame`` is ``"wrist"`` or ``"world"``.
        """
        if frame == "wrist" and self._fast is not None:
            out = self._fast["tips"](q, self._p_all)  # None unless one valid float64 posture
            if out is None and type(q) is np.ndarray and q.ndim == 2:
                out = self._fast["tips_batch"](q, self._p_all)  # a finite float64 batch
            if out is not None:
                return out
        if _is_long(q):
            return _in_chunks(q, lambda rows, i: self._fingertips(as_postures(rows, first=i),
                                                                  frame))
        return self._fingertips(as_postures(q), frame)

    def _fingertips(self, postures: tuple[np.ndarray, bool], frame: str) -> np.ndarray:
        Q, single = postures
        (tips,) = functions.evaluate("hand_fingertips", Q[0] if single else Q, self._p_all,
                                      backend=self._backend)
        return self._to_frame_points(tips.swapaxes(-1, -2), frame)  # (N, 5, 3) / (5, 3)

    def _finger_q(self, finger: str, q) -> tuple[np.ndarray, bool]:
        """Accept q of shape (25,)/(N, 25) or (n_finger,)/(N, n_finger) for one finger."""
        return as_finger_postures(finger, q)

    def _finger_args(self, finger: str, q, first: int = 0) -> tuple[np.ndarray, bool]:
        """``_finger_q`` shaped for ``functions.evaluate``: (n,) for one posture, else (N, n)
        (``first``: the index of q's first posture in a longer batch, for messages)."""
        if type(q) is np.ndarray and q.shape == (N_JOINTS,):  # the hot case: one index op
            check_name("finger", finger, FINGER_NAMES)
            return as_postures(q)[0][0, _FINGER_SLICES[finger]], True
        Q, single = as_finger_postures(finger, q, first)
        return (Q[0] if single else Q), single

    def fingertip(self, finger: str, q: ArrayLike, frame: str = "wrist") -> np.ndarray:
        """One fingertip (mm): (3,) or (N, 3). ``q``: the 25 angles or the finger's own."""
        if _is_long(q):
            return _in_chunks(q, lambda rows, i: self._fingertip(finger, rows, frame, i))
        return self._fingertip(finger, q, frame)

    def _fingertip(self, finger: str, q, frame: str, first: int = 0) -> np.ndarray:
        x, _ = self._finger_args(finger, q, first)
        (out,) = functions.evaluate(f"{finger}_fingertip", x, self._model.parameters[finger],
                                     backend=self._backend)
        return self._to_frame_points(out[..., 0], frame)  # (N, 3) / (3,)

    def jacobian(self, finger: str, q: ArrayLike, frame: str = "wrist") -> np.ndarray:
        """d fingertip / d q of ``finger`` (mm/rad): (3, n) or (N, 3, n).

        ``q`` is the 25 angles (or the finger's own n angles); columns follow the finger's
        joints in chain order (``hand.finger_joints(finger)``).
        """
        if frame == "wrist" and self._fast is not None and type(finger) is str:
            out = self._fast[finger](q, self._model.parameters.get(finger))
            if out is not None:  # one valid float64 posture of a known finger
                return out
        if _is_long(q):
            return _in_chunks(q, lambda rows, i: self._jacobian(finger, rows, frame, i))
        return self._jacobian(finger, q, frame)

    def _jacobian(self, finger: str, q, frame: str, first: int = 0) -> np.ndarray:
        x, _ = self._finger_args(finger, q, first)
        _, J = functions.evaluate(f"{finger}_jacobian", x, self._model.parameters[finger],
                                   backend=self._backend)
        return self._to_frame_vectors(J, frame, axis=-2)  # (N, 3, n) / (3, n)

    def frames(self, q: ArrayLike, frame: str = "wrist") -> dict[str, np.ndarray]:
        """Every frame of every finger: ``{finger: (n + 1, 4, 4)}`` or ``(N, n + 1, 4, 4)``.

        Per finger: entry 0 is the base frame (D-H frame 0), entry k the frame after its k-th
        joint (D-H frame k); the last is the fingertip frame, whose origin is the fingertip.
        Poses are ``wrist_T_k`` or ``world_T_k``.
        """
        Q, single = as_postures(q)
        if frame != Frame.WORLD:
            check_name("frame", frame, FRAMES)
        out = kinematics.finger_frames(self._model, Q, backend=self._backend)
        if frame == Frame.WORLD:
            out = {f: self._wrist_pose @ T for f, T in out.items()}
        return {f: T[0] for f, T in out.items()} if single else out

    def joint_positions(self, q: ArrayLike, frame: str = "wrist") -> dict[str, np.ndarray]:
        """The skeleton of one posture ``q`` (25,): per finger, its distinct joint centres from
        the base to the fingertip, ``(k, 3)`` mm (D-H frame origins; the coincident origins of
        zero-length links, e.g. between a two-axis joint's axes, appear once)."""
        frames = self.frames(q, frame=frame)
        out = {}
        for finger, T in frames.items():
            if T.ndim != 3:
                raise ValueError("joint_positions takes one posture, q of shape (25,)")
            pts = T[:, :3, 3]
            keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
            out[finger] = pts[keep]
        return out

    def body(self, q: ArrayLike, frame: str = "wrist") -> PosedBody:
        """The hand's body in posture ``q`` (25,) rad: a :class:`~handsym.body.PosedBody`
        (capsules, palm, pads; mm, in ``frame``). Distances: :mod:`handsym.collision`."""
        from handsym import body

        return body.pose(self, q, frame=frame)

    # ---- limits ---------------------------------------------------------------------------
    def check_limits(self, q: ArrayLike, tol: float = 0.0) -> LimitReport:
        """Which joints of ``q`` ((25,) or (N, 25), rad) exceed which bound (beyond ``tol``)."""
        return check_limits(self.joint_limits, q, tol)

    def clip_to_limits(self, q: ArrayLike) -> np.ndarray:
        """``q`` with every angle clipped into its range of motion."""
        return clip_to_limits(self.joint_limits, q)

    # ---- inverse kinematics (handsym.ik) ---------------------------------------------------
    def ik(self, finger: str, target: ArrayLike, method: str = "ipopt",
           objective: str | Objective = "distance", coupled: bool = False,
           q0: ArrayLike | None = None,
           frame: str = "wrist", tol: float = 1e-6, weights: ArrayLike | None = None,
           hold: str | tuple[str, ...] = (),
           history: bool = False, backend: str | None = None) -> IKResult | IKBatchResult:
        """Joint angles that put the fingertip of ``finger`` on ``target`` (thesis 3.5, 6.2).

        ``target``: (3,) mm, or (N, 3) for a batch (then an :class:`~handsym.ik.IKBatchResult`);
        ``frame``: ``"wrist"``, ``"world"`` (through ``wrist_pose``) or ``"local"`` (the
        finger's base frame, as the thesis's examples). ``method``: ``"ipopt"`` or
        ``"newton"``; ``objective``: ``"distance"`` (eq. 6.4), ``"discomfort"`` (fingertip
        on target, least range-normalised deviation from the neutral posture, per-joint
        ``weights``) or any :class:`~handsym.ik.Objective`; ``coupled``: impose eqs. 6.1-6.3.
        ``q0``: start (the finger's n angles or all 25, rad; default neutral); ``hold``: joint
        names kept at their start value; ``history`` (newton): keep every iterate in
        ``result.history``; ``backend``: where the Newton iteration runs (``"compiled"`` C,
        ``"vm"``, ``"auto"``; default this hand's). ``success`` means within ``tol`` mm and
        every joint within its limits, checked on the returned ``q``. See :mod:`handsym.ik`.
        """
        from handsym import ik

        return ik.solve(self, finger, target, method=method, objective=objective,
                        coupled=coupled, q0=q0, frame=frame, tol=tol, weights=weights,
                        hold=hold, history=history, backend=backend)

    def ik_hand(self, targets: dict, q: ArrayLike | None = None, frame: str = "wrist",
                q0: ArrayLike | None = None,
                **options: object) -> HandIKResult:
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
    def workspace(self, finger: str) -> Workspace:
        """The :class:`~handsym.workspace.Workspace` of ``finger``: singular sets, surfaces,
        envelope and reachability (thesis Chapter 4). Cached per model (digest) and finger."""
        from handsym.workspace import Workspace

        check_name("finger", finger, FINGER_NAMES)
        # independent of the wrist pose: shared by the hands of one model and backend
        return _WORKSPACES.get(self._model, (self._backend, finger),
                               lambda: Workspace(self, finger))

    def reachable(self, finger: str, point: ArrayLike, tol: float = 1e-3
                  ) -> tuple[bool, float] | tuple[np.ndarray, np.ndarray]:
        """Can ``finger``'s tip reach ``point`` (mm, wrist frame)? ``(bool, distance_mm)``.

        ``point`` of shape (3,) gives a bool and a float; (N, 3) gives two (N,) arrays. The
        distance is 0 inside the workspace, else the distance to the closest reachable point
        (joint-limited least-distance solve, see :meth:`Workspace.reachable`).
        """
        r = self.workspace(finger).reachable(point, tol=tol)
        if np.ndim(point) == 1:
            return bool(r.reachable[0]), float(r.distance[0])
        return r.reachable, r.distance

    # ---- export (handsym.export) ----------------------------------------------------------
    def to_urdf(self, path: str | Path, finger_diameter: float | None = None) -> Path:
        """Write the hand as URDF to ``path`` (metres, radians; root link ``wrist``).

        The file is in the wrist frame (a URDF has no world: attach ``wrist`` with a fixed
        joint of your own). Geometry: the hand's body (:mod:`handsym.body`), the palm's mesh
        written beside the file as ``<path>.palm.stl``; ``finger_diameter`` (mm) gives every
        capsule one diameter instead. Returns the path. See :mod:`handsym.export`.
        """
        from handsym import export

        return export.write_urdf(self._model, path, finger_diameter)

    def to_mjcf(self, path: str | Path, finger_diameter: float | None = None) -> Path:
        """Write the hand as MJCF (MuJoCo) to ``path``; the ``wrist`` body is placed at
        :attr:`wrist_pose`, tip frames are sites ``<finger>_tip``. Returns the path.
        """
        from handsym import export

        return export.write(export.mjcf(self._model, self._wrist_pose, finger_diameter), path)


    # ---- sampling ---------------------------------------------------------------------------
    def motion(self, name: str, n: int = 10, start: ArrayLike | None = None) -> np.ndarray:
        """(n, 25) rad: free motion ``name`` of Section 5.2 (see :mod:`handsym.motions`)."""
        from handsym import motions

        return motions.motion(self, name, n=n, start=start)

    def random_postures(self, n: int, rng: int | np.random.Generator | None = None) -> np.ndarray:
        """(n, 25) postures drawn uniformly within the joint limits."""
        return uniform_postures(self.joint_limits, n, rng)
