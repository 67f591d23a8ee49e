"""Matplotlib drawings of the hand skeleton (dorsal and lateral views, axes in mm)."""

from __future__ import annotations

import numpy as np

FINGER_COLOURS = {"thumb": "tab:red", "index": "tab:orange", "middle": "tab:green",
                  "ring": "tab:blue", "small": "tab:purple"}

#: (name, the two wrist-frame axes shown, axis labels)
VIEWS = {
    "dorsal": ((0, 1), ("x (mm, toward the ulna)", "y (mm, toward the fingers)")),
    "lateral": ((1, 2), ("y (mm, toward the fingers)", "z (mm, dorsal)")),
    "frontal": ((0, 2), ("x (mm, toward the ulna)", "z (mm, dorsal)")),
}


def skeleton_points(hand, q, frame: str = "wrist") -> dict[str, np.ndarray]:
    """Per finger, the chain of points wrist origin -> base -> joint origins -> fingertip (k, 3).

    Coincident points (zero-length D-H links) are dropped.
    """
    origin = hand.wrist_pose[:3, 3] if frame == "world" else np.zeros(3)
    return {finger: np.vstack([origin, P])
            for finger, P in hand.joint_positions(q, frame=frame).items()}


def draw_hand(ax, hand, q, view: str = "dorsal", frame: str = "wrist", linewidth: float = 3.0,
              alpha: float = 1.0, label: bool = True):
    """Draw the skeleton of ``hand`` in posture ``q`` (25,) rad on a 2-D matplotlib axis."""
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; valid: {', '.join(VIEWS)}")
    (i, j), (xl, yl) = VIEWS[view]
    pts = skeleton_points(hand, q, frame)
    for finger, P in pts.items():
        ax.plot(P[1:, i], P[1:, j], "-o", color=FINGER_COLOURS[finger], lw=linewidth, ms=4,
                alpha=alpha, label=finger if label else None)
        ax.plot(P[:2, i], P[:2, j], ":", color="grey", lw=1, alpha=alpha)
        ax.plot(P[-1, i], P[-1, j], "*", color=FINGER_COLOURS[finger], ms=10, alpha=alpha)
    ax.plot([pts["thumb"][0, i]], [pts["thumb"][0, j]], "ks", ms=6)
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    return ax


def plot_posture(hand, q=None, path=None, title: str | None = None,
                 views=("dorsal", "lateral")):
    """A figure with the hand drawn in ``views``; saved to ``path`` if given. Returns the figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    q = hand.neutral_posture if q is None else q
    fig, axes = plt.subplots(1, len(views), figsize=(6 * len(views), 6))
    axes = np.atleast_1d(axes)
    for ax, view in zip(axes, views):
        draw_hand(ax, hand, q, view=view)
        ax.set_title(f"{view} view ({hand.side} hand)")
    axes[0].legend(loc="lower right", fontsize=8)
    fig.suptitle(title or f"HL = {hand.hl:g} mm, HB = {hand.hb:g} mm, wrist frame")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
