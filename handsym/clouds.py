"""Posture clouds: fixed-seed samples of a chain's joint space and their fingertips, cached.

One cache for every sampled reach pre-filter and every set of starting points: the grasp
planner's whole-hand cloud (:func:`handsym.grasp.ik.cloud`) and a finger workspace's reach
sample (:func:`handsym.workspace.reach.sample_cloud`) are both :func:`posture_cloud`, keyed by
the model's digest, the chain, the size and the backend, and drawn by
:func:`handsym.arrays.uniform_postures` with the one seed :data:`SEED`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from handsym.arrays import uniform_postures
from handsym.cache import ModelCache
from handsym.model import FINGER_NAMES, FINGERS, check_name

if TYPE_CHECKING:
    from handsym.hand import Hand

__all__ = ["SEED", "CHAINS", "posture_cloud"]

#: the seed of every cloud: a cloud is a fixed sample, the same in every process
SEED = 12345

#: what a cloud may be drawn over: the whole hand's 25 joints, or one finger's
CHAINS = ("hand", *FINGER_NAMES)

#: bounded: a population study poses thousands of hands, 6.4 MB per 20,000-posture hand cloud
#: (a finger's 4,096-posture cloud is 0.3 MB); one hand's six clouds fit
_CLOUDS = ModelCache("posture clouds", maxsize=8)


def posture_cloud(hand: Hand, chain: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` postures drawn uniformly within ``hand``'s joint limits and their fingertips
    (the hand's wrist frame, mm), computed once per model digest, chain, size and backend.

    ``chain="hand"``: ((n, 25) rad, (n, 5, 3) mm). A finger's name: its joints only, with the
    2^m corners of its joint box after the draws (the envelope is made of joints at limits):
    ((n + 2^m, m) rad, (n + 2^m, 3) mm).
    """
    check_name("chain", chain, CHAINS)

    def compute():
        if chain == "hand":
            Q = uniform_postures(hand.joint_limits, n, rng=SEED)
            return Q, hand.fingertips(Q)
        lims = np.asarray(hand.joint_limits)[list(FINGERS[chain].joint_indices)]
        Q = uniform_postures(lims, n, rng=SEED)
        corners = np.array(np.meshgrid(*[[a, b] for a, b in lims], indexing="ij"))
        Q = np.vstack([Q, corners.reshape(len(lims), -1).T])
        return Q, hand.fingertip(chain, Q)

    return _CLOUDS.get(hand.model, (chain, int(n), hand.backend), compute)
