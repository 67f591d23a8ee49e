"""List the objects shipped with handsym (or describe object files): parts, tasks, weight.

Examples:
  handsym objects
  handsym objects mug
  handsym objects my_objects/cup.toml
"""

from __future__ import annotations

__all__ = ["NAME", "HELP", "add_arguments", "run"]

NAME = "objects"
HELP = "list the grasping library's objects and their tasks"


def add_arguments(p) -> None:
    p.add_argument("names", nargs="*", help="objects to describe (default: the whole library)")


def run(args) -> int:
    from handsym.cli.common import load_object_arg
    from handsym.grasp import library_names

    objs = [load_object_arg(n) for n in (args.names or library_names())]  # errors first
    print(f"{'object':<12}{'tasks':<16}{'parts':<24}{'V (cm³)':>9}{'W (N)':>8}  description")
    for o in objs:
        print(f"{o.name:<12}{', '.join(o.tasks):<16}{', '.join(o.parts):<24}"
              f"{o.volume / 1e3:9.1f}{o.weight:8.2f}  {o.description}")
        if args.names:
            for g, s in o.grasps.items():
                print(f"    grasp {g}: {s.action} on the {s.part} ({s.method})")
            auto = not o.decision.perceptrons and list(o.grasps) == ["auto"]
            inputs = ", ".join(o.decision.encoding) or (
                "none (the file gives no [decision]: one grasp type, the planner's)" if auto
                else "none (the [decision] encodes no attribute: the same grasp type for "
                "every task)")
            print(f"    decision inputs: {inputs}")
    return 0
