"""The hand's body as model data: capsules over the skeleton, a convex palm, soft pads.

The kinematic model (:mod:`handsym.model`) is a skeleton of points. This module gives it a body,
stated once with a source per number, as the anthropometry of the model is:

* every phalanx and metacarpal is a **capsule** (a segment swept by a ball) from joint centre to
  joint centre, its radius a fraction of the hand breadth HB (:data:`SEGMENT_BODIES`). The
  distal phalanx runs from the DIP (IP) centre to the model's fingertip point, so its rounded
  end (the pulp) reaches one radius beyond the kinematic tip. The index and middle metacarpals,
  which are not in their chains (thesis Section 3.4), are fixed capsules from the CMC (one
  metacarpal length of Table 3.1 behind the MCP, along the finger's base direction) to the MCP;
* the **palm** is the convex hull of the four metacarpals, thickened palmarly and dorsally by
  :data:`PALM` and closed at the thumb's CMC; the ring and small metacarpals are posed by their
  CMC joints, so the palm follows the CMC arch when they flex;
* a soft **pad** lies on the palmar side of each distal phalanx and of the palm, with a
  compliance depth (:data:`PADS`): how far the object may press into it.

A capsule is round: its radius is a quarter of the segment's breadth plus depth (the mean of
the two half-widths), so it is about (breadth - depth)/2 ≈ 1-2 mm narrower than the finger at
the sides and that much deeper palmarly and dorsally.

Posed shapes (:func:`pose`, ``Hand.body(q)``) are in the wrist frame (or the world frame
through ``wrist_pose``), millimetres. The left hand is the right one mirrored in x = 0, like
every result of :class:`~handsym.Hand`. Distances between these shapes and objects are computed
by :mod:`handsym.collision` (coal), not here. See ``docs/body.md`` for the values.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from handsym.cache import ModelCache
from handsym.errors import InputError
from handsym.model import FINGER_NAMES, FINGERS, HandModel, SegmentFormula

if TYPE_CHECKING:
    import trimesh
    from numpy.typing import ArrayLike

    from handsym.hand import Hand

__all__ = ["REFERENCE_HB", "JOINTS", "SegmentBody", "SEGMENT_BODIES", "FIXED_METACARPALS",
           "PalmBody", "PALM", "PadBody", "PADS", "THUMB_PAD_NORMAL", "PAD_CONE_DEG", "BodyModel",
           "Pad", "Capsule", "PosedBody", "shape_names", "cross", "segment_arrays", "palm_vertices",
           "body_model", "pose"]

# --------------------------------------------------------------------------------------------
# Model data: breadths, depths, palm, pads (stated once, each with its source)
# --------------------------------------------------------------------------------------------

#: Hand breadth (mm) of the survey the joint breadths and depths below come from (Garrett 1970,
#: dimension 2, 148 USAF men): the reference the fractions of HB are taken against.
REFERENCE_HB = 89.6
_ESTIMATE_HB = 87.0  # the HB (mm) the project's own estimates below were stated at

_GARRETT = ("Garrett, J. W. (1970), Anthropometry of the Hands of Male Air Force Flight Personnel, "
            "AMRL-TR-69-42 (148 men, mean hand breadth 89.6 mm; greatest breadth and depth of the "
            "joint, sliding caliper, finger free), as read from that report in "
            "github.com/brockliddicoat/theseus, research/gd/redo/scripts/hand_sizes.py at commit "
            "58633f5779cf (the report itself not reached here); scaled with HB")
_EST = "project's estimate (no printed value found): "

#: Garrett 1970's mean joint breadths and depths, mm (breadth, depth): the fingers' PIP and
#: DIP joints (dimensions 13-36, pp. 19-26) and the thumb's IP joint (dimensions 10-11, p. 18).
#: (Greiner 1991's directly measured thumb breadth, 24.0 mm at HB 90.4 mm, is 4 % broader.)
JOINTS: MappingProxyType = MappingProxyType({
    "thumb": MappingProxyType({"IP": (22.9, 20.2)}),
    "index": MappingProxyType({"PIP": (21.5, 19.4), "DIP": (18.4, 15.5)}),
    "middle": MappingProxyType({"PIP": (21.8, 20.1), "DIP": (18.4, 16.0)}),
    "ring": MappingProxyType({"PIP": (20.2, 18.9), "DIP": (17.2, 15.1)}),
    "small": MappingProxyType({"PIP": (17.7, 16.7), "DIP": (15.7, 13.7)}),
})


@dataclass(frozen=True)
class SegmentBody:
    """The thickness of one segment: ``breadth`` (radial-ulnar) and ``depth`` (dorsal-palmar)
    as fractions of HB, at the middle of the segment (the mean of its two end joints where both
    are measured)."""

    breadth_hb: float
    depth_hb: float
    source: str

    def radius(self, hb: float) -> float:
        """The capsule's radius (mm): a quarter of breadth plus depth."""
        return (self.breadth_hb + self.depth_hb) * hb / 4.0


