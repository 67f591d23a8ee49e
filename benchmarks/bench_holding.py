"""Grasps that hold: time of the quality + statics and of the physics check per plan.

Per library object x task the planner makes (HL 190 mm, HB 90 mm; plans made once with
``verify=False``; a refused case is listed as such): the median of R runs of the plan's contact
set (the planner's contacts and the palm's, :func:`assess.contact_set`, recomputed each run)
+ ``assess.quality`` (qhull's hull of the wrench space) + ``assess.statics`` (HiGHS's
least-effort LP, the joint torques); target <= 20 ms. And of the full physics protocol
``simulate(plan, early_exit=False)`` (7 runs of 0.2 s closing + 2 s at 2 ms: 7700 steps, the
squeeze's LPs included) on its default two threads (the runs side by side: the issue's target
is <= 1.5 s per plan on 2 cores, so the figure is the wall time, the process's CPU time
beside it), and on one thread (CPU time), beside a baseline measured in the same run: MuJoCo's
``mj_step`` alone for the same steps of the same scene, on one thread.

The machine may be shared (2 cores): the quality and one-thread figures are CPU times of this
process (``time.process_time``), which a busy machine inflates less than wall time; wall time
is given beside them. The two-thread wall time needs both cores free: run it on a quiet machine.

Run: ``python benchmarks/bench_holding.py [R]`` (default 3 runs per case).
"""

from __future__ import annotations

import statistics
import time

from handsym.grasp import GraspError, assess, library_names, load_object, plan
from handsym.grasp.physics import DURATION, SETTLE, TIMESTEP, _hands, scene_xml, simulate
from handsym.hand import Hand


def _times(fn, runs: int) -> tuple[float, float]:
    """Median (CPU s, wall s) of ``runs`` calls of ``fn()``."""
    cpu, wall = [], []
    for _ in range(runs):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(cpu), statistics.median(wall)


def _mechanics(p):
    object.__setattr__(p, "_contact_set", None)  # the contact set is part of the work
    return assess.quality(p), assess.statics(p)


def _steps_only(p) -> None:
    import mujoco
    import numpy as np

    m = mujoco.MjModel.from_xml_string(scene_xml(p, _hands(p), p.hand_grasps))
    d = mujoco.MjData(m)
    n = int(round((DURATION + SETTLE) / TIMESTEP))
    q = np.concatenate([hg.q for hg in p.hand_grasps])
    for _ in range(7):  # the same start as simulate's runs: the plan's posture, gravity -z
        mujoco.mj_resetData(m, d)
        d.qpos[:len(q)] = q
        d.ctrl[:] = m.actuator_user[:, 0]
        m.opt.gravity[:] = (0.0, 0.0, -9.80665)
        mujoco.mj_step(m, d, nstep=n)


def run(runs: int = 3) -> str:
    hand = Hand()
    rows = ["## Grasps that hold (quality, statics, physics)", "",
            f"Median of {runs} runs, HL 190 mm, HB 90 mm. Quality + statics, the physics on one "
            "thread and the baseline: CPU time of the process (wall time in brackets). Physics: "
            "the full protocol (task load + six directions, 0.2 s closing + 2 s each at 2 ms, no "
            "early exit); on 2 threads (the default, the runs side by side): wall time (CPU time "
            "of both threads in brackets); baseline: `mj_step` alone for the same 7700 steps "
            "from the same start, one thread.", "",
            "| object | task | contacts | contact set + quality + statics (ms) | physics, 2 "
            "threads: wall (CPU) (s) | physics, 1 thread (s) | mj_step baseline (s) |",
            "|---|---|---|---|---|---|---|"]
    for name in library_names():
        obj = load_object(name)
        for task in obj.tasks:
            try:
                p = plan(hand, obj, task, verify=False)
            except GraspError as exc:
                rows.append(f"| {name} | {task} | refused: {str(exc).splitlines()[0][:50]} "
                            "| | | | |")
                continue
            c_qs, w_qs = _times(lambda p=p: _mechanics(p), runs)
            k = len(assess.contact_set(p).points)
            if assess.touches(p):
                rows.append(f"| {name} | {task} | {k} | {c_qs * 1e3:.1f} ({w_qs * 1e3:.1f}) | "
                            "- (a touch) | - | - |")
                continue
            c_ph, w_ph = _times(lambda p=p: simulate(p, early_exit=False, workers=2), runs)
            c_1, w_1 = _times(lambda p=p: simulate(p, early_exit=False, workers=1), runs)
            c_b, w_b = _times(lambda p=p: _steps_only(p), runs)
            rows.append(f"| {name} | {task} | {k} | {c_qs * 1e3:.1f} ({w_qs * 1e3:.1f}) | "
                        f"{w_ph:.2f} ({c_ph:.2f}) | {c_1:.2f} ({w_1:.2f}) | "
                        f"{c_b:.2f} ({w_b:.2f}) |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    from _timing import count_arg

    print(run(count_arg(3, "runs per plan")))
