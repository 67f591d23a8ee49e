"""Export a hand to URDF (ROS, Pinocchio, yourdfpy) and MJCF (MuJoCo).

The kinematic tree is built from the model data (:data:`handsym.model.FINGERS` D-H rows and
:attr:`HandModel.parameters`), never from numbers typed in here::

    wrist ──fixed──> <finger>_base ──revolute──> link ──revolute──> ... ──fixed──> <finger>_tip
            (wrist_T_base)        (joint 1)              (joint 2..n)      (tail of row n)

A D-H row ``A = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha)`` is split at the joint: the
revolute joint of row k rotates about its own z axis, its fixed origin (in the parent link) is
``Tz(d) Tx(a) Rx(alpha)`` of row k-1 followed by ``Rz(theta_offset)`` of row k. So the frame of
the link moved by joint k is ``base A1 .. A(k-1) Rz(q_k + theta_offset_k)``: its x axis runs
along segment k (length ``a``), where its capsule lies. The tip frame is the D-H frame of the
last row, whose origin is the fingertip of :meth:`handsym.Hand.fingertips`.

The left hand is the right one mirrored in the wrist frame's x = 0 plane. A mirror is not a
rigid motion, so the file gets the *conjugated* frames ``M T M`` (``M = diag(-1, 1, 1)``), as
:meth:`handsym.Hand.frames` reports them: proper rotations with mirrored origins. Conjugating a
rotation about z by M reverses it (``M Rz(q) M = Rz(-q)``), so every joint axis of the left hand
is ``-z``: the same joint angle q then gives the mirrored posture, with the same limits.

Units in the files are SI: metres and radians (handsym works in millimetres). Every number is
written as Python's shortest round-trip ``repr``, so the files reproduce handsym's fingertips to
machine precision. Output is deterministic: the same hand gives the same bytes.

Collision and visual geometry is the hand's body (:mod:`handsym.body`): per segment a capsule
of the body's radius (URDF: a cylinder and two spheres, the format has no capsule; MJCF: a
capsule), the index and middle metacarpals as capsules on their base links, a knuckle ball on
each zero-length link, and the palm's convex hull (at zero CMC angles) on the wrist: inline
in the MJCF, as a binary STL beside the URDF (``<file>.palm.stl``, metres). ``finger_diameter``
gives every capsule one diameter instead (the export's former 0.2 HB).

Not carried by the files (see ``docs/export.md``): the joint couplings of
:data:`handsym.model.COUPLINGS`, dynamics (URDF ``effort``/``velocity`` are required by the
format and written as 0; no ``<inertial>``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from fractions import Fraction
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from handsym import __version__
from handsym import body as _body
from handsym.arrays import as_rigid_transform
from handsym.frames import mirror_pose
from handsym.kinematics import finger_frames

__all__ = ["FORMATS", "Link", "kinematic_tree", "palm_stl", "palm_vertices", "write_urdf",
           "rpy", "quaternion", "urdf", "mjcf", "write"]
from handsym.model import (
    FINGERS,
    JOINT_NAMES,
    JOINTS,
    HandModel,
    check_positive_length,
)

FORMATS = ("urdf", "mjcf")


_MM_PER_M = 1000.0  # divide, not multiply by 1e-3: 9 mm is 0.009 m, not 0.009000000000000001
_RGBA = (0.87, 0.72, 0.6, 1.0)  # skin tone, visual only
_MJCF_CLASS = "handsym"


# --------------------------------------------------------------------------------------------
# The kinematic tree (plain data, metres)
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Link:
    """One link of the exported tree and the joint that attaches it to its parent.

    ``origin`` is ``parent_T_link`` at q = 0 (4×4, metres); ``axis`` the revolute joint's axis
    in the link frame (``None`` for a fixed joint); ``limits`` (lower, upper) rad.
    ``segment`` is the capsule's end points in the link frame (metres) and ``radius`` its
    radius (metres, the body's: :mod:`handsym.body`); ``None`` for the wrist, the tips and
    the bases of fingers without a fixed metacarpal. A zero-length link (between the two axes
    of a two-axis joint) has equal end points: its geometry is a ball at the joint (a
    knuckle) of the radius of the segment that follows.
    """

    name: str
    kind: str  #: "wrist", "base", "segment" (moved by a revolute joint) or "tip"
    parent: str | None
    joint: str | None
    origin: np.ndarray
    axis: tuple[float, float, float] | None = None
    limits: tuple[float, float] | None = None
    segment: tuple[np.ndarray, np.ndarray] | None = None
    radius: float | None = None  #: of the capsule (or knuckle ball), metres


def _cos_sin_pi(frac: Fraction) -> tuple[float, float]:
    """cos, sin of ``frac * pi``; exact for multiples of pi/2 (so 0 is 0, not 6e-17)."""
    exact = {0: (1.0, 0.0), 1: (0.0, 1.0), 2: (-1.0, 0.0), 3: (0.0, -1.0)}
    if (2 * frac).denominator == 1:
        return exact[int(2 * frac) % 4]
    return math.cos(math.pi * frac), math.sin(math.pi * frac)


def _rz(c: float, s: float) -> np.ndarray:
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(c: float, s: float) -> np.ndarray:
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def _link_name(finger: str, joint_name: str, segment: str | None) -> str:
    """A link carrying a segment is named after it; a zero-length link after its joint."""
    if segment is not None:
        return f"{finger}_{segment}"
    anatomical = JOINTS[JOINT_NAMES.index(joint_name)].anatomical_joint
    return f"{finger}_{anatomical.lower()}_link"


def kinematic_tree(model: HandModel, finger_diameter: float | None = None) -> tuple[Link, ...]:
    """The links of the exported hand, parents before children (metres, radians).

    Built from ``FINGERS`` (the D-H rows), ``model.segment_lengths`` and
    ``model.base_transform`` (both read from ``model.parameters``); for ``model.side ==
    "left"`` every frame is conjugated by the mirror and every joint axis is ``-z``. Radii are
    the body's (:func:`handsym.body.body_model`), or ``finger_diameter / 2`` (mm) for all.
    """
    mirror = model.side == "left"
    body = _body.body_model(model)

    def radius(finger, segment):
        r = body.radii[finger][segment] if finger_diameter is None else finger_diameter / 2
        return r / _MM_PER_M

    def place(T_mm: np.ndarray) -> np.ndarray:
        T = mirror_pose(T_mm) if mirror else T_mm.copy()
        T[:3, 3] /= _MM_PER_M
        return T

    def point(p_mm) -> np.ndarray:
        p = np.array(p_mm, dtype=float) / _MM_PER_M
        if mirror:
            p[0] = -p[0]
        return p

    axis = (0.0, 0.0, -1.0) if mirror else (0.0, 0.0, 1.0)
    limits = {j.name: (float(j_lo), float(j_hi))
              for j, (j_lo, j_hi) in zip(JOINTS, model.joint_limits)}
    links = [Link("wrist", "wrist", None, None, np.eye(4))]
    for finger, chain in FINGERS.items():
        lengths = model.segment_lengths[finger]
        base = f"{finger}_base"
        fixed = None, None
        if finger in body.fixed_metacarpal_lengths:  # along -y of the base frame, to the MCP
            fixed = ((point((0.0, -body.fixed_metacarpal_lengths[finger], 0.0)),
                      point((0.0, 0.0, 0.0))), radius(finger, "metacarpal"))
        links.append(Link(base, "base", "wrist", f"{base}_joint",
                          place(model.base_transform(finger)), segment=fixed[0],
                          radius=fixed[1]))
        parent, tail = base, np.eye(4)  # tail: the fixed part of the previous row (mm)
        rows = chain.dh
        for k, row in enumerate(rows):
            a = 0.0 if row.a is None else lengths[row.a]
            name = _link_name(finger, row.joint, row.a)
            origin = tail @ _rz(*_cos_sin_pi(row.theta_offset))
            end = (a, 0.0, row.d)
            segment = (point((0.0, 0.0, 0.0)), point(end))
            carried = row.a or next(r.a for r in rows[k:] if r.a is not None)
            links.append(Link(name, "segment", parent, row.joint, place(origin), axis,
                              limits[row.joint], segment, radius(finger, carried)))
            parent = name
            tail = _translation(*end) @ _rx(*_cos_sin_pi(row.alpha))
        links.append(Link(f"{finger}_tip", "tip", parent, f"{finger}_tip_joint", place(tail)))
    names = [lk.name for lk in links]
    assert len(set(names)) == len(names), "link names must be unique"
    return tuple(links)


# --------------------------------------------------------------------------------------------
# Number formatting and rotations
# --------------------------------------------------------------------------------------------

def _num(x: float) -> str:
    """Shortest round-trip decimal of ``x`` (no "-0")."""
    x = float(x)
    if x == 0.0:
        return "0"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation matrix: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: only roll -/+ yaw is defined
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method), ``w >= 0``."""
    t = np.trace(R)
    if t > max(R[0, 0], R[1, 1], R[2, 2]):
        w = math.sqrt(1.0 + t) / 2
        q = (w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w))
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        r = math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        v = [0.0, 0.0, 0.0]
        v[i] = r / 2
        v[j] = (R[j, i] + R[i, j]) / (2 * r)
        v[k] = (R[k, i] + R[i, k]) / (2 * r)
        q = ((R[k, j] - R[j, k]) / (2 * r), *v)
    return tuple(-c for c in q) if q[0] < 0 else q