def _sb(breadth_mm: float, depth_mm: float, source: str, hb: float) -> SegmentBody:
    return SegmentBody(breadth_mm / hb, depth_mm / hb, source)


def _joints(finger: str, *joints: str, note: str = "") -> SegmentBody:
    """A segment as thick as the mean of ``joints`` of :data:`JOINTS`."""
    b, d = np.mean([JOINTS[finger][j] for j in joints], axis=0)
    what = " and ".join(joints) + (" joints, their mean" if len(joints) > 1 else " joint")
    return _sb(float(b), float(d), f"{_GARRETT}: {finger} {what}{note}", REFERENCE_HB)


_MC = ("; the metacarpal with its soft tissue taken as thick as the phalanx it carries "
       "(project's estimate; inside the palm, which is what touches)")
_TIP = "; the pulp beyond it narrows (not in the survey), so the capsule is full at the tip"
_THENAR = _EST + "the thumb metacarpal with the thenar muscles over it"

#: finger -> segment -> thickness (fractions of HB).
SEGMENT_BODIES: MappingProxyType = MappingProxyType({
    "thumb": MappingProxyType({
        "metacarpal": _sb(26.0, 24.0, _THENAR, _ESTIMATE_HB),
        "proximal": _joints("thumb", "IP", note="; the MCP is not in the survey"),
        # recalled, not verified: the IP joint's 22.9 x 20.2 mm is this segment's upper bound
        # (the pulp is thinner); taking it (radius +1.0 mm) loses the bottle's power grasp
        "distal": _sb(21.0, 17.0, _EST + "the thumb's pulp, thinner than its IP joint "
                      f"(22.9 x 20.2 mm at HB {REFERENCE_HB} mm, {_GARRETT}); the value "
                      "recalled in an earlier session, kept", _ESTIMATE_HB),
    }),
    **{f: MappingProxyType({
        "metacarpal": _joints(f, "PIP", note=_MC),
        "proximal": _joints(f, "PIP", note="; the MCP end is inside the web, not in the survey"),
        "middle": _joints(f, "PIP", "DIP"),
        "distal": _joints(f, "DIP", note=_TIP),
    }) for f in ("index", "middle", "ring", "small")},
})

#: The metacarpals of Table 3.1 that the index and middle chains leave out (Section 3.4).
FIXED_METACARPALS: MappingProxyType = MappingProxyType({
    "index": SegmentFormula(0.374, 0.126, "Table 3.1 (index metacarpal)"),
    "middle": SegmentFormula(0.373, 0.0, "Table 3.1 (middle metacarpal)"),
})


@dataclass(frozen=True)
class PalmBody:
    """The palm's thickness: the hand's thickness at the metacarpals as a fraction of HB, and
    the share of it on the palmar side of the metacarpal axes."""

    thickness_hb: float
    palmar_share: float
    source: str


PALM = PalmBody(
    32.9 / REFERENCE_HB, 0.6,
    _GARRETT + ": hand thickness, the greatest thickness of the middle finger's MCP joint, "
    "32.9 mm (SD 2.0; dimension 8, p. 16); the 60 % palmar share (the palmar soft tissue and "
    "flexor tendons are thicker than the dorsal skin) is a project's estimate")


@dataclass(frozen=True)
class PadBody:
    """A soft pad: how deep (mm) an object may press into it, and where it is centred."""

    depth: float  #: compliance depth, mm
    at: float  #: for a phalanx pad, where its centre is along the capsule's axis (0 base, 1 tip)
    source: str


