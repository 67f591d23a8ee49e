"""Forward kinematics of a hand model through the evaluation layer: every finger's frames.

One function, :func:`finger_frames`, for everything that needs the posed frames of a
:class:`~handsym.model.HandModel` without a :class:`~handsym.hand.Hand`: ``Hand.frames``
delegates to it (and adds the world frame), and the exporters call it directly, so they
depend on the model and :mod:`handsym.functions`, not on ``Hand``.
"""

from __future__ import annotations

import numpy as np

from handsym import functions
from handsym.arrays import FINGER_SLICES
from handsym.frames import mirror_pose
from handsym.model import FINGERS, HandModel

__all__ = ["finger_frames"]


def finger_frames(model: HandModel, Q: np.ndarray,
                  backend: str | None = None) -> dict[str, np.ndarray]:
    """Every frame of every finger of ``model`` at the postures ``Q`` (N, 25) rad, in the
    hand's wrist frame (a left hand's mirrored): ``{finger: (N, n + 1, 4, 4)}``, mm.

    Entry 0 is the finger's base frame (D-H frame 0), entry k the frame after its k-th joint;
    the last is the fingertip frame. ``Q`` is not validated (:func:`handsym.arrays.as_postures`
    is the callers' check); ``backend`` as in :func:`handsym.functions.evaluate`.
    """
    out = {}
    for finger, chain in FINGERS.items():
        k = chain.n_joints + 1
        (M,) = functions.evaluate(f"{finger}_frames", Q[:, FINGER_SLICES[finger]],
                                   model.parameters[finger], backend=backend)
        # M (N, 4, 4k) views a (N, 4k, 4) buffer: column-major 4x4 blocks side by side
        T = M.swapaxes(1, 2).reshape(-1, k, 4, 4).swapaxes(2, 3)  # (N, k, 4, 4)
        out[finger] = mirror_pose(T) if model.side == "left" else T
    return out
