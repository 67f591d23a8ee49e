"""The physics check: does the planned grasp hold the object in MuJoCo?

The scene is the hand's MJCF export (:meth:`handsym.Hand.to_mjcf`, its collision geometry as
exported) with the wrist fixed at the plan's wrist pose, and the object as a free body of its
mass, centre of mass and inertia (from its parts' geometry and density) at its planned pose.
Contacts: MuJoCo's elliptic friction cones (:data:`CONE`, :data:`IMPRATIO`), skin friction μ of
:mod:`.quality` with the pads' torsional friction (:data:`CONDIM`, :data:`TORSION`), soft over
the pads' compliance depth (:data:`SOLIMP`, :data:`SOLREF`); the palm carries a pad of spheres
(:func:`palm_pad_spheres`) so that it meets a curved object as the soft palm does.

Control: every joint is a position servo (:data:`KP`, :data:`KV`) with a squeeze torque
``τ = Σ Jᵀ F`` of the squeeze's contact forces (:func:`squeeze_forces`: internal forces, each
contact pressing with :data:`SQUEEZE` times what the statics need). Each run starts with the
object held by its support at its planned pose for :data:`SETTLE` s while the fingers close
with the squeeze (the servos only damp); then the support drops away, each servo holds the
posture its joint closed to, and the load acts.

Each run lasts :data:`DURATION` s of simulated time; the object holds if it stays within
:data:`MAX_DRIFT_MM` and :data:`MAX_DRIFT_DEG` of its planned pose throughout. The runs: the
task's own load (the object's weight along -z of the world; for pull and push, along the task's
direction, :func:`.assess.load_direction`), then gravity along ±x, ±y, ±z of the hand (wrist)
frame (DexGraspNet's protocol: Wang et al., CVPR 2023). The plan holds if it holds under the
task's load and, except for pull, push and hook grasps (:func:`.assess.one_way`: they resist one
load direction by design), in all six directions. The runs are independent (each starts from
the plan's posture) and run side by side on :data:`WORKERS` threads, each stepping its own
copy of the model (MuJoCo releases Python's lock while it steps); the answer is the one the
runs give one after another.

MuJoCo is imported here only (a runtime dependency of handsym); when it cannot be imported the
check raises :class:`PhysicsUnavailable` and the planner says the check could not run.
"""

from __future__ import annotations

import copy
import math
import queue
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from handsym.cores import cores
from handsym.errors import HandsymError
from handsym.figures import pyplot, save
from handsym.grasp.mjscene import (  # the scene's parameters, part of this check's API
    ARMATURE,
    CONDIM,
    CONE,
    DAMPING,
    IMPRATIO,
    KP,
    KV,
    NOSLIP_ITERATIONS,
    SOLIMP,
    SOLREF,
    TIMESTEP,
    TORSION,
    scene_xml,
)

__all__ = ["DURATION", "TIMESTEP", "SETTLE", "SQUEEZE", "MIN_PRESS", "KP", "KV", "ARMATURE",
           "DAMPING", "CONE", "IMPRATIO", "CONDIM", "NOSLIP_ITERATIONS", "TORSION", "SOLIMP",
           "SOLREF", "MAX_DRIFT_MM", "MAX_DRIFT_DEG", "KEYFRAMES", "PhysicsUnavailable", "Run",
           "Rollout", "scene_xml", "squeeze_forces", "simulate", "plot_rollout"]

#: s: simulated time per direction (the issue's protocol).
DURATION = 2.0
#: s: before each run the support holds the object at its planned pose while the fingers
#: close on it (the table drops away at the end of it; not counted in :data:`DURATION`).
SETTLE = 0.2
#: The squeeze: the contacts press with SQUEEZE times the total normal force the statics need
#: for the worst of the seven loads (:func:`squeeze_forces`), a grip force above the slip limit
#: by a safety margin as people's is (Westling & Johansson, "Factors influencing the force control
#: during precision grip", Exp. Brain Res. 53:277-284, 1984: people grip with more than the
#: least force that prevents slip, by a safety margin; the factor 2 is this project's choice).
SQUEEZE = 2.0
#: N: the least normal force of every planned contact in the squeeze (all digits press).
MIN_PRESS = 0.5
MAX_DRIFT_MM = 5.0
MAX_DRIFT_DEG = 5.0
KEYFRAMES = (0.0, 0.25, 0.5, 1.0, 2.0)  #: s: the poses a figure draws
_M = 1000.0  # mm per m
_CHUNK = 5  # steps between drift samples (10 ms at the default step)
#: threads for the seven runs by default, at most: fewer when ``$HANDSYM_NUM_THREADS`` or the
#: cores this process may use say so (a population's workers run one thread each)
WORKERS = 2