def _z_to(u: np.ndarray) -> tuple[float, float, float]:
    """rpy of a rotation taking +z to the unit vector ``u`` (URDF cylinders lie along z)."""
    return 0.0, math.acos(max(-1.0, min(1.0, u[2]))), math.atan2(u[1], u[0])


# --------------------------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------------------------

def _header(model: HandModel, fmt: str, diameter: float | None) -> str:
    shapes = ("the hand's body (handsym.body: capsules per segment, convex palm)"
              if diameter is None else f"capsules of diameter {_num(diameter)} mm")
    return (f" {fmt.upper()} of the {model.side} hand of handsym {__version__}: preset "
            f"{model.preset!r}, HL = {_num(model.hl)} mm, HB = {_num(model.hb)} mm. "
            f"Units: metres, radians. Geometry: {shapes}. "
            "Joint couplings and dynamics are not included (see docs/export.md). ")


def _to_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def _diameter(finger_diameter) -> float | None:
    if finger_diameter is None:
        return None
    return check_positive_length("finger_diameter", finger_diameter)


def palm_vertices(model: HandModel) -> np.ndarray:
    """The palm's convex vertices (k, 3) in the wrist frame at zero CMC angles, metres."""
    frames = {f: T[0] for f, T in finger_frames(model, np.zeros((1, len(JOINTS)))).items()}
    p0, p1, nrm = _body.segment_arrays(model, frames)
    return _body.palm_vertices(model, p0, p1, nrm, frames["thumb"][0, :3, 3]) / _MM_PER_M