#: The pads: each finger's distal phalanx and the palm.
PADS: MappingProxyType = MappingProxyType({
    "distal": PadBody(
        2.0, 0.6,
        "fingertip pulp: compliant below 1 N and stiffening rapidly beyond (Serina, Mote & "
        "Rempel 1997, J. Biomech. 30(10):1035-1040, abstract); about 2 mm at 1 N as later papers "
        "cite its force-displacement curve (not read in the paper itself here); Pawluk & Howe "
        "1999, J. Biomech. Eng. 121(2):178-183: stiffness exponential in indentation over "
        "0-2 N; the centre at 0.6 of the phalanx, the whorl of the pulp, is a project's estimate"),
    "palm": PadBody(
        3.0, 0.5,
        _EST + "the palm's soft tissue over the metacarpal heads is thicker than the pulp's; "
        "centred on the palmar face"),
})

#: Which way the thumb's pad faces. The model's thumb IP axis (D-H row 5, Figure 3.6) is not
#: parallel to its MCP flexion axis, so "the side IP flexion moves toward" is not the side
#: that meets the fingers. Measured instead: over the 30 closest thumb-tip/fingertip approaches
#: among 200 000 random postures (HL 190, HB 90), the other fingertip lies on the +z side of the
#: thumb's IP frame (D-H frame 4) in the mean (cosine 0.85 index, 0.80 middle, 0.54 ring,
#: 0.68 small) and on the side MCP flexion moves toward in none. So the thumb's pad normal is
#: that frame's z axis: the pulp is where opposition puts it (Kapandji's pulp-to-pulp pinch).
THUMB_PAD_NORMAL = ("z axis of the thumb's D-H frame 4 (the IP joint's axis), which points at "
                    "the opposed fingertip; see docs/body.md")

#: Half-angle (deg) of the cone around a pad's palmar normal inside which a contact normal
#: counts as palmar: a default for the planner's contact rule (project's choice).
PAD_CONE_DEG = 60.0


# --------------------------------------------------------------------------------------------
# The numbers of one hand, and its posed shapes
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BodyModel:
    """The body's numbers for one :class:`~handsym.model.HandModel` (mm).

    ``radii[finger][segment]``: capsule radius; ``fixed_metacarpal_lengths``: the index and
    middle metacarpals; ``palm_dorsal``/``palm_palmar``: the palm's half-thicknesses from the
    metacarpal axes; ``pad_depths``: ``{"distal": mm, "palm": mm}``.
    """

    radii: MappingProxyType
    fixed_metacarpal_lengths: MappingProxyType
    palm_dorsal: float
    palm_palmar: float
    pad_depths: MappingProxyType
    #: (4,) mm: how far the palm reaches beside each metacarpal (index .. small): the radius
    #: of the proximal phalanx the metacarpal carries
    palm_half_widths: np.ndarray

    @classmethod
    def from_model(cls, model: HandModel) -> BodyModel:
        """The body's numbers for ``model``'s HL and HB (mm); use the cached :func:`body_model`."""
        hl, hb = model.hl, model.hb
        radii = MappingProxyType({f: MappingProxyType({s: b.radius(hb) for s, b in seg.items()})
                                  for f, seg in SEGMENT_BODIES.items()})
        fixed = MappingProxyType({f: s.length(hl, hb) for f, s in FIXED_METACARPALS.items()})
        t = PALM.thickness_hb * hb
        widths = np.array([radii[f]["proximal"] for f in ("index", "middle", "ring", "small")])
        widths.setflags(write=False)
        return cls(radii, fixed, (1 - PALM.palmar_share) * t, PALM.palmar_share * t,
                   MappingProxyType({k: p.depth for k, p in PADS.items()}), widths)


@dataclass(frozen=True)
class Pad:
    """A posed soft pad: ``center`` (3,) mm on the surface, unit palmar ``normal`` (3,),
    compliance ``depth`` (mm), on the shape named ``shape``."""

    name: str  #: "<finger>_pad" or "palm_pad"
    shape: str
    center: np.ndarray
    normal: np.ndarray
    depth: float


