"""The grasp planner per library object × task × hand size: result and the checks' worst values.

Per case (``plan(hand, obj, task, strict=False, verify=False)``): the result (the action on the
part, or the refusal's reason), the deepest penetration of the body into the object (mm, its
limit: the segment's pad depth), the smallest finger–finger clearance (mm, negative: pressed
together; the limit is minus two pad depths plus the neighbouring fingers' overlap at the
MCPs), the height of the hand's lowest point above the support (mm; "-" without one), the
thumb's opposition (deg; between the hands for a two-handed grasp) and where the planner's
grasp differs from the thesis's placement (the object file's site): the plan's notes saying
so. A refused plan's values are its nearest grasp's (``Plan.checks``), when it made one.

Run: ``python benchmarks/grasp_table.py [HL/HB ...]`` (default 165/75 190/90 215/100).
"""

from __future__ import annotations

import argparse
import time

from _timing import hand_size

from handsym.grasp import library_names, load_object, plan
from handsym.hand import Hand

SIZES = ((165.0, 75.0), (190.0, 90.0), (215.0, 100.0))
#: the plan notes that say where the grasp differs from the file's (the thesis's) placement
_DIFFERS = ("found by the planner", "not the thesis's", "above the equator", "fit the opening",
            "curled onto",
            "slid", "backed off", "fanned", "finds no", "kept clear", "rests on the face")


def _value(p, name):
    vals = [c.value for c in p.checks if c.name == name and c.value is not None]
    if not vals:
        return "-"
    worst = max(vals) if name == "penetration" else min(vals)
    return f"{worst:.1f}"


def _differs(p) -> str:
    notes = [s.strip() for s in p.explanation.splitlines()
             if any(k in s for k in _DIFFERS) and not s.startswith("verdict")]
    return "; ".join(dict.fromkeys(notes)) or "the file's site"


HEADER = ["| HL/HB | object | task | result | plan (s) | penetration (mm) | finger-finger (mm)"
          " | support (mm) | opposition (deg) | differs from the file's site |",
          "|---|---|---|---|---|---|---|---|---|---|"]


def rows(sizes=SIZES):
    """The table's rows (printed as they come), after :data:`HEADER`."""
    out = []
    for hl, hb in sizes:
        hand = Hand(hl=hl, hb=hb)
        for name in library_names():
            obj = load_object(name)
            for task in obj.tasks:
                t = time.perf_counter()
                p = plan(hand, obj, task, strict=False, verify=False)
                dt = time.perf_counter() - t
                res = f"{p.action} on the {p.part}" if p.feasible else f"refused ({p.reason})"
                out.append(f"| {hl:g}/{hb:g} | {name} | {task} | {res} | {dt:.1f} | "
                           f"{_value(p, 'penetration')} | {_value(p, 'finger-finger')} | "
                           f"{_value(p, 'support')} | {_value(p, 'opposition')} | "
                           f"{_differs(p) if p.feasible else p.explanation.splitlines()[-1]} |")
                print(out[-1], flush=True)
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sizes", nargs="*", type=hand_size, metavar="HL/HB",
                    help="hand sizes in mm (default: 165/75 190/90 215/100)")
    sizes = ap.parse_args().sizes or SIZES
    print("\n".join(HEADER))
    rows(sizes)
