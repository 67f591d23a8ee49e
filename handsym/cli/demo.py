"""Run handsym's main job end to end and write its figures and tables into a folder.

Each capability adds a step to ``STEPS`` (a function ``step(hand, out_dir) -> list of lines``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from handsym.cli.common import add_hand_arguments, hand_from_args
from handsym.model import FINGER_NAMES

NAME = "demo"
HELP = "run the main job end to end, writing figures into a folder"


def add_arguments(p) -> None:
    p.add_argument("--out", type=Path, default=Path("handsym-demo"),
                   help="folder to write into (default: ./handsym-demo)")
    add_hand_arguments(p)


def forward_kinematics(hand, out: Path) -> list[str]:
    from handsym.plotting import plot_posture

    q = hand.neutral_posture
    tips = hand.fingertips(q)
    (out / "fingertips_neutral.json").write_text(json.dumps(
        {"frame": "wrist", "units": "mm", "hl_mm": hand.hl, "hb_mm": hand.hb,
         "fingertips": {f: tips[k].tolist() for k, f in enumerate(FINGER_NAMES)}}, indent=2))
    plot_posture(hand, q, out / "neutral_posture.png",
                 title=f"Neutral posture (thesis Table 3.3), HL {hand.hl:g} mm, HB {hand.hb:g} mm")
    fist = hand.neutral_posture.copy()
    for f in ("index", "middle", "ring", "small"):
        for j, deg in (("mcp_flex", 75), ("pip_flex", 95), ("dip_flex", 60)):
            fist[hand.joint_names.index(f"{f}_{j}")] = np.radians(deg)
    plot_posture(hand, fist, out / "flexed_posture.png", title="Fingers flexed")
    lines = ["neutral posture, fingertips (wrist frame, mm):"]
    lines += [f"  {f:<7} {x:9.2f} {y:9.2f} {z:9.2f}" for f, (x, y, z) in zip(FINGER_NAMES, tips)]
    t0 = time.perf_counter()
    Q = hand.random_postures(100_000, rng=0)
    hand.fingertips(Q)
    dt = time.perf_counter() - t0
    lines.append(f"forward kinematics of 100000 random postures in {dt * 1e3:.0f} ms")
    lines.append("wrote fingertips_neutral.json, neutral_posture.png, flexed_posture.png")
    return lines


def backends(hand, out: Path) -> list[str]:
    """The compiled backend beside CasADi's virtual machine on the same batch."""
    from handsym import Hand, _functions

    used = _functions.backend_name("hand_fingertips", hand.backend)
    Q = hand.random_postures(20_000, rng=1)
    vm = Hand.from_model(hand.model, hand.wrist_pose, backend="vm")
    lines = [f"backend in use: {used} (asked for {hand.backend!r})"]
    for label, h in (("this hand's backend", hand), ("CasADi virtual machine", vm)):
        h.fingertips(Q[:10])
        t0 = time.perf_counter()
        tips = h.fingertips(Q)
        dt = time.perf_counter() - t0
        lines.append(f"{label:<24} {len(Q) / dt / 1e6:6.2f} M postures/s")
    lines.append(f"largest difference between the two: "
                 f"{np.abs(tips - hand.fingertips(Q)).max():.1e} mm")
    return lines


#: The demo's steps, in order: (title, function).
STEPS = [("forward kinematics", forward_kinematics), ("compiled backend", backends)]


def run(args) -> int:
    hand = hand_from_args(args)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    print(f"handsym demo: {hand!r}; writing into {out.resolve()}")
    for k, (title, step) in enumerate(STEPS, 1):
        t0 = time.perf_counter()
        print(f"[{k}/{len(STEPS)}] {title}")
        for line in step(hand, out):
            print("    " + line)
        print(f"    ({time.perf_counter() - t0:.1f} s)")
    print(f"done: figures and tables are in {out.resolve()}")
    return 0