@dataclass(frozen=True)
class Capsule:
    """A posed (tapered) capsule: the points within ``r0 .. r1`` (mm, linear along the axis)
    of the segment ``p0``-``p1`` (3,) mm. ``palmar`` is the unit palmar normal of the segment
    (perpendicular to its axis); ``pad`` its soft pad, if it has one."""

    name: str  #: "<finger>_<segment>", as the links of the URDF/MJCF export
    finger: str
    segment: str  #: "metacarpal", "proximal", "middle" or "distal"
    p0: np.ndarray
    p1: np.ndarray
    r0: float
    r1: float
    palmar: np.ndarray
    pad: Pad | None = None

    @property
    def length(self) -> float:
        """Length of the capsule's axis (mm), centre to centre."""
        return float(np.linalg.norm(self.p1 - self.p0))

    def mesh(self, sections: int = 16) -> trimesh.Trimesh:
        """A ``trimesh.Trimesh`` of the capsule (for drawing and viewing)."""
        import trimesh

        m = trimesh.creation.capsule(height=max(self.length, 1e-9), radius=self.r0,
                                     count=[sections, sections])
        return m.apply_transform(_segment_transform(self.p0, self.p1))


@dataclass(frozen=True)
class PosedBody:
    """The hand's body in one posture: capsules, the palm's convex vertices, the pads.

    All in ``frame`` (``"wrist"`` or ``"world"``), mm. ``capsules`` are in a fixed order
    (:func:`shape_names`); ``palm_vertices`` (k, 3) are the points whose convex hull is the palm.
    """

    frame: str
    side: str
    capsules: tuple[Capsule, ...]
    palm_vertices: np.ndarray
    palm_pad: Pad

    def capsule(self, name: str) -> Capsule:
        """The capsule named ``name`` (e.g. ``"index_distal"``, see :func:`shape_names`)."""
        for c in self.capsules:
            if c.name == name:
                return c
        raise InputError(f"unknown body shape {name!r}; valid: "
                         f"{', '.join(c.name for c in self.capsules)}")

    @property
    def pads(self) -> tuple[Pad, ...]:
        """The five fingertip pads (thumb .. small) and the palm's."""
        return tuple(c.pad for c in self.capsules if c.pad is not None) + (self.palm_pad,)

    def palm_mesh(self) -> trimesh.Trimesh:
        """The palm as a convex ``trimesh.Trimesh``."""
        import trimesh

        return trimesh.convex.convex_hull(self.palm_vertices)

    def meshes(self, sections: int = 16) -> dict:
        """``{shape name: trimesh.Trimesh}`` for every capsule and ``"palm"`` (for plots)."""
        out = {c.name: c.mesh(sections) for c in self.capsules}
        out["palm"] = self.palm_mesh()
        return out


