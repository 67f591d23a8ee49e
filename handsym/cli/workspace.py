"""Workspace of one finger (thesis Chapter 4): list its singular sets or plot its surfaces.

Examples:
  handsym workspace thumb --list
  handsym workspace ring --plot ring.png --which all
"""

from __future__ import annotations

import math
from pathlib import Path

from handsym.cli.common import add_hand_arguments, hand_from_args
from handsym.model import FINGER_NAMES

NAME = "workspace"
HELP = "singular sets of a finger's workspace (list, or plot the envelope / all surfaces)"


def add_arguments(p) -> None:
    p.add_argument("finger", choices=FINGER_NAMES)
    p.add_argument("--list", action="store_true", help="print every singular set (degrees)")
    p.add_argument("--type", type=int, choices=(1, 2, 3), default=None,
                   help="with --list: only sets of this type")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE",
                   help="draw the surfaces into FILE (PNG/PDF/SVG by extension)")
    p.add_argument("--which", choices=("boundary", "all"), default="boundary",
                   help="with --plot: the envelope only (default) or every singular surface")
    p.add_argument("--n", type=int, default=24, help="mesh size per surface (default 24)")
    add_hand_arguments(p)


def run(args) -> int:
    hand = hand_from_args(args)
    ws = hand.workspace(args.finger)
    c = ws.counts()
    print(f"{args.finger}: {len(ws.singular_sets)} singular sets "
          f"(Type I {c[1]}, Type II {c[2]}, Type III {c[3]})")
    if args.list:
        for s in ws.singular_sets:
            if args.type is None or s.type == args.type:
                (a0, a1), (b0, b1) = s.free_ranges
                print(f"  {s}  [{math.degrees(a0):g}..{math.degrees(a1):g}] x "
                      f"[{math.degrees(b0):g}..{math.degrees(b1):g}] deg")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(12, 6))
        for k, view in enumerate(((20, -60), (70, -90))):
            ax = fig.add_subplot(1, 2, k + 1, projection="3d")
            ws.plot(ax, which=args.which, n=args.n, view=view)
        fig.tight_layout()
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot, dpi=110)
        plt.close(fig)
        print(f"wrote {args.plot}")
    return 0