def palm_stl(model: HandModel) -> bytes:
    """The palm's convex hull as a binary STL (metres), for the URDF's mesh."""
    import trimesh

    return trimesh.convex.convex_hull(palm_vertices(model)).export(file_type="stl")


def urdf(model: HandModel, finger_diameter: float | None = None,
         palm_file: str | None = None) -> str:
    """The URDF text of ``model`` (root link ``wrist``; metres, radians).

    Capsules (cylinder + two spheres, the URDF has no capsule) of the body's radii, or all of
    diameter ``finger_diameter`` (mm). ``palm_file``: the palm's mesh (:func:`palm_stl`),
    relative to the URDF; ``None`` leaves the palm out (:func:`write_urdf` writes both).
    """
    diameter = _diameter(finger_diameter)
    robot = ET.Element("robot", name=f"handsym_{model.side}_hand")
    robot.append(ET.Comment(_header(model, "urdf", diameter)))
    material = ET.SubElement(robot, "material", name="skin")
    ET.SubElement(material, "color", rgba=_vec(_RGBA))
    for link in kinematic_tree(model, diameter):
        if link.parent is not None:
            kind = "fixed" if link.axis is None else "revolute"
            joint = ET.SubElement(robot, "joint", name=link.joint, type=kind)
            ET.SubElement(joint, "parent", link=link.parent)
            ET.SubElement(joint, "child", link=link.name)
            ET.SubElement(joint, "origin", xyz=_vec(link.origin[:3, 3]),
                          rpy=_vec(rpy(link.origin[:3, :3])))
            if link.axis is not None:
                ET.SubElement(joint, "axis", xyz=_vec(link.axis))
                # effort and velocity are required by the format; the model has no dynamics.
                ET.SubElement(joint, "limit", lower=_num(link.limits[0]),
                              upper=_num(link.limits[1]), effort="0", velocity="0")
        element = ET.SubElement(robot, "link", name=link.name)
        if link.parent is None and palm_file is not None:
            for tag in ("visual", "collision"):
                g = ET.SubElement(element, tag)
                ET.SubElement(ET.SubElement(g, "geometry"), "mesh", filename=palm_file)
                if tag == "visual":
                    ET.SubElement(g, "material", name="skin")
        if link.segment is not None:
            radius = link.radius
            p0, p1 = link.segment
            length = float(np.linalg.norm(p1 - p0))
            parts = [("sphere", p0, (0.0, 0.0, 0.0), {"radius": _num(radius)})]
            if length > 0:  # a capsule: cylinder and two spheres (URDF has no capsule)
                parts = [("cylinder", (p0 + p1) / 2, _z_to((p1 - p0) / length),
                          {"radius": _num(radius), "length": _num(length)}),
                         *parts, ("sphere", p1, (0.0, 0.0, 0.0), {"radius": _num(radius)})]
            for tag in ("visual", "collision"):
                for shape, xyz, angles, size in parts:
                    g = ET.SubElement(element, tag)
                    ET.SubElement(g, "origin", xyz=_vec(xyz), rpy=_vec(angles))
                    ET.SubElement(ET.SubElement(g, "geometry"), shape, size)
                    if tag == "visual":
                        ET.SubElement(g, "material", name="skin")
    return _to_text(robot)