def _workers(workers):
    if workers is None:
        return min(WORKERS, cores("HANDSYM_NUM_THREADS"))
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an int >= 1 (threads), got {workers!r}")
    return workers


class PhysicsUnavailable(HandsymError, RuntimeError):
    """MuJoCo cannot run here (not installed, or its import failed)."""


@dataclass(frozen=True)
class Run:
    """One direction's rollout: the object's largest drift from its planned pose."""

    name: str  #: "task", "+x", "-x", ... (hand frame)
    gravity: np.ndarray  #: (3,) m/s², world
    held: bool
    drift_mm: float
    drift_deg: float
    keyframes: tuple = field(default=(), repr=False)  #: (t, object pose 4×4 mm, hand segments)


@dataclass(frozen=True)
class Rollout:
    """The physics check of a plan (:func:`simulate`)."""

    held: bool
    runs: tuple[Run, ...]
    timestep: float
    duration: float
    squeeze: float
    note: str
    penetration_mm: float = 0.0  #: deepest hand-object overlap at t = 0 (collision geometry)
    decisive: tuple[str, ...] = ()  #: the runs that decide ``held`` (all when empty)
    settle: float = 0.0  #: s the support held the object while the fingers closed
    squeeze_torque: float = 0.0  #: N·mm, the largest joint torque of the squeeze

    @property
    def verdict(self) -> str:
        """One line: held, or which run dropped the object and how far it went."""
        w = self.worst
        if self.held:
            n = len(self.decisive) if self.decisive else len(self.runs)
            which = (f"all {n} runs" if n == len(self.runs) else
                     f"the run{'s' if n > 1 else ''} that decide{'' if n > 1 else 's'} "
                     f"({', '.join(self.decisive)}; {sum(r.held for r in self.runs)} of "
                     f"{len(self.runs)} held)")
            return f"held in {which} (worst drift {w.drift_mm:.1f} mm, {w.drift_deg:.1f}°)"
        return (f"dropped under '{w.name}': drift {w.drift_mm:.1f} mm, {w.drift_deg:.1f}° "
                f"(limits {MAX_DRIFT_MM:g} mm, {MAX_DRIFT_DEG:g}°)")

    @property
    def worst(self) -> Run:
        """The deciding run farthest out of the 5 mm / 5° band."""
        runs = [r for r in self.runs if not self.decisive or r.name in self.decisive]
        return max(runs or self.runs, key=lambda r: max(r.drift_mm / MAX_DRIFT_MM,
                                                        r.drift_deg / MAX_DRIFT_DEG))

    def __str__(self) -> str:
        lines = [f"physics (MuJoCo, {self.duration:g} s at {self.timestep * 1e3:g} ms steps, "
                 f"{self.settle:g} s to close, squeeze {self.squeeze:g} x the statics, joint "
                 f"torques up to {self.squeeze_torque:.0f} N·mm): "
                 f"{'HELD' if self.held else 'NOT HELD'}"]
        for r in self.runs:
            lines.append(f"  {r.name:>5}: {'held' if r.held else 'dropped'}  drift "
                         f"{r.drift_mm:8.1f} mm {r.drift_deg:7.1f} deg")
        lines.append(f"  at t = 0 the hand's collision geometry overlaps the object by up to "
                     f"{self.penetration_mm:.1f} mm")
        if self.note:
            lines.append("  " + self.note)
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {"held": self.held, "timestep_s": self.timestep, "duration_s": self.duration,
                "squeeze": self.squeeze, "settle_s": self.settle,
                "squeeze_torque_Nmm": round(self.squeeze_torque, 3), "note": self.note,
                "penetration_mm": round(self.penetration_mm, 3),
                "decisive": list(self.decisive),
                "runs": [{"name": r.name, "held": r.held, "drift_mm": round(r.drift_mm, 3),
                          "drift_deg": round(r.drift_deg, 3),
                          "gravity": np.round(r.gravity, 4).tolist()} for r in self.runs]}


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        raise PhysicsUnavailable(f"the physics check needs MuJoCo: {exc}") from exc
    return mujoco


