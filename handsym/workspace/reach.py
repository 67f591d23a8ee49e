"""Can a finger's tip reach a point? The least-distance solve behind ``Workspace.reachable``.

From the postures of a fixed sample (4096 uniform postures within the limits plus the corners
of the joint box, seeded) whose fingertips lie nearest each point, the joint-limited
least-squares core (:mod:`handsym.lsq`, monotone, damped Newton steps) finds the closest
fingertip position; points not reached are confirmed with the IK solver. Points in mm (the
hand's wrist frame), angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from handsym import backend_function, lsq
from handsym.clouds import posture_cloud
from handsym.errors import InputError
from handsym.frames import mirror_points
from handsym.ik.newton import newton_function

if TYPE_CHECKING:
    from handsym.workspace.finger import Workspace

__all__ = ["Reach", "reachable", "closest", "sample_cloud"]


@dataclass(frozen=True)
class Reach:
    """Result of :meth:`Workspace.reachable` for N points."""

    reachable: np.ndarray  #: (N,) bool
    distance: np.ndarray  #: (N,) mm to the closest reachable point (0 inside)
    q: np.ndarray  #: (N, n) the finger's joint angles of that closest point (rad)


def sample_cloud(ws: Workspace) -> tuple[np.ndarray, np.ndarray]:
    """The fixed posture sample of ``ws``'s finger, (k, n) rad, and its fingertips (k, 3) mm:
    4096 draws and the corners of its joint box, the finger's
    :func:`handsym.clouds.posture_cloud` (cached per model)."""
    return posture_cloud(ws.hand, ws.finger, 4096)


def reachable(ws: Workspace, points: ArrayLike, tol: float = 1e-3, starts: int = 4,
              iterations: int = lsq.MAX_ITERATIONS) -> Reach:
    """Whether the fingertip reaches each point (mm, the hand's wrist frame).

    Joint-limited least-distance solve (:mod:`handsym.lsq`, at most ``iterations``) from the
    ``starts`` postures of a fixed sample whose fingertips are nearest to the point, confirmed
    by Newton IK where not reached. ``distance`` is the distance from the point to the closest
    fingertip position found (0 when reached within ``tol`` mm).
    """
    X = np.asarray(points, dtype=float) if not isinstance(points, np.ndarray) else points
    single = X.ndim == 1
    X = np.atleast_2d(X)
    if X.ndim != 2 or X.shape[1] != 3 or X.size == 0:
        raise InputError(f"points must have shape (3,) or (N, 3) in mm, got {np.shape(points)}")
    if not np.isfinite(X).all():
        raise InputError("points must be finite (mm)")
    dist, qbest = closest(ws, X, tol, starts, iterations)
    far = np.nonzero(dist > tol)[0]
    if len(far):  # confirm with the IK core's joint-limited closest-point solve
        res = ws.hand.ik(ws.finger, X[far], method="newton", objective="distance", tol=tol)
        for m, r in zip(far, res):
            if r.distance < dist[m]:
                dist[m] = r.distance
                qbest[m] = r.q
    ok = dist <= tol
    dist = np.where(ok, 0.0, dist)
    if single:
        return Reach(ok[:1], dist[:1], qbest[:1])
    return Reach(ok, dist, qbest)


@cache
def _closest_function(finger: str, backend: str):
    """The monotone Newton iteration of ``finger``, compiled unless ``backend`` is "vm"."""
    return backend_function.compiled(newton_function(finger, False, monotone=True), backend)


def closest(ws: Workspace, X: np.ndarray, tol: float = 1e-3, starts: int = 4,
            iterations: int = lsq.MAX_ITERATIONS) -> tuple[np.ndarray, np.ndarray]:
    """(distance (N,) mm, q (N, n) rad) by the joint-limited least-squares core
    (:mod:`handsym.lsq`) from the ``starts`` nearest postures of a fixed sample."""
    Qc, Pc = sample_cloud(ws)
    N = len(X)
    d2 = ((X[:, None, :] - Pc[None, :, :]) ** 2).sum(-1)
    k = min(starts, len(Qc))
    nearest = np.argpartition(d2, k - 1, axis=1)[:, :k]
    T = np.repeat(X, k, axis=0)
    if ws.hand.side == "left":
        T = mirror_points(T)  # solve in the right-hand frame
    # far = inf: damped Newton steps throughout (a closest point is a minimum of a
    # non-zero residual, where steepest descent crawls), accepted only where closer
    res = lsq.solve(_closest_function(ws.finger, ws.hand.backend), T,
                    Qc[nearest].reshape(-1, ws._n), ws._lims[:, 0], ws._lims[:, 1],
                    ws.hand.parameters(ws.finger), stop=tol * 1e-3, far=np.inf,
                    max_iterations=iterations)
    dist = res.distance.reshape(N, k)
    best = dist.argmin(axis=1)
    return dist[np.arange(N), best], res.z.reshape(N, k, ws._n)[np.arange(N), best]
