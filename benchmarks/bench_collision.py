"""Hand–object distance benchmark: the body's signed distances through coal.

Per object: median wall time of one hand–object distance query per posture (the posed body,
``collision.hand_collider(hand, q)``, then the closest pair, ``collider.closest(object)``),
and of the pieces alone, over postures near the object (the planner's grasp of it, every
joint moved by up to ±10 deg); then the same query prepared once,
``collision.HandObjectQuery(hand, obj, pose)``: ``.closest(q)`` (with witness points) and
``.distance(q)`` (the value), over the same postures and with the ring and small CMC held
at the grasp's (the palm's hull is then reused). The old path is the in-process baseline.
Target (issue 12): one query ≤ 50 µs.

Run: ``python benchmarks/bench_collision.py [N]`` (N postures per object, default 300).
"""

from __future__ import annotations

import sys

import numpy as np
from _timing import median_per_item

from handsym import Hand, collision
from handsym.grasp import load_object, plan
from handsym.model import JOINT_NAMES

_CMC = [k for k, n in enumerate(JOINT_NAMES) if n.startswith(("ring_cmc", "small_cmc"))]
CASES = (("ball", "hold", "sphere"), ("joystick", "pull", "box, cylinder, sphere"),
         ("mug", "drink", "cylinder, 2 tori (convex pieces)"), ("mug_mesh", "move",
                                                                "triangle mesh (BVH)"))


def run(n: int = 300) -> str:
    rows = []
    rng = np.random.default_rng(0)
    for name, task, kind in CASES:
        obj = load_object(name)
        p = plan(Hand(), obj, task)
        hand = Hand().with_wrist_pose(p.hand_grasps[0].world_T_wrist)
        W = np.r_[np.c_[np.eye(3), obj.initial_position], [[0, 0, 0, 1]]]
        target = collision.object_collider(obj, pose=W)
        Q = p.q + np.radians(rng.uniform(-10, 10, size=(n, 25)))
        for q in Q[:20]:  # warm the caches
            collision.hand_collider(hand, q)
        posed = 1e6 * median_per_item(lambda q, h=hand: collision.hand_collider(h, q), Q)
        colliders = [collision.hand_collider(hand, q) for q in Q]
        closest = 1e6 * median_per_item(lambda c, o=target: c.closest(o), colliders)
        every = 1e6 * median_per_item(lambda c, o=target: c.distances(o), colliders)
        query = collision.HandObjectQuery(hand, obj, pose=W)
        for q in Q[:20]:
            query.closest(q)
        held = Q.copy()
        held[:, _CMC] = p.q[_CMC]  # the palm's hull moves with these only
        fast = [1e6 * median_per_item(f, X) for X in (Q, held)
                for f in (query.closest, query.distance)]
        rows.append(f"| {name} ({kind}) | {posed + closest:.0f} µs | {posed:.0f} µs | "
                    f"{closest:.0f} µs | {every:.0f} µs | {fast[0]:.0f} / {fast[1]:.0f} µs | "
                    f"{fast[2]:.0f} / {fast[3]:.0f} µs |")
    return "\n".join([
        "## Hand–object distances (bench_collision.py)", "",
        f"Median over {n} postures near the planned grasp (each joint ±10 deg); one query = "
        "pose the body (FK included) + the closest pair. Target: ≤ 50 µs per query. "
        "Prepared: `HandObjectQuery` built once, `.closest(q)` / `.distance(q)` per posture "
        "(FK included); CMC held: the ring and small CMC at the grasp's.", "",
        "| object | one query | pose the body | closest pair | every shape × part "
        "| prepared: closest / distance | prepared, CMC held |",
        "|---|---|---|---|---|---|---|", *rows, ""])


if __name__ == "__main__":
    print(run(int(sys.argv[1]) if len(sys.argv) > 1 else 300))
