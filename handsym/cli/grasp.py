"""Plan a task-oriented grasp of an object (thesis Chapters 5-6, the flowchart of Figure 5.7).

The object is a library name (see `handsym objects`) or the path of a TOML object file. The
decision's attributes default to the object's own; give them to override.

Examples:
  handsym grasp mug --task drink
  handsym grasp mug --task move --temperature hot --plot mug.png
  handsym grasp basketball --task hold --json
  handsym grasp my_objects/cup.toml --task drink
  handsym grasp joystick --task pull --simulate --rollout joystick_rollout.png
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from handsym.cli.common import (
    add_hand_arguments,
    add_object_task_arguments,
    decision_inputs,
    hand_from_args,
    load_object_arg,
)
from handsym.cli.paths import image_formats, output_file

__all__ = ["NAME", "HELP", "add_arguments", "run"]

NAME = "grasp"
HELP = "plan the grasp of an object for a task (decision, wrist pose, 25 joint angles)"


def add_arguments(p) -> None:
    add_object_task_arguments(p)
    p.add_argument("--keep-wrist", action="store_true",
                   help="keep the wrist at the world origin and only check reachability "
                        "(default: place the wrist for the grasp)")
    p.add_argument("--plot", type=Path, default=None,
                   help="draw the grasp into this image (PNG/PDF/SVG by extension)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--simulate", action="store_true",
                   help="check in MuJoCo that the grasp holds (task load and gravity along "
                        "the hand's ±x, ±y, ±z); one that drops the object is made the other "
                        "ways its file lists (a wrap's oblique_deg angles), as the planner's "
                        "physics gate does, the first that holds shown")
    p.add_argument("--rollout", type=Path, default=None,
                   help="with --simulate: draw the keyframes of the worst run into this image")
    add_hand_arguments(p)


def run(args) -> int:
    from handsym.grasp import GraspError, plan
    from handsym.grasp.planner import gate_again

    if args.rollout is not None and not args.simulate:
        raise ValueError("--rollout draws the physics check: give --simulate too")
    hand = hand_from_args(args)
    _note_size(hand)
    if args.plot is not None:
        output_file(args.plot, "--plot", image_formats())
    if args.rollout is not None:
        output_file(args.rollout, "--rollout", image_formats())
    obj = load_object_arg(args.object)
    attrs = decision_inputs(args)
    try:
        p = plan(hand, obj, args.task, place_wrist=not args.keep_wrist, verify=False, **attrs)
    except GraspError as exc:
        if args.json:
            print(json.dumps({"object": obj.name, "task": args.task, "error": str(exc)}))
        else:
            print(f"handsym grasp: no grasp: {exc}")
            for opt, path in (("--plot", args.plot), ("--rollout", args.rollout)):
                if path is not None:
                    print(f"no figure written to {path} ({opt}): there is no grasp to draw")
        return 1
    mechanics = None
    if p.reachable:
        from handsym.grasp.assess import report, verify

        if args.simulate:
            p = verify(p, verdict_only=False)
            if p.verified is False:  # the grasp's other ways, as plan()'s gate makes them
                p = gate_again(p, hand, obj, args.task, place_wrist=not args.keep_wrist,
                               **attrs) or p
        mechanics = report(p, rollout_figure=args.rollout)
    if args.plot is not None and p.reachable:
        from handsym.grasp.plotting import plot_plan

        plot_plan(p, obj, hand, path=args.plot)
    if args.json:
        print(json.dumps(p.to_dict() | (mechanics[1] if mechanics else {}), indent=2))
        return 0 if p.reachable else 1
    print(f"{obj.name}, task {args.task}: {p.action} on the {p.part} with "
          f"{p.hands} hand{'s' if p.hands > 1 else ''} ({', '.join(p.fingers)})"
          + (_verdict(p) if p.reachable else ""))
    print()
    print(p.explanation)
    if not p.reachable:
        if args.simulate:
            print("physics: not checked (the object is out of reach)")
        for opt, path in (("--plot", args.plot), ("--rollout", args.rollout)):
            if path is not None:
                print(f"no figure written to {path} ({opt}): the object is out of reach")
        return 1
    from handsym.model import JOINT_NAMES

    for hg in p.hand_grasps:
        print()
        print(f"{hg.side} hand: wrist at {[round(float(x), 1) for x in hg.world_T_wrist[:3, 3]]}"
              " mm (world)")
        print(f"  {'joint':<18}{'deg':>8}")
        for n, v in zip(JOINT_NAMES, hg.q):
            print(f"  {n:<18}{math.degrees(v):8.2f}")
        print(f"  {'contact':<18}{'target (mm)':>26}{'achieved (mm)':>28}{'gap':>8}")
        for c in hg.contacts:
            t = " ".join(f"{x:8.1f}" for x in c.target)
            a = " ".join(f"{x:8.1f}" for x in c.achieved)
            print(f"  {c.finger + ' ' + c.segment:<18}{t:>26}{a:>28}{c.distance:8.3f}")
    print()
    print(mechanics[0])
    if args.rollout is not None and getattr(p, "physics", None) is None:
        print(f"\nno figure written to {args.rollout} (--rollout): the physics check did not "
              "run (its line in the explanation says why)")
    if args.plot is not None:
        print(f"\nwrote {args.plot}")
    return 0


def _note_size(hand) -> None:
    """A hand outside the sizes the planner is built and tested for is planned anyway (a
    population's tails are), with a note on stderr saying so."""
    from handsym.population.distributions import SUPPORTED_HB, SUPPORTED_HL, supported

    if not supported(hand.hl, hand.hb):
        print(f"handsym grasp: note: HL {hand.hl:g} mm, HB {hand.hb:g} mm is outside the sizes "
              f"the planner is built and tested for (HL {SUPPORTED_HL[0]:g}-"
              f"{SUPPORTED_HL[1]:g} mm, HB {SUPPORTED_HB[0]:g}-{SUPPORTED_HB[1]:g} mm); "
              "planned anyway", file=sys.stderr)


def _verdict(p) -> str:
    """The mechanics' verdict for the headline: whether the statics can hold the task's load
    and, when simulated, whether MuJoCo held it (the details follow the explanation)."""
    out = ""
    statics = getattr(p, "statics", None)
    if statics is not None and not statics.feasible:
        out += "; the contacts cannot hold its load (statics, below)"
    held = getattr(p, "verified", None)
    if held is not None:
        out += "; held in MuJoCo" if held else "; NOT held in MuJoCo (physics, below)"
    return out
