"""Why a plan does or does not hold in MuJoCo (issue 13's diagnosis), per plan (HL/HB 190/90
unless given): the plan's contacts (the palm's included) against the contacts MuJoCo finds at
t = 0 and after the fingers closed (their depth and normal force), the squeeze, the joints'
tracking error (the posture the servos hold against the plan's) and the drift under every load.

    .venv/bin/python scripts/diagnose_holding.py [--hl MM] [--hb MM] [object:task ...]
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from handsym import Hand
from handsym.grasp import GraspError, physics, plan
from handsym.grasp.assess import contact_set, touches
from handsym.grasp.statics import joint_torques
from handsym.model import JOINT_NAMES

CASES = ["bottle:move", "bottle:touch", "joystick:pull", "joystick:push", "door_handle:pull",
         "ball:touch"]


def _contacts(m, d, obj):
    out, f6 = [], np.zeros(6)
    for i, c in enumerate(d.contact[:d.ncon]):
        mujoco.mj_contactForce(m, d, i, f6)
        g = c.geom1 if m.geom_bodyid[c.geom1] != obj else c.geom2
        out.append((mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                    c.dist * 1e3, f6[0], np.round(c.pos * 1e3, 1)))
    return out


def diagnose(p) -> None:
    cs = contact_set(p)
    print(f"  quality: {p.quality}\n  statics: {p.statics.verdict}\n  plan contacts:")
    for i in range(len(cs.points)):
        print(f"    {cs.fingers[i]:7s} {cs.segments[i]:10s} at {np.round(cs.points[i], 1)} "
              f"n {np.round(cs.normals[i], 2)}")
    hands = physics._hands(p)
    m = mujoco.MjModel.from_xml_string(physics.scene_xml(p, hands, p.hand_grasps))
    d = mujoco.MjData(m)
    q = np.concatenate([hg.q for hg in p.hand_grasps])
    n = len(q)
    d.qpos[:n] = q
    d.ctrl[:] = q
    mujoco.mj_forward(m, d)
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    print(f"  MuJoCo at t = 0: {d.ncon} contacts")
    for name, dist, _, pos in _contacts(m, d, obj):
        print(f"    {name:24s} depth {-dist:5.2f} mm at {pos}")
    if touches(p):
        print("  a touch: not simulated")
        return
    F, how = physics.squeeze_forces(p)
    print("  squeeze:", how)
    # the closing phase as simulate runs it, under the task's load
    tau = np.concatenate(joint_torques(cs, F, hands, p.hand_grasps)) / 1000.0
    d.qfrc_applied[:n] = tau
    m.opt.gravity[:] = 0.0 if physics._loads(p)["task"][1] else physics._loads(p)["task"][0]
    m.actuator_gainprm[:, 0] = 0.0
    m.actuator_biasprm[:, 1] = 0.0
    adr = m.jnt_qposadr[m.njnt - 1]
    q0 = d.qpos[adr:adr + 7].copy()
    for _ in range(int(round(physics.SETTLE / physics.TIMESTEP))):
        mujoco.mj_step(m, d)
        d.qpos[adr:adr + 7] = q0
        d.qvel[n:n + 6] = 0.0
    mujoco.mj_forward(m, d)
    print(f"  after closing: {d.ncon} contacts")
    for name, dist, fn, _ in _contacts(m, d, obj):
        print(f"    {name:24s} depth {-dist:5.2f} mm  normal force {fn:6.2f} N")
    err = np.degrees(d.qpos[:n] - q)
    worst = np.argsort(-np.abs(err))[:5]
    print("  joints closed past the plan (deg):",
          ", ".join(f"{JOINT_NAMES[i % 25]} {err[i]:.1f}" for i in worst))
    r = physics.simulate(p)
    print("  drift:", "; ".join(f"{x.name} {x.drift_mm:.1f} mm {x.drift_deg:.1f}°"
                                for x in r.runs), "->", r.verdict)


def main(cases, hl=190.0, hb=90.0):
    for case in cases:
        o, _, t = case.partition(":")
        print(f"=== {o} {t} (HL {hl:g}, HB {hb:g})")
        try:
            p = plan(Hand(hl, hb), o, t, verify=False)
        except (GraspError, ValueError) as exc:
            print("  refused:", str(exc).splitlines()[0][:100])
            continue
        print(f"  {p.action} on the {p.part}")
        diagnose(p)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", metavar="object:task", default=CASES)
    ap.add_argument("--hl", type=float, default=190.0, help="hand length (mm)")
    ap.add_argument("--hb", type=float, default=90.0, help="hand breadth (mm)")
    a = ap.parse_args()
    main(a.cases, a.hl, a.hb)