def mjcf(model: HandModel, wrist_pose: ArrayLike | None = None,
         finger_diameter: float | None = None) -> str:
    """The MJCF text of ``model``; the ``wrist`` body sits at ``wrist_pose`` (world_T_wrist,
    mm, default identity) in the world body. Tip frames are sites ``<finger>_tip``.

    Joints have no armature, damping, stiffness or friction (kinematics only); the body's
    geoms (named as :func:`handsym.body.shape_names`, knuckles after their links, ``palm``)
    collide with the environment's default geoms but not with each other (the finger bases
    of the model are closer together than a finger is thick).
    """
    diameter = _diameter(finger_diameter)
    W = np.array(as_rigid_transform(np.eye(4) if wrist_pose is None else wrist_pose))
    W[:3, 3] /= _MM_PER_M
    root = ET.Element("mujoco", model=f"handsym_{model.side}_hand")
    root.append(ET.Comment(_header(model, "mjcf", diameter)))
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    # A default class of its own (the wrist's childclass), so that geoms a user adds to the
    # scene keep MuJoCo's global defaults.
    default = ET.SubElement(ET.SubElement(root, "default"), "default", {"class": _MJCF_CLASS})
    ET.SubElement(default, "joint", type="hinge", armature="0", damping="0", stiffness="0",
                  frictionloss="0")
    # contype 2 / conaffinity 1: touches the scene's default geoms (1/1), not the hand itself.
    ET.SubElement(default, "geom", type="capsule", contype="2", conaffinity="1",
                  rgba=_vec(_RGBA))
    ET.SubElement(default, "site", size="0.002", rgba="1 0 0 1")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "mesh", name="palm", vertex=_vec(palm_vertices(model).ravel()))
    world = ET.SubElement(root, "worldbody")
    bodies = {}
    for link in kinematic_tree(model, diameter):
        T = W if link.parent is None else link.origin
        attrs = {"pos": _vec(T[:3, 3]), "quat": _vec(quaternion(T[:3, :3]))}
        if link.kind == "tip":
            ET.SubElement(bodies[link.parent], "site", name=link.name, **attrs)
            continue
        parent = world if link.parent is None else bodies[link.parent]
        if link.parent is None:
            attrs["childclass"] = _MJCF_CLASS
        body = bodies[link.name] = ET.SubElement(parent, "body", name=link.name, **attrs)
        if link.parent is None:
            ET.SubElement(body, "geom", name="palm", type="mesh", mesh="palm")
        if link.axis is not None:
            ET.SubElement(body, "joint", name=link.joint, axis=_vec(link.axis),
                          range=_vec(link.limits))
        if link.segment is not None:
            p0, p1 = link.segment
            size = _num(link.radius)
            name = f"{link.name[:-5]}_metacarpal" if link.kind == "base" else link.name
            if np.array_equal(p0, p1):  # a zero-length link: a knuckle sphere (gives it mass)
                ET.SubElement(body, "geom", name=name, type="sphere", pos=_vec(p0), size=size)
            else:
                ET.SubElement(body, "geom", name=name, fromto=_vec(np.concatenate((p0, p1))),
                              size=size)
    return _to_text(root)


def write_urdf(model: HandModel, path: str | PathLike,
               finger_diameter: float | None = None) -> Path:
    """Write the URDF to ``path`` and the palm's mesh beside it (``<path>.palm.stl``)."""
    path = Path(path)
    palm = path.with_name(path.name + ".palm.stl")
    out = write(urdf(model, finger_diameter, palm_file=palm.name), path)
    palm.write_bytes(palm_stl(model))
    return out


def write(text: str, path: str | PathLike) -> Path:
    """Write ``text`` to ``path`` (UTF-8); raise ``ValueError`` if the folder does not exist."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"path {str(path)!r}: folder {str(path.parent)!r} does not exist")
    path.write_text(text, encoding="utf-8")
    return path
