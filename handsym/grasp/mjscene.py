"""The MuJoCo scene of the physics check (:mod:`.physics`): the plan's hands from their MJCF
export (:func:`handsym.export.mjcf`) and the object, as MJCF text, with the contact and servo
parameters (each with its source).

A mesh part is collided as convex pieces (:func:`convex_pieces`, CoACD), not as its convex hull
(MuJoCo's rule for one mesh geom), which would close a mesh mug's handle hole.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET

import numpy as np

from handsym.hand import Hand
from handsym.model import JOINTS

__all__ = ["TIMESTEP", "KP", "KV", "ARMATURE", "DAMPING", "CONE", "IMPRATIO", "CONDIM",
           "NOSLIP_ITERATIONS", "HAND_GRAVCOMP",
           "TORSION", "SOLIMP", "SOLREF", "PALM_PAD_SPACING", "PALM_PAD_RADIUS",
           "DECOMPOSITION_THRESHOLD", "DECOMPOSITION_MAX_PIECES", "convex_pieces",
           "palm_pad_spheres", "scene_xml"]

#: s: MuJoCo's step (the verdicts are the same at 1 ms: tests/test_grasp_physics.py).
TIMESTEP = 0.002
#: N·m/rad, N·m·s/rad: each joint's position servo. MuJoCo Menagerie's Shadow Hand
#: (shadow_hand/right_hand.xml) uses kp 0.4-1.5 N·m/rad (1 by default) for its fingers; a
#: human finger's joint stiffness rises with grip force (Höppner, McIntyre & van der Smagt,
#: PLoS ONE 8:e80889, 2013). 5 N·m/rad keeps a joint within 1-2° of its posture under the
#: 0.05-0.2 N·m squeeze torques of these grasps (measured: scripts/diagnose_holding.py).
KP = 5.0
KV = 0.05
ARMATURE = 2e-4  #: kg·m²: rotor-like inertia that keeps the light finger links stable (Shadow)
DAMPING = 0.05  #: N·m·s/rad: joint damping (Menagerie's Shadow Hand)
#: MuJoCo's contact: elliptic friction cones with impratio 10 (MuJoCo's XML reference,
#: option/impratio: values above 1 make friction "harder" than the normal force, preventing
#: slip without raising the friction coefficient, and suit elliptic cones, not pyramidal
#: ones; Menagerie's Shadow Hand uses 10), condim 4 (the soft pad's torsional friction, the
#: soft-finger contact of Murray, Li & Sastry 1994 §5.2)
CONE = "elliptic"
IMPRATIO = 10.0
CONDIM = 4
#: Iterations of MuJoCo's NoSlip solver (option/noslip_iterations): a post-processing step that
#: "uses a modified PGS method to suppress slip/drift in friction dimensions resulting from the
#: soft-constraint model" (MuJoCo's XML reference). Its Modeling chapter (Preventing slip, Slow
#: slippage): even when the tangential force lies strictly inside the friction cone the soft
#: contacts do not stick, "a persistent tangential load can produce a nonzero steady slip
#: velocity"; the remedies are elliptic cones with a larger impratio (above) and, for stronger
#: suppression, NoSlip, "a small number (1, 2 or 3) is usually sufficient". 3, the top of that
#: range. Measured (the ball's hold at HL 190 under +z; scratch script, 2026-12-23): the ball
#: turned at a steady 2.6°/s in the fingertips while every contact's friction stayed at
#: 0.5-0.7 of μ f_n and its torsion under 0.2 of its limit, a creep that skin does not have;
#: with NoSlip it stays within 1°. A load outside the cones still slides (the bottle's wrap,
#: the mugs: their verdicts do not change).
NOSLIP_ITERATIONS = 3
#: The hand's own weight is carried (MuJoCo's body/gravcomp, the fraction of each body's weight
#: cancelled at its centre of mass): the check loads the object, not the hand, as DexGraspNet's
#: validator does (PKU-EPIC/DexGraspNet, grasp_generation/utils/isaac_validator.py: the hand's
#: asset with ``disable_gravity = True``, the object under gravity in six directions); a
#: person's muscles hold their fingers up. Without it the digits, whose servos only damp while
#: they close on the object (:data:`.physics.SETTLE`), sag onto it under their own weight: the
#: thumb's four links weigh 71 g, the key it pinches 16 g, and at HL 190 the thumb slid down the
#: key's bow past its edge while the index lost its contact (the key turned 6.4° under +z of the
#: hand; measured 2026-12-23, scratch script).
HAND_GRAVCOMP = 1.0
#: m: the torsional friction length of the pad's contact patch: (2/3)·μ·a for a uniformly
#: pressed patch of radius a, μ = 0.5; a ≈ 4 mm is the cap of the distal capsule (radius about
#: 8.5 mm at HB 90) pressed 1 mm, half its pad's compliance: √(2·8.5·1) ≈ 4 mm (geometry, the
#: project's estimate).
TORSION = 2.0 / 3.0 * 0.5 * 0.004
#: solimp: the constraint's impedance reaches its final value over the pad's compliance depth
#: (2 mm, :data:`handsym.body.PADS`); solref: a 10 ms time constant, critically damped.
SOLIMP = "0.9 0.95 0.002"
SOLREF = "0.01 1"
#: mm: the palm pad's spheres in the scene (:func:`palm_pad_spheres`): their spacing and
#: radius (the palm pad's compliance depth is 3 mm, :data:`handsym.body.PADS`)
PALM_PAD_SPACING = 8.0
PALM_PAD_RADIUS = 6.0
_M = 1000.0  # mm per m


def _contact(mu) -> dict:
    return {"friction": f"{mu!r} {TORSION!r} 0", "condim": str(CONDIM), "solimp": SOLIMP,
            "solref": SOLREF}


def _v(x) -> str:
    return " ".join(repr(float(a)) for a in np.ravel(x))


def _quat(R) -> str:
    from handsym.export import quaternion

    return _v(quaternion(np.asarray(R, dtype=float)))


#: coacd's concavity threshold for the convex pieces of a mesh part (its default is 0.05; 0.1
#: keeps the shipped mug's handle hole open with 13 pieces) and the most pieces.
DECOMPOSITION_THRESHOLD = 0.1
DECOMPOSITION_MAX_PIECES = 16


def _decomposition_key(V, F) -> str:
    """The cache key of a decomposition: the mesh's content and the decomposition's options."""
    import hashlib

    return hashlib.sha256(np.asarray(V, dtype=float).tobytes()
                          + np.asarray(F, dtype=np.int64).tobytes() + repr(
        (DECOMPOSITION_THRESHOLD, DECOMPOSITION_MAX_PIECES)).encode()).hexdigest()[:24]


def convex_pieces(mesh) -> list[np.ndarray]:
    """The vertices (n, 3) mm of convex pieces whose union is ``mesh`` (a trimesh): MuJoCo
    collides a mesh geom as its convex hull, which closes a mug's handle hole. CoACD's
    approximate convex decomposition (Wei et al., "Approximate convex decomposition for 3D
    meshes with collision-aware concavity and tree search", SIGGRAPH 2022), kept on disk by the
    mesh's content (a mug takes about 20 s once); without coacd installed, the hull (one piece).
    """
    V = np.asarray(mesh.vertices, dtype=float)
    F = np.asarray(mesh.faces, dtype=np.int64)
    try:
        import coacd
    except ImportError:
        return [V]
    from handsym.backend_cache import cache_dir, key_lock

    key = _decomposition_key(V, F)
    path = cache_dir() / "convex" / f"{key}.npz"

    def stored():
        try:
            with np.load(path) as z:
                return [z[k] for k in sorted(z.files, key=int)]
        except (OSError, ValueError, KeyError):
            return None

    pieces = stored()
    if pieces is not None:
        return pieces
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only cache: no lock, decompose here
        pass
    # one process decomposes (tens of seconds), the others wait for its file: the test
    # workers and a population study's workers start together on a cold cache
    with key_lock(path.parent, "convex", key):
        pieces = stored()
        if pieces is not None:
            return pieces
        coacd.set_log_level("error")
        parts = coacd.run_coacd(coacd.Mesh(V, F), threshold=DECOMPOSITION_THRESHOLD,
                                max_convex_hull=DECOMPOSITION_MAX_PIECES, seed=0)
        pieces = [np.asarray(v, dtype=float) for v, _ in parts]
        try:
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(tmp, **{str(i): p for i, p in enumerate(pieces)})
            tmp.replace(path)
        except OSError:  # a read-only cache: decompose again next time
            pass
    return pieces


def _part_geoms(body, part, mu, T, assets):
    """Geoms of one object part inside the object's body (part frame ``T`` in the body, m).
    A part without a MuJoCo primitive (a mesh) is its mesh, which MuJoCo collides as its convex
    hull (a mug's handle hole closes: no convex decomposition here)."""
    s = part.shape
    common = {**_contact(mu), "rgba": "0.3 0.5 0.8 1", "contype": "1", "conaffinity": "1"}
    pos, R = T[:3, 3], T[:3, :3]
    kind = s.kind
    if kind == "sphere":
        ET.SubElement(body, "geom", type="sphere", size=_v(s.radius / _M), pos=_v(pos),
                      **common)
    elif kind == "cylinder":
        ET.SubElement(body, "geom", type="cylinder", size=_v([s.radius / _M, s.height / 2 / _M]),
                      pos=_v(pos), quat=_quat(R), **common)
    elif kind == "box":
        ET.SubElement(body, "geom", type="box", size=_v(np.asarray(s.extent) / 2 / _M),
                      pos=_v(pos), quat=_quat(R), **common)
    elif kind == "torus":  # the tube's centre line as a chain of capsules
        n = max(4, math.ceil(s.arc / (math.pi / 12)))
        u = np.linspace(-s.arc / 2, s.arc / 2, n + 1)
        line = s.major_radius * np.column_stack([np.cos(u), np.sin(u), np.zeros_like(u)])
        line = (line / _M) @ R.T + pos
        for a, b in zip(line[:-1], line[1:]):
            ET.SubElement(body, "geom", type="capsule", size=_v(s.minor_radius / _M),
                          fromto=_v(np.r_[a, b]), **common)
    elif hasattr(s, "local_mesh"):
        for i, V in enumerate(convex_pieces(s.local_mesh())):
            name = f"part_{part.name}_{i}"
            ET.SubElement(assets, "mesh", name=name, vertex=_v(V / _M))  # MuJoCo: its hull
            ET.SubElement(body, "geom", type="mesh", mesh=name, pos=_v(pos), quat=_quat(R),
                          **common)
    else:
        from handsym.grasp.physics import PhysicsUnavailable

        raise PhysicsUnavailable(f"the physics scene has no geometry for a {kind!r} part "
                                 f"({part.name})")


def palm_pad_spheres(hand: Hand, spacing: float = PALM_PAD_SPACING,
                     radius: float = PALM_PAD_RADIUS):
    """The palm's soft pad in MuJoCo: (centre (3,) mm wrist frame, radius mm) of spheres
    tangent from inside to the palm's palmar face (the export's palm, q = 0), about
    ``spacing`` apart. A rigid convex palm meets a curved object along one line with one
    normal; the pad's spheres meet it where it sinks into the pad, each with the object's own
    normal there, as the soft palm of :func:`.assess.palm_contacts` does."""
    from scipy.spatial import ConvexHull

    body = hand.body(np.zeros(len(JOINTS)))
    V, n = body.palm_vertices, body.palm_pad.normal
    hull = ConvexHull(V)
    face = hull.equations[:, :3] @ n > math.cos(math.radians(30.0))
    tri = V[hull.simplices[face]]  # (m, 3, 3) the palmar facets
    pts = np.concatenate([tri.reshape(-1, 3), tri.mean(axis=1),
                          (0.5 * (tri + np.roll(tri, 1, axis=1))).reshape(-1, 3)])
    keep = {}
    for p in pts:  # one sample per cell of the grid
        keep.setdefault(tuple(np.round(p / spacing).astype(int)), p)
    return [(p - radius * n, radius) for p in keep.values()]


def scene_xml(plan, hand: Hand, hand_grasps, timestep: float = TIMESTEP,
              finger_diameter: float | None = None, palm_pad: bool = True):
    """The MJCF text of the scene: every hand of the plan, the object free, no support."""
    from handsym.grasp.assess import friction, world_T_object

    obj = plan.grasp_object
    mu = friction(plan)
    root = ET.Element("mujoco", model=f"handsym_{obj.name}")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep=repr(timestep), gravity="0 0 0", cone=CONE,
                  impratio=repr(IMPRATIO), noslip_iterations=str(NOSLIP_ITERATIONS))
    ET.SubElement(root, "size", memory="20M")
    assets = ET.SubElement(root, "asset")
    world = ET.SubElement(root, "worldbody")
    actuators = ET.SubElement(root, "actuator")
    defaults = ET.SubElement(root, "default")
    for h, (hd, hg) in enumerate(zip(hand, hand_grasps)):
        from handsym import export

        hand_root = ET.fromstring(export.mjcf(hd.model, wrist_pose=hg.world_T_wrist,
                                             finger_diameter=finger_diameter))
        prefix = f"h{h}_"
        for el in hand_root.iter():
            for key in ("name", "joint", "site", "mesh"):
                if key in el.attrib and el.tag not in ("mujoco",):
                    el.attrib[key] = prefix + el.attrib[key]
        for d in hand_root.find("default"):
            d.attrib["class"] = prefix + d.attrib["class"]
            for el in d:
                if el.tag == "geom":
                    el.attrib.update(_contact(mu))
                if el.tag == "joint":
                    el.attrib.update(armature=repr(ARMATURE), damping=repr(DAMPING))
            defaults.append(d)
        for a in hand_root.find("asset") if hand_root.find("asset") is not None else ():
            assets.append(a)  # the body's meshes (the palm), names prefixed above
        for b in hand_root.find("worldbody"):
            b.attrib["childclass"] = prefix + b.attrib["childclass"]
            for el in b.iter("body"):  # the hand carries its own weight (HAND_GRAVCOMP)
                el.attrib["gravcomp"] = repr(HAND_GRAVCOMP)
            world.append(b)
            if palm_pad:
                for i, (c, r) in enumerate(palm_pad_spheres(hd)):
                    ET.SubElement(b, "geom", name=f"{prefix}palm_pad{i}", type="sphere",
                                  pos=_v(c / _M), size=_v(r / _M), mass="0")
        lim = hd.joint_limits
        for j, (jt, q) in enumerate(zip(JOINTS, hg.q)):
            target = float(np.clip(q, lim[j, 0], lim[j, 1]))
            ET.SubElement(actuators, "position", name=f"{prefix}{jt.name}",
                          joint=prefix + jt.name, kp=repr(KP), kv=repr(KV),
                          ctrlrange=_v(lim[j]), user=repr(target))
    T = world_T_object(plan)
    com = obj.center_of_mass
    body = ET.SubElement(world, "body", name="object", pos=_v((T[:3, 3] + com) / _M))
    ET.SubElement(body, "freejoint", name="object")
    inertia = obj.inertia * 1e-9  # g·mm² -> kg·m²
    ET.SubElement(body, "inertial", pos="0 0 0", mass=repr(obj.mass * 1e-3),
                  fullinertia=_v(inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]))
    for part in obj.parts.values():
        P = np.eye(4)
        P[:3, :3] = part.shape.rotation
        P[:3, 3] = (np.asarray(part.shape.center) - com) / _M
        _part_geoms(body, part, mu, P, assets)
    ET.indent(root)
    return ET.tostring(root, "unicode")