def _hands(plan):
    from handsym.grasp.planner import other_hand

    return [plan.hand] + [other_hand(plan.hand)] * (len(plan.hand_grasps) - 1)


def _loads(plan):
    """{run name: (acceleration (3,) m/s² world, at the grasp?)}: the task's load (pull/push at
    the grasp, :func:`.assess.load_point`) and gravity along ±x, ±y, ±z of the hand frame."""
    from handsym.grasp.assess import load_direction, pulled

    g = 9.80665
    R_hand = np.asarray(plan.wrist_pose)[:3, :3]
    out = {"task": (load_direction(plan) * g, pulled(plan))}
    for k, axis in enumerate("xyz"):
        out[f"+{axis}"] = (R_hand[:, k] * g, False)
        out[f"-{axis}"] = (-R_hand[:, k] * g, False)
    return out


def squeeze_forces(plan, squeeze: float = SQUEEZE):
    """The squeeze's contact forces (k, 3) N (finger on object, world) and a line saying how
    they were found: internal forces (no net force or moment on the object,
    :func:`.statics.internal_forces`) whose normal forces sum to ``squeeze`` times the largest
    total the least-effort statics need for any of the seven loads (a pull, push or hook: its
    task's load), every contact pressing :data:`MIN_PRESS` at least and the largest as small as
    can be (the grip spread over the digits). A grasp without force closure has no such forces:
    then the task's least-effort forces times ``squeeze`` if the statics hold the task's load,
    else every contact pressing :data:`MIN_PRESS` along its normal (the object is pushed out of
    an open grasp, as a real squeeze would). ``squeeze`` 0: no forces."""
    from dataclasses import replace

    from handsym.grasp.assess import contact_set, friction, load_point, one_way, touches
    from handsym.grasp.statics import internal_forces, normal_forces

    cs = contact_set(plan)
    k = len(cs.points)
    if squeeze == 0 or k == 0:
        return np.zeros((k, 3)), "no squeeze"
    mu = friction(plan)
    loads = _loads(plan)
    if one_way(plan):  # a pull, push or hook squeezes for its own load
        loads = {"task": loads["task"]}
    need = 0.0
    for acc, at_grasp in loads.values():
        c = replace(cs, center=load_point(plan, cs)) if at_grasp else cs
        fn = normal_forces(c, cs.mass * acc[None], mu=mu)[0]
        if np.isfinite(fn).all():
            need = max(need, float(fn.sum()))
    F = internal_forces(cs, np.full(k, MIN_PRESS), mu=mu, total=squeeze * need)
    if F is not None:
        return F, (f"internal forces, {np.linalg.norm(F, axis=1).sum():.1f} N in all "
                   f"({squeeze:g} x the statics' {need:.1f} N, >= {MIN_PRESS:g} N each)")
    F = internal_forces(cs, np.full(k, MIN_PRESS), mu=mu)
    if F is not None:  # the fingers' strength cannot give the margin: the least squeeze
        return F, (f"internal forces, each contact >= {MIN_PRESS:g} N (the fingers' limits "
                   f"leave no room for {squeeze:g} x the statics' {need:.1f} N): "
                   f"{np.linalg.norm(F, axis=1).sum():.1f} N in all")
    s = None if touches(plan) else plan.statics
    if s is not None and s.feasible:
        return squeeze * s.forces + MIN_PRESS * cs.normals, (
            f"no internal forces (no force closure): the task's statics x {squeeze:g}")
    return MIN_PRESS * cs.normals, (f"no internal forces and no statics: every contact "
                                    f"presses {MIN_PRESS:g} N along its normal")


