"""Joint angles that put one fingertip on a target (inverse kinematics, thesis 3.5, 6.2).

Examples:
  handsym ik --finger index --target -7.3 59.9887 -77.4 --frame local --hl 200
  handsym ik --finger index --target -11.22 152.341 -77.4 --hl 200 --coupled --method newton
  handsym ik --finger ring --target 30 170 -40 --objective discomfort --json

The target is in mm; angles are printed in degrees. The exit status is 0 when the fingertip
reached the target (within --tol mm, every joint within its limits), 1 when it did not.
"""

from __future__ import annotations

import json
import math

from handsym.cli.common import add_hand_arguments, hand_from_args
from handsym.ik import METHODS, OBJECTIVES
from handsym.model import FINGER_NAMES, FINGERS

NAME = "ik"
HELP = "joint angles that put a fingertip on a target (mm)"


def add_arguments(p) -> None:
    p.add_argument("--finger", required=True, choices=FINGER_NAMES)
    p.add_argument("--target", required=True, nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="fingertip target, mm")
    p.add_argument("--frame", choices=("wrist", "local"), default="wrist",
                   help="wrist frame (default) or the finger's base frame (as the thesis)")
    p.add_argument("--method", choices=METHODS, default="ipopt", help="default: ipopt")
    p.add_argument("--objective", choices=OBJECTIVES, default="distance",
                   help="distance (eq. 6.4, default) or discomfort (least deviation from "
                        "the neutral posture with the fingertip on the target)")
    p.add_argument("--coupled", action="store_true",
                   help="impose the joint couplings of eqs. 6.1-6.3 (DIP = 2/3 PIP, ...)")
    p.add_argument("--tol", type=float, default=1e-6, help="success tolerance, mm (1e-6)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_hand_arguments(p)


def run(args) -> int:
    for v in args.target:
        if not math.isfinite(v):
            raise ValueError(f"--target must be finite numbers of mm, got {args.target}")
    hand = hand_from_args(args)
    r = hand.ik(args.finger, args.target, method=args.method, objective=args.objective,
                coupled=args.coupled, frame=args.frame, tol=args.tol)
    joints = FINGERS[args.finger].joints
    numbers = [j + 1 for j in FINGERS[args.finger].joint_indices]
    if args.json:
        print(json.dumps({
            "finger": args.finger, "hl_mm": hand.hl, "hb_mm": hand.hb, "side": hand.side,
            "frame": args.frame, "target_mm": list(args.target), "method": args.method,
            "objective": args.objective, "coupled": args.coupled,
            "q_deg": {n: float(d) for n, d in zip(joints, r.q_deg)},
            "success": r.success, "status": r.status, "distance_mm": r.distance,
            "iterations": r.iterations, "fingertip_mm": r.fingertip.tolist(),
            "message": r.message,
        }, indent=2))
        return 0 if r.success else 1
    print(f"{args.finger} inverse kinematics, {hand.side} hand, HL = {hand.hl:g} mm, "
          f"HB = {hand.hb:g} mm; target ({', '.join(f'{v:g}' for v in args.target)}) mm, "
          f"{args.frame} frame")
    print(f"method {args.method}, objective {args.objective}"
          + (", coupled (eqs. 6.1-6.3)" if args.coupled else ""))
    print()
    print(f"{'joint':<18}{'q':>5}{'deg':>10}")
    for name, k, d in zip(joints, numbers, r.q_deg):
        print(f"{name:<18}{'q' + str(k):>5}{d:10.3f}")
    print()
    print(f"status {r.status}: residual {r.distance:.3g} mm after {r.iterations} iterations"
          + (" (success)" if r.success else " (NOT reached)"))
    if r.message:
        print(r.message)
    return 0 if r.success else 1
