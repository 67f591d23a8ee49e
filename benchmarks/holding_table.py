"""The closing table of issue 13: every shipped object x task x hand size -- force closure, ε,
statics verdict, held in MuJoCo, worst drift of the runs that decide (pull, push and hook: the
task's own load; else all seven), most loaded joint and its torque, plus the CPU time of
quality + statics and of the physics check per plan (the machine is shared: CPU time of this
process, ``time.process_time``).

A plan that drops the object and whose grasp lists several ways of making it (``Plan.variant``:
a wrap's obliquities) is planned again with the planner's physics gate (``plan(...,
verify=True)``: the grasp's other ways in the file's order, then the object's other grasps);
when the gate's plan holds the row is that plan's, its "held" cell naming the gate's pick and
its physics time including the gate's planning. (Other drops are not re-planned: the gate's
other grasps are the decision's alternatives, not this table's cases.)

    .venv/bin/python benchmarks/holding_table.py [--markdown] [--object NAME ...] [--size HL/HB ...]
"""

from __future__ import annotations

import argparse
import time

from _timing import hand_size

from handsym import Hand
from handsym.grasp import GraspError, assess, load_library, plan
from handsym.grasp.physics import simulate
from handsym.grasp.planner import gate_again

SIZES = ((165.0, 75.0), (190.0, 90.0), (215.0, 100.0))


def rows(objects=None, sizes=SIZES):
    lib = load_library()
    for hl, hb in sizes:
        hand = Hand(hl, hb)
        for name, obj in lib.items():
            if objects and name not in objects:
                continue
            for task in obj.tasks:
                try:
                    p = plan(hand, obj, task, verify=False)
                except GraspError as exc:
                    yield dict(hand=f"{hl:g}/{hb:g}", object=name, task=task,
                               error=str(exc)[:60])
                    continue
                t0 = time.process_time()
                q = assess.quality(p)
                s = assess.statics(p)
                t1 = time.process_time()
                touch = assess.touches(p)
                r = None if touch else simulate(p)
                gated = ""
                g = gate_again(p, hand, obj, task) if r is not None and not r.held else None
                if g is not None:  # held: every run went (the gate stops only at a drop)
                    gated = g.variant if g.grasp == p.grasp else f"grasp '{g.grasp}'"
                    p, r = g, g.physics
                    q, s = assess.quality(p), assess.statics(p)
                t2 = time.process_time()
                if touch:  # a touch holds nothing: no physics check (assess.TOUCH)
                    yield dict(hand=f"{hl:g}/{hb:g}", object=name, task=task, action=p.action,
                               fc=q.force_closure, eps=q.epsilon, statics=s.feasible,
                               touch=True, ms_qs=(t1 - t0) * 1e3)
                    continue
                w = r.worst
                yield dict(hand=f"{hl:g}/{hb:g}", object=name, task=task, action=p.action,
                           fc=q.force_closure, eps=q.epsilon, statics=s.feasible,
                           verdict=s.verdict, held=r.held, drift_mm=w.drift_mm,
                           drift_deg=w.drift_deg, worst=w.name,
                           joint=s.most_loaded[1] if s.most_loaded else "-",
                           tau=s.most_loaded[2] if s.most_loaded else float("nan"),
                           pen=r.penetration_mm, ms_qs=(t1 - t0) * 1e3, s_phys=t2 - t1,
                           held_dirs=sum(x.held for x in r.runs), decisive=len(r.decisive),
                           gated=gated)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--markdown", action="store_true", help="a Markdown table")
    ap.add_argument("--object", nargs="+", choices=sorted(load_library()), metavar="NAME",
                    help="only these objects (default: every shipped one)")
    ap.add_argument("--size", nargs="+", type=hand_size, default=SIZES, metavar="HL/HB",
                    help="hand sizes in mm (default: 165/75 190/90 215/100)")
    args = ap.parse_args()
    md = args.markdown
    head = ("hand", "object", "task", "action", "FC", "ε", "statics", "held", "dirs held",
            "worst drift (run)", "most loaded joint", "τ N·mm", "overlap t=0", "q+s ms CPU",
            "physics s CPU")
    if md:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
    for r in rows(args.object, args.size):
        if "error" in r:
            cells = (r["hand"], r["object"], r["task"], "GraspError: " + r["error"])
        elif r.get("touch"):
            cells = (r["hand"], r["object"], r["task"], r["action"], "yes" if r["fc"] else "no",
                     f"{r['eps']:.4f}", "no load", "n/a (touch)", "-", "-", "-", "-", "-",
                     f"{r['ms_qs']:.1f}", "-")
        else:
            cells = (r["hand"], r["object"], r["task"], r["action"], "yes" if r["fc"] else "no",
                     f"{r['eps']:.4f}", "ok" if r["statics"] else "infeasible",
                     ("yes" if r["held"] else "no")
                     + (f" (the gate's: {r['gated']})" if r["gated"] else ""),
                     f"{r['held_dirs']}/7" + (" (task decides)" if r["decisive"] == 1 else ""),
                     f"{r['drift_mm']:.0f} mm {r['drift_deg']:.0f}° ({r['worst']})",
                     r["joint"], f"{r['tau']:.0f}", f"{r['pen']:.1f} mm",
                     f"{r['ms_qs']:.1f}", f"{r['s_phys']:.2f}")
        print(("| " + " | ".join(cells) + " |") if md else "  ".join(str(c) for c in cells),
              flush=True)


if __name__ == "__main__":
    main()