def simulate(plan, *, duration: float = DURATION, timestep: float = TIMESTEP,
             squeeze: float = SQUEEZE, directions=None, keyframes=KEYFRAMES,
             finger_diameter: float | None = None, early_exit: bool = True,
             verdict_only: bool = False, settle: float = SETTLE,
             workers: int | None = None) -> Rollout:
    """Roll the plan out in MuJoCo under the task's load and gravity along ±x, ±y, ±z of the
    hand frame (see the module doc). ``directions``: names to run, a subset of ("task", "+x",
    "-x", "+y", "-y", "+z", "-z"); default all. ``squeeze``: the grip's safety factor on the
    statics' forces (:func:`squeeze_forces`; 0: the joints only hold the plan's posture).
    ``settle`` (s): how long the support holds the object while the fingers close.
    ``finger_diameter`` (mm): the exported capsules' (default the export's body).
    ``early_exit``: stop a run once the object is 100 mm away (its verdict cannot change);
    False runs every step (for timing). ``verdict_only``: run only what decides ``held``
    (pull/push: the task's run) and stop at the first drop (the planner's gate). ``workers``:
    threads running the directions side by side (default :data:`WORKERS`, fewer when
    ``$HANDSYM_NUM_THREADS`` or the process's cores are fewer; 1 runs them one after another;
    the result is the same either way). Raises
    :class:`PhysicsUnavailable` without MuJoCo and ``ValueError`` for a plan without a grasp."""
    from handsym.grasp.assess import _require, contact_set, load_point, one_way
    from handsym.grasp.statics import joint_torques

    _require(plan)
    if not (duration > 0 and timestep > 0 and timestep <= duration):
        raise ValueError(f"duration and timestep must be > 0 with timestep <= duration, got "
                         f"{duration!r}, {timestep!r}")
    if not (np.isfinite(squeeze) and squeeze >= 0):
        raise ValueError(f"squeeze must be a safety factor >= 0, got {squeeze!r}")
    if not (np.isfinite(settle) and settle >= 0):
        raise ValueError(f"settle must be a time >= 0 (s), got {settle!r}")
    n_workers = _workers(workers)
    mujoco = _mujoco()
    hands = _hands(plan)
    xml = scene_xml(plan, hands, plan.hand_grasps, timestep, finger_diameter)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    pull_push = one_way(plan)
    wanted = _loads(plan)
    names = tuple(wanted) if directions is None else tuple(directions)
    if verdict_only and pull_push:
        names = tuple(n for n in names if n == "task")
    unknown = [n for n in names if n not in wanted]
    if unknown:
        raise ValueError(f"directions: unknown {unknown}; expected names of {tuple(wanted)}")

    cs = contact_set(plan)
    grasp_arm = (load_point(plan, cs) - cs.center) / _M  # m, from the centre of mass
    mass = cs.mass
    F_sq, how = squeeze_forces(plan, squeeze)
    tau = np.concatenate(joint_torques(cs, F_sq, hands, plan.hand_grasps)) / _M  # N·m
    n_hand = len(tau)
    q_hand = np.concatenate([hg.q for hg in plan.hand_grasps])
    kp = model.actuator_gainprm[:, 0].copy()
    obj_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object")
    adr = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "object")]
    vadr = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "object")]
    q0_obj = model.qpos0[adr:adr + 7].copy()
    hand_geoms = [i for i in range(model.ngeom) if model.geom_bodyid[i] != obj_id
                  and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    steps = int(round(duration / timestep))
    n_settle = int(round(settle / timestep))
    marks = {_CHUNK * int(round(t / timestep / _CHUNK)) for t in keyframes if 0 <= t <= duration}
    # verdict_only: the first dropped run (in the order of ``names``) decides; runs after it
    # stop, those before it finish, so the answer is the sequential one
    first_drop = [len(names)]
    lock = threading.Lock()

    def one_run(i, model, data):
        """Run ``names[i]`` on this thread's own model and data; (Run, depth) or None when a
        run before it already dropped the object (verdict_only)."""
        acc, at_grasp = wanted[names[i]]
        mujoco.mj_resetData(model, data)
        data.qpos[:n_hand] = q_hand
        data.qpos[adr:adr + 7] = q0_obj
        data.ctrl[:] = q_hand
        data.qfrc_applied[:n_hand] = tau  # the squeeze, held through the run
        # a pulled or pushed object's load acts at the grasp (assess.load_point), not at its
        # centre of mass: an applied force there instead of gravity
        model.opt.gravity[:] = 0.0 if at_grasp else acc
        data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)
        depth = max([0.0] + [-float(c.dist) * _M for c in data.contact[:data.ncon]])
        # the support holds the object while the fingers close with the squeeze (the servos
        # are dampers meanwhile), then the joints hold the posture they closed to
        model.actuator_gainprm[:, 0] = 0.0
        model.actuator_biasprm[:, 1] = 0.0
        for _ in range(n_settle):
            mujoco.mj_step(model, data)
            data.qpos[adr:adr + 7] = q0_obj
            data.qvel[vadr:vadr + 6] = 0.0
        model.actuator_gainprm[:, 0] = kp
        model.actuator_biasprm[:, 1] = -kp
        data.ctrl[:] = data.qpos[:n_hand]
        p0 = q0_obj[:3].copy()
        worst_mm = worst_deg = 0.0
        frames = []
        for step in range(0, steps + 1, _CHUNK):
            if verdict_only and first_drop[0] < i:
                return None
            if at_grasp:  # the grasp point moves with the object
                R = data.xmat[obj_id].reshape(3, 3)
                arm = R @ grasp_arm
                F = mass * acc
                data.xfrc_applied[obj_id, :3] = F
                data.xfrc_applied[obj_id, 3:] = np.cross(arm, F)
            if step:
                mujoco.mj_step(model, data, nstep=_CHUNK)
            d_mm = float(np.linalg.norm(data.xpos[obj_id] - p0)) * _M
            cos = (data.xmat[obj_id][0] + data.xmat[obj_id][4] + data.xmat[obj_id][8] - 1) / 2
            d_deg = math.degrees(math.acos(min(1.0, max(-1.0, cos))))
            worst_mm, worst_deg = max(worst_mm, d_mm), max(worst_deg, d_deg)
            if step in marks:
                frames.append(_keyframe(step * timestep, data, obj_id, hand_geoms, model,
                                        plan))
            if early_exit and d_mm > 20 * MAX_DRIFT_MM:  # gone: the verdict cannot change
                if step not in marks:  # the last pose, where the object left
                    frames.append(_keyframe(step * timestep, data, obj_id, hand_geoms, model,
                                            plan))
                break
        held = worst_mm <= MAX_DRIFT_MM and worst_deg <= MAX_DRIFT_DEG
        if verdict_only and not held:
            with lock:
                first_drop[0] = min(first_drop[0], i)
        return Run(names[i], np.array(acc), held, worst_mm, worst_deg, tuple(frames)), depth

    # MuJoCo's mj_step releases the GIL: each thread steps its own copy of the model (the runs
    # set its gravity and servo gains) and its own data, taken from ``spare`` for one run
    n_threads = max(1, min(len(names), n_workers))
    spare = queue.SimpleQueue()
    spare.put((model, data))
    for _ in range(n_threads - 1):
        m = copy.deepcopy(model)
        spare.put((m, mujoco.MjData(m)))

    def task(i):
        if verdict_only and first_drop[0] < i:
            return None
        pair = spare.get()
        try:
            return one_run(i, *pair)
        finally:
            spare.put(pair)

    if n_threads == 1:
        out = [task(i) for i in range(len(names))]
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            out = list(pool.map(task, range(len(names))))
    cut = first_drop[0] if verdict_only else len(names)
    done = [r for r in out[:cut + 1] if r is not None]
    runs = [r for r, _ in done]
    depth = max([0.0] + [d for _, d in done])
    decisive = [r for r in runs if r.name == "task" or not pull_push]
    note = "squeeze: " + how
    if pull_push:
        note = "pull, push or hook: held decided by the task's own load; the six directions " \
               "are reported\n  " + note
    return Rollout(all(r.held for r in decisive) and bool(decisive), tuple(runs), timestep,
                   duration, squeeze, note, depth, tuple(r.name for r in decisive), settle,
                   float(np.abs(tau).max(initial=0.0)) * _M)