def _segment_transform(p0, p1) -> np.ndarray:
    """4×4 pose whose z axis runs from p0 to p1 and whose origin is their midpoint."""
    d = np.asarray(p1, float) - p0
    n = np.linalg.norm(d)
    z = d / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = cross(z, np.array([1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, cross(z, x), z])
    T[:3, 3] = (np.asarray(p0, float) + p1) / 2
    return T


def shape_names() -> tuple[str, ...]:
    """The capsules' names in the order of :attr:`PosedBody.capsules` (``"palm"`` not
    included): per finger thumb .. small, metacarpal first."""
    out = []
    for f in FINGER_NAMES:
        segs = FINGERS[f].segments
        if f in FIXED_METACARPALS:
            segs = ("metacarpal",) + segs
        out += [f"{f}_{s}" for s in segs]
    return tuple(out)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of (..., 3) arrays (np.cross is ~20 times slower on a few vectors)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def segment_arrays(model: HandModel,
                   frames: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Capsule end points and palmar normals of one posture from its frames (``hand.frames(q)``
    or :func:`handsym.kinematics.finger_frames`) and the hand's ``model``.

    Returns ``p0``, ``p1``, ``palmar``, each (n, 3), in the order of :func:`shape_names`
    (the fast path of :mod:`handsym.collision`; :func:`pose` wraps it in objects).
    """
    body = body_model(model)
    sign = -1.0 if model.side == "left" else 1.0  # a mirror reverses cross products
    p0, p1, axes, fixed_normal = [], [], [], []
    for f in FINGER_NAMES:
        T = frames[f]  # (n + 1, 4, 4)
        if f in FIXED_METACARPALS:
            base = T[0]
            p0.append(base[:3, 3] - body.fixed_metacarpal_lengths[f] * base[:3, 1])
            p1.append(base[:3, 3])
            axes.append(np.zeros(3))
            fixed_normal.append(-base[:3, 2])
        for k in _ROWS[f]:
            p0.append(T[k - 1, :3, 3])
            p1.append(T[k, :3, 3])
            axes.append(T[k - 1, :3, 2])
            fixed_normal.append(T[k - 1, :3, 2] if (f, k) == _THUMB_DISTAL else None)
    p0, p1, axes = np.array(p0), np.array(p1), np.array(axes)
    # positive flexion about a segment's own axis moves its end palmarly
    nrm = sign * cross(axes, p1 - p0)
    for i, n in enumerate(fixed_normal):
        if n is not None:  # fixed metacarpals: the palm's normal; thumb pad: THUMB_PAD_NORMAL
            nrm[i] = n
    return p0, p1, _unit(nrm)


#: finger -> the D-H rows (1-based) that carry a segment
_ROWS = {f: tuple(k for k, row in enumerate(FINGERS[f].dh, start=1) if row.a is not None)
         for f in FINGER_NAMES}
_THUMB_DISTAL = ("thumb", _ROWS["thumb"][-1])
_PALM_FINGERS = ("index", "middle", "ring", "small")


def palm_vertices(model: HandModel, p0: np.ndarray, p1: np.ndarray, palmar: np.ndarray,
                  thumb_base: np.ndarray) -> np.ndarray:
    """The points (k, 3) whose convex hull is the palm, from the posed metacarpals."""
    body = body_model(model)
    i = _METACARPAL_ROWS
    n = palmar[i]  # (4, 3)
    lateral = _unit(cross(p1[i] - p0[i], n)) * body.palm_half_widths[:, None]
    pts = []
    for p in (p0[i], p1[i]):
        for s in (-1.0, 1.0):
            pts.append(p + s * lateral + body.palm_palmar * n)
            pts.append(p + s * lateral - body.palm_dorsal * n)
    m = _unit(n[:2].sum(0))
    pts.append((thumb_base + body.palm_palmar * m)[None])
    pts.append((thumb_base - body.palm_dorsal * m)[None])
    return np.concatenate(pts)


_METACARPAL_ROWS = [shape_names().index(f"{f}_metacarpal") for f in _PALM_FINGERS]
_BODIES = ModelCache("body models", maxsize=16)


def body_model(model: HandModel) -> BodyModel:
    """The :class:`BodyModel` of ``model`` (computed once per model digest)."""
    return _BODIES.get(model, (), lambda: BodyModel.from_model(model))


def pose(hand: Hand, q: ArrayLike, frame: str = "wrist") -> PosedBody:
    """The body of ``hand`` in posture ``q`` (25,) rad: a :class:`PosedBody` in ``frame``."""
    frames = hand.frames(q, frame=frame)
    if frames["thumb"].ndim != 3:
        raise InputError("Hand.body takes one posture, q of shape (25,)")
    body = body_model(hand.model)
    p0, p1, nrm = segment_arrays(hand.model, frames)
    capsules = []
    for i, name in enumerate(shape_names()):
        finger, segment = name.split("_", 1)
        r = body.radii[finger][segment]
        pad = None
        if segment == "distal":
            spec = PADS["distal"]
            centre = p0[i] + spec.at * (p1[i] - p0[i]) + r * nrm[i]
            pad = Pad(f"{finger}_pad", name, centre, nrm[i].copy(), spec.depth)
        capsules.append(Capsule(name, finger, segment, p0[i], p1[i], r, r, nrm[i], pad))
    verts = palm_vertices(hand.model, p0, p1, nrm, frames["thumb"][0, :3, 3])
    palm_n = _unit(nrm[_METACARPAL_ROWS].sum(0))
    palmar_face = verts[(verts - verts.mean(0)) @ palm_n > 0]
    palm_pad = Pad("palm_pad", "palm", palmar_face.mean(0), palm_n, PADS["palm"].depth)
    return PosedBody(frame, hand.side, tuple(capsules), verts, palm_pad)
