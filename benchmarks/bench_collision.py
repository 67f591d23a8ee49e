"""Hand–object distance benchmark: the body's signed distances, per posture.

Per object: median time of one hand–object distance query per posture over postures near the
object (the planner's grasp of it, every joint moved by up to ±10 deg), CPU time of this
process (the machine may be shared; wall time is inflated by the other processes, CPU time
much less): the per-pair path (the posed body, ``collision.hand_collider(hand, q)``, then the
closest pair, ``collider.closest(object)``: the in-process baseline), then the query prepared
once, ``collision.HandObjectQuery(hand, obj, pose, engine=...)``, ``.closest(q)`` (with
witness points) / ``.distance(q)`` (the value): with ``engine="coal"`` (coal per body shape)
and ``engine="mujoco"`` (one MuJoCo model of the body and the object: ``mj_kinematics``,
``mj_collision`` of bound geoms for the pairs' lower bounds, ``mj_geomDistance`` of the pairs
that can be nearest; primitives only; the loop between those calls compiled,
``handsym.collision.compiled``), over the same postures and with the ring and small CMC held at
the grasp's (the palm's bounds are then reused), and the MuJoCo engine with its loop in Python
(as without a C compiler) over the same postures. Target (issue 12): one query ≤ 50 µs.

Run: ``python benchmarks/bench_collision.py [N]`` (N postures per object, default 300).
"""

from __future__ import annotations

import numpy as np
from _timing import count_arg, load_average, median_cpu_per_item

from handsym import Hand, collision
from handsym.errors import InputError
from handsym.grasp import load_object, plan
from handsym.model import JOINT_NAMES

_CMC = [k for k, n in enumerate(JOINT_NAMES) if n.startswith(("ring_cmc", "small_cmc"))]
CASES = (("ball", "hold", "sphere"), ("joystick", "pull", "box, cylinder, sphere"),
         ("mug", "drink", "cylinder, 2 tori (convex pieces)"), ("mug_mesh", "move",
                                                                "triangle mesh (BVH)"))


def _us(f, X) -> float:
    return 1e6 * median_cpu_per_item(f, X)


def run(n: int = 300) -> str:
    rows = []
    rng = np.random.default_rng(0)
    load = load_average()
    for name, task, kind in CASES:
        obj = load_object(name)
        p = plan(Hand(), obj, task)
        hand = Hand().with_wrist_pose(p.hand_grasps[0].world_T_wrist)
        W = np.r_[np.c_[np.eye(3), obj.initial_position], [[0, 0, 0, 1]]]
        target = collision.object_collider(obj, pose=W)
        Q = p.q + np.radians(rng.uniform(-10, 10, size=(n, 25)))
        held = Q.copy()
        held[:, _CMC] = p.q[_CMC]  # the palm's hull moves with these only
        pair = _us(lambda q, h=hand, o=target: collision.hand_collider(h, q).closest(o), Q)
        cells = []
        for engine in ("coal", "mujoco", "mujoco-python"):
            try:
                query = collision.HandObjectQuery(hand, obj, pose=W, engine=engine[:6]
                                                  if engine != "coal" else engine)
            except InputError:
                cells += ["-", "-"] if engine != "mujoco-python" else ["-"]
                continue
            if engine == "mujoco-python":  # its loop in Python, as where no compiler is
                query._mj._c = None
                for q in Q[:20]:
                    query.closest(q)
                cells.append(" / ".join(f"{_us(f, Q):.0f}" for f in (query.closest,
                                                                      query.distance)) + " µs")
                continue
            for q in Q[:20]:  # warm the caches
                query.closest(q)
            cells += [" / ".join(f"{_us(f, X):.0f}" for f in (query.closest, query.distance))
                      + " µs" for X in (Q, held)]
        rows.append(f"| {name} ({kind}) | {pair:.0f} µs | " + " | ".join(cells) + " |")
    return "\n".join([
        "## Hand–object distances (bench_collision.py)", "",
        f"Median CPU time per posture over {n} postures near the planned grasp (each joint "
        f"±10 deg), load average {load} at the start. Per-pair: pose the body (FK included) "
        "+ the closest pair. Prepared: `HandObjectQuery` built once, `.closest(q)` / "
        "`.distance(q)` per posture (FK included); CMC held: the ring and small CMC at the "
        "grasp's; the loop in Python: the MuJoCo engine without its compiled loop (no C "
        "compiler). Target: ≤ 50 µs per query.", "",
        "| object | per-pair path | coal: closest / distance | coal, CMC held "
        "| MuJoCo: closest / distance | MuJoCo, CMC held | MuJoCo, the loop in Python |",
        "|---|---|---|---|---|---|---|", *rows, ""])


if __name__ == "__main__":
    print(run(count_arg(300, "postures")))
