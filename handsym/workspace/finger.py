"""The :class:`Workspace` of one finger: its singular sets, the joint angles on them, and the
public entry points to their surfaces (:mod:`.surfaces`), the envelope (:mod:`.envelope`)
and reachability (:mod:`.reach`). Angles in rad, points in mm (the hand's wrist frame).

The singular sets come from the derivation (:mod:`.sets`): on a Type II set a joint may be
*solved* as a function of the two free ones, by a generated CasADi function; its roots on a
grid of the free joints are found here, all sets of one relation in one call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from handsym import functions, lsq
from handsym.errors import ModelError
from handsym.model import FINGER_NAMES, FINGERS, check_name
from handsym.workspace import envelope as _envelope
from handsym.workspace import reach as _reach
from handsym.workspace.envelope import BoundaryPatch
from handsym.workspace.reach import Reach
from handsym.workspace.sets import SetType, SingularSet, depends, limits_differ, relations, sets_of
from handsym.workspace.surfaces import meshes

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from handsym.hand import Hand

__all__ = ["Workspace", "WHICH"]

#: The surfaces :meth:`Workspace.surfaces` can give: the envelope's or every singular set's.
WHICH = ("boundary", "all")


class Workspace:
    """Singular sets and surfaces of one finger of ``hand`` (built by ``hand.workspace``)."""

    def __init__(self, hand: Hand, finger: str):
        check_name("finger", finger, FINGER_NAMES)
        self._hand = hand
        self.finger = finger
        chain = FINGERS[finger]
        self.joints = chain.joints
        self._n = chain.n_joints
        self._lims = np.asarray(hand.joint_limits)[list(chain.joint_indices)]
        self._neutral = np.asarray(hand.neutral_posture)[list(chain.joint_indices)]
        self._derived_sets = sets_of(finger)
        self._limits_differ = limits_differ(finger, self._lims)
        self._boundary_cache: dict = {}
        self._layout_cache = None

    @property
    def _sets(self) -> tuple[SingularSet, ...]:
        # Derived at the shipped limits: for other limits they would be wrong (sets fixed
        # outside the range, missing ones), so refuse; reachable() does not need them.
        if self._limits_differ:
            raise ModelError(f"the {self.finger}'s singular sets were derived at the shipped "
                             f"joint limits, and this model's differ ({self._limits_differ}); "
                             "only reachable() works for it")
        return self._derived_sets

    def __repr__(self) -> str:
        if self._limits_differ:
            return f"Workspace({self.finger!r}: limits differ from the derived ones)"
        c = self.counts()
        return (f"Workspace({self.finger!r}: {len(self._sets)} singular sets, Type I {c[1]}, "
                f"II {c[2]}, III {c[3]})")

    @property
    def hand(self) -> Hand:
        """The :class:`~handsym.hand.Hand` this workspace belongs to."""
        return self._hand

    @property
    def singular_sets(self) -> tuple[SingularSet, ...]:
        """The finger's derived singular sets, in their index order (see :mod:`.sets`)."""
        return self._sets

    def counts(self) -> dict[int, int]:
        """{type: number of sets}."""
        return {t: sum(s.type == t for s in self._sets) for t in SetType}

    def _check_index(self, i) -> SingularSet:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not (
                0 <= i < len(self._sets)):
            raise ValueError(f"set index must be an integer in 0..{len(self._sets) - 1}, "
                             f"got {i!r}")
        return self._sets[int(i)]

    @staticmethod
    def _check_n(n) -> int:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise ValueError(f"n (mesh size) must be an integer >= 2, got {n!r}")
        return int(n)

    # ---- joint angles on a set ----------------------------------------------------------
    def _base_q(self, s: SingularSet) -> np.ndarray:
        q = self._neutral.copy()
        for j, v in s.fixed.items():
            q[self.joints.index(j)] = v
        return q

    def _grid(self, s: SingularSet, n: int):
        (a0, a1), (b0, b1) = s.free_ranges
        return np.linspace(a0, a1, n), np.linspace(b0, b1, n)

    def _layout(self):
        """Per-set bookkeeping as arrays, built once (the sets and the hand are immutable):
        base postures (S, n_joints), free joint indices (S, 2), solved joint index (S,) or -1,
        free ranges (S, 2, 2)."""
        if self._layout_cache is None:
            base = np.tile(self._neutral, (len(self._sets), 1))
            for s in self._sets:
                for j, v in s.fixed.items():
                    base[s.index, self.joints.index(j)] = v
            free = np.array([[self.joints.index(j) for j in s.free] for s in self._sets])
            solved = np.array([-1 if s.solved is None else self.joints.index(s.solved)
                               for s in self._sets])
            ranges = np.array([s.free_ranges for s in self._sets], dtype=float)
            self._layout_cache = (base, free, solved, ranges)
        return self._layout_cache

    def _grids(self, idx: np.ndarray, n: int):
        """(u1, u2), each (len(idx), n): the :meth:`_grid` of each set in ``idx``."""
        r = self._layout()[3][idx]
        return (np.linspace(r[:, 0, 0], r[:, 0, 1], n, axis=-1),
                np.linspace(r[:, 1, 0], r[:, 1, 1], n, axis=-1))

    def _solved_values(self, sets, n: int) -> dict[int, np.ndarray]:
        """{set index: (n, n) solved joint angle, NaN outside its range} for solved sets."""
        out = {}
        for i, dep, r in self._solved_roots(sets, n):
            if dep == (False, True):
                r = np.broadcast_to(r[None, :], (n, n))
            elif dep == (True, False):
                r = np.broadcast_to(r[:, None], (n, n))
            out[i] = np.array(r)
        return out

    def _solved_roots(self, sets, n: int) -> list:
        """[(set index, dep, r)] for the solved sets among ``sets``, in their order.

        ``r``: the solved joint angle on the set's grid, NaN outside its range; (n,) when the
        relation involves only the first (``dep`` (True, False)) or only the second (False,
        True) free joint, else (n, n). Sets sharing a relation and its fixed joint values share
        the roots (on the first member's grid); all groups of one relation go to its generated
        function in one call.
        """
        groups: dict = {}
        for s in sets:
            if s.solved is None:
                continue
            rel = relations(self.finger)[s.solved_function]
            qf = tuple(s.fixed[j] for j in rel["fixed_order"])
            groups.setdefault((s.solved_function, qf), []).append(s)
        p = self._hand.parameters(self.finger)
        by_function: dict = {}
        for (fname, qf), members in groups.items():
            by_function.setdefault(fname, []).append((qf, members))
        found = {}
        for fname, glist in by_function.items():
            cols, qfs, deps = [], [], []
            for qf, members in glist:
                s0 = members[0]
                u1, u2 = self._grid(s0, n)
                dep = depends(self.finger, fname, tuple(s0.free))
                if dep == (True, False):
                    U = np.vstack([u1, np.full(n, u2[0])])
                elif dep == (False, True):
                    U = np.vstack([np.full(n, u1[0]), u2])
                else:
                    dep = (True, True)
                    U1, U2 = np.meshgrid(u1, u2, indexing="ij")
                    U = np.vstack([U1.ravel(), U2.ravel()])
                cols.append(U)
                qfs.append(np.repeat(np.array(qf, dtype=float).reshape(-1, 1), U.shape[1],
                                     axis=1))
                deps.append(dep)
            # the hand's backend (compiled C when available): one row per grid point
            (roots,) = functions.evaluate(fname, np.hstack(cols).T, np.hstack(qfs).T, p,
                                           backend=self._hand.backend)
            roots = roots[:, :, 0].T  # (2 roots, points)
            # one relation solves one joint: one range for all its columns
            lo, hi = self._lims[self.joints.index(glist[0][1][0].solved)]
            r = roots.copy()  # NaN: no real root (np.mod is slow on NaN, so skip them)
            fin = np.isfinite(r)
            r[fin] = np.mod(r[fin] + math.pi, 2 * math.pi) - math.pi
            r = np.where((r >= lo - 1e-9) & (r <= hi + 1e-9), np.clip(r, lo, hi), np.nan)
            start = 0
            for (_, members), U, dep in zip(glist, cols, deps):
                rg = r[:, start:start + U.shape[1]]
                start += U.shape[1]
                for s in members:
                    found[s.index] = (dep, rg[s.branch] if dep != (True, True)
                                      else rg[s.branch].reshape(n, n))
        return [(s.index, *found[s.index]) for s in sets if s.solved is not None]

    def postures(self, i: int, n: int = 64) -> np.ndarray:
        """(n, n, n_joints) joint angles (rad) of set ``i`` on an n×n grid of its free joints.

        Rows follow the first free joint, columns the second, from lower to upper limit.
        Where a solved joint has no root within its range the row is NaN.
        """
        s = self._check_index(i)
        n = self._check_n(n)
        q = np.broadcast_to(self._base_q(s), (n, n, self._n)).copy()
        u1, u2 = self._grid(s, n)
        q[:, :, self.joints.index(s.free[0])] = u1[:, None]
        q[:, :, self.joints.index(s.free[1])] = u2[None, :]
        if s.solved is not None:
            r = self._solved_values([s], n)[s.index]
            q[:, :, self.joints.index(s.solved)] = r
            q[np.isnan(r)] = np.nan
        return q

    # ---- surfaces (handsym.workspace.surfaces) ------------------------------------------
    def surface(self, i: int, n: int = 64) -> np.ndarray:
        """(n, n, 3) fingertip positions (mm, wrist frame) on singular set ``i``.

        Grid as in :meth:`postures`; NaN where a solved joint leaves its range.
        """
        s = self._check_index(i)
        n = self._check_n(n)
        return meshes(self, [s], n)[s.index]

    def surfaces(self, n: int = 64, which: str = "all") -> dict[int, np.ndarray]:
        """{set index: (n, n, 3) mesh} for every set (``which="all"``) or the envelope."""
        check_name("which", which, WHICH)
        n = self._check_n(n)
        if which == "boundary":
            return {b.set_index: b.points for b in self.boundary(n)}
        return meshes(self, self._sets, n)

    def degeneracy(self, i: int, n: int = 16) -> str:
        """"surface", "curve" or "point": the dimension of set ``i``'s image."""
        P = self.surface(i, n)
        t1 = np.gradient(P, axis=0)
        t2 = np.gradient(P, axis=1)
        ok = np.isfinite(P).all(axis=-1)
        if not ok.any():
            return "empty"
        area = np.linalg.norm(np.cross(t1, t2), axis=-1)[ok]
        length = np.maximum(np.linalg.norm(t1, axis=-1), np.linalg.norm(t2, axis=-1))[ok]
        scale = float(np.nanmax(length)) if np.isfinite(length).any() else 0.0
        if not np.isfinite(area).any() or np.nanmax(area) <= 1e-9 * max(scale, 1.0) ** 2:
            return "point" if scale <= 1e-9 else "curve"
        return "surface"

    # ---- envelope (handsym.workspace.envelope) -------------------------------------------
    def boundary(self, n: int = 64, step: float = 1.0, probes: int = 24,
                 progress: Callable[[int, int], object] | None = None
                 ) -> tuple[BoundaryPatch, ...]:
        """The patches of the singular surfaces that lie on the workspace envelope.

        A surface point is kept when one normal direction is blocked to first order and its
        patch passes the perturbation test: of ``probes`` points spread over the patch and
        stepped ``step`` mm outward, at least one is not reachable (more than step/4 away from
        the workspace, by the least-distance solve of :meth:`reachable` without its IK
        refinement, so that a doubtful patch is kept rather than dropped).
        ``progress(done, total)``, if given, is called before each set (long at large ``n``).
        """
        return _envelope.boundary(self, self._check_n(n), step, probes, progress)

    # ---- reachability (handsym.workspace.reach) -------------------------------------------
    def reachable(self, points: ArrayLike, tol: float = 1e-3, starts: int = 4,
                  iterations: int = lsq.MAX_ITERATIONS) -> Reach:
        """Whether the fingertip reaches each point; see :func:`.reach.reachable`."""
        return _reach.reachable(self, points, tol, starts, iterations)

    # ---- plotting -------------------------------------------------------------------------
    def plot(self, ax: Axes | None = None, which: str = "boundary", n: int = 32,
             view: tuple[float, float] | None = (20, -60), hand_posture: ArrayLike | None = None,
             alpha: float = 0.35) -> Axes:
        """Draw the surfaces (colour by type) and the hand skeleton on a 3-D axis; see
        :func:`handsym.plotting.plot_workspace`."""
        from handsym.plotting import plot_workspace

        return plot_workspace(self, ax, which, n, view, hand_posture, alpha)