def _keyframe(t, data, obj_id, hand_geoms, model, plan):
    """(t, world_T_object (4, 4) mm, hand capsule axes (n, 2, 3) mm)."""
    T = np.eye(4)
    R = data.xmat[obj_id].reshape(3, 3)
    T[:3, :3] = R
    com = plan.grasp_object.center_of_mass
    T[:3, 3] = data.xpos[obj_id] * _M - R @ com  # object origin, not its centre of mass
    segs = []
    for i in hand_geoms:
        c = data.geom_xpos[i] * _M
        axis = data.geom_xmat[i].reshape(3, 3)[:, 2]
        half = model.geom_size[i, 1] * _M
        segs.append((c - half * axis, c + half * axis))
    return t, T, np.array(segs)


def plot_rollout(rollout: Rollout, plan, path=None, run: str | None = None):
    """Keyframes of one run of ``rollout`` (default the worst): the hand's collision capsules
    (axes) and the object's surface at each stored time, drawn from the simulated poses with
    matplotlib (no OpenGL needed). Returns the figure; saves it to ``path`` if given."""
    plt = pyplot(path is not None)

    chosen = rollout.worst if run is None else next(
        (r for r in rollout.runs if r.name == run), None)
    if chosen is None:
        raise ValueError(f"run: expected one of {[r.name for r in rollout.runs]}, got {run!r}")
    frames = chosen.keyframes
    if not frames:
        raise ValueError("the rollout stored no keyframes (simulate(..., keyframes=...))")
    surface = np.concatenate([p.shape.sample_surface(18).reshape(-1, 3)
                              for p in plan.grasp_object.parts.values()])
    fig = plt.figure(figsize=(3.2 * len(frames), 3.6))
    first = frames[0]
    pts0 = surface @ first[1][:3, :3].T + first[1][:3, 3]
    allp = np.concatenate([pts0, first[2].reshape(-1, 3)])
    mid, half = (allp.max(0) + allp.min(0)) / 2, (allp.max(0) - allp.min(0)).max() / 2 + 10
    for i, (t, T, segs) in enumerate(frames):
        ax = fig.add_subplot(1, len(frames), i + 1, projection="3d")
        pts = surface @ T[:3, :3].T + T[:3, 3]
        ax.scatter(*pts.T, s=2, c="tab:blue", alpha=0.5)
        for a, b in segs:
            ax.plot(*np.stack([a, b]).T, color="peru", lw=4, solid_capstyle="round")
        com = plan.grasp_object.center_of_mass
        drift = float(np.linalg.norm(T[:3, :3] @ com + T[:3, 3] - first[1][:3, :3] @ com
                                     - first[1][:3, 3]))  # of the centre of mass, as the runs
        ax.set_title(f"t = {t:.2f} s\ndrift {drift:.1f} mm", fontsize=9)
        ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half),
               zlim=(mid[2] - half, mid[2] + half))
        ax.set_box_aspect((1, 1, 1))
        ax.tick_params(labelsize=6)
    g = chosen.gravity / np.linalg.norm(chosen.gravity)
    fig.suptitle(f"{plan.object}, {plan.task}: run '{chosen.name}' (load along "
                 f"{(np.round(g, 2) + 0.0).tolist()}, world) -> "  # + 0.0: no "-0.0"
                 f"{'held' if chosen.held else 'dropped'}; mm, world frame", fontsize=10)
    from matplotlib.lines import Line2D

    fig.legend(handles=[Line2D([], [], color="peru", lw=4,
                               label="the hand's collision capsules (axes)"),
                        Line2D([], [], color="tab:blue", marker="o", ls="", ms=3,
                               label="the object's surface")],
               loc="lower center", ncol=2, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, -0.06))
    return save(fig, path, dpi=110, bbox_inches="tight")
