"""The posed body of a hand as a :class:`~handsym.collision.core.Collider` (coal capsules and the
convex palm) and its self-collision pairs and allowances (see :mod:`handsym.collision`).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING

import coal
import numpy as np

from handsym import body as _body
from handsym.cache import ModelCache
from handsym.collision.core import _IDENTITY, Collider, Distance, _Piece, _Shape, _transform
from handsym.errors import InputError

if TYPE_CHECKING:
    from handsym.hand import Hand

__all__ = ["hand_collider", "SELF_EXCLUDED", "self_pairs", "self_distances", "self_allowance"]


_CAPSULES = ModelCache("body capsules (coal)", maxsize=16)
_PALMS: OrderedDict = OrderedDict()


def _hand_capsules(hand) -> tuple:
    """coal.Capsule per shape of the body (radius and length fixed per hand)."""
    def build():
        p0, p1, _ = _body.segment_arrays(hand.model, hand.frames(hand.neutral_posture))
        radii = _body.body_model(hand.model).radii
        caps = []
        for name, a, b in zip(_body.shape_names(), p0, p1):
            finger, segment = name.split("_", 1)
            caps.append(coal.Capsule(radii[finger][segment], float(np.linalg.norm(b - a))))
        return tuple(caps)

    return _CAPSULES.get(hand.model, (), build)


def _palm_convex(vertices: np.ndarray):
    # keyed by the exact vertices: a rounded key handed a posture the hull of another one
    # within 1e-9 mm, made by whichever came first (a result depending on what ran before)
    V = np.ascontiguousarray(vertices, dtype=float)
    key = (V.shape, V.tobytes())
    cv = _PALMS.get(key)
    if cv is None:
        pts = coal.StdVec_Vec3s()
        pts.extend(list(vertices))
        cv = coal.Convex.convexHull(pts, False, None)
        _PALMS[key] = cv
        if len(_PALMS) > 256:
            _PALMS.popitem(last=False)
    else:
        _PALMS.move_to_end(key)
    return cv


#: where a capsule's axis is sampled (for its depth into a mesh), from -1 to 1 of half its length
_AXIS_STEPS = np.linspace(-1.0, 1.0, 9)


def _frames_along(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Rotations (n, 3, 3) whose z axis runs from p0 to p1 (coal's capsules lie along z)."""
    z = p1 - p0
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    helper = np.where(np.abs(z[:, :1]) < 0.9, _EX, _EY)
    x = _body.cross(z, helper)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return np.stack([x, _body.cross(z, x), z], axis=2)


_EX, _EY = np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])


def hand_collider(hand: Hand, q, frame: str = "world") -> Collider:
    """The posed body of ``hand`` at ``q`` (25,) rad in ``frame`` (``"world"``: through
    ``hand.wrist_pose``; ``"wrist"``): capsules named as :func:`handsym.body.shape_names`
    and ``"palm"``."""
    frames = hand.frames(q, frame=frame)
    if frames["thumb"].ndim != 3:
        raise InputError("hand_collider takes one posture, q of shape (25,)")
    p0, p1, nrm = _body.segment_arrays(hand.model, frames)
    R = _frames_along(p0, p1)
    mid = (p0 + p1) / 2
    caps = _hand_capsules(hand)
    half = np.array([c.halfLength for c in caps])
    axes = mid[:, None, :] + (_AXIS_STEPS[None, :] * half[:, None])[..., None] * R[:, None, :, 2]
    shapes = []
    for k, (name, cap) in enumerate(zip(_body.shape_names(), caps)):
        piece = _Piece(cap, _transform(R[k], mid[k]), mid[k], half[k] + cap.radius,
                       samples=(axes[k], cap.radius))
        shapes.append(_Shape(name, (piece,)))
    verts = _body.palm_vertices(hand.model, p0, p1, nrm, frames["thumb"][0, :3, 3])
    c = verts.mean(0)
    palm = _Piece(_palm_convex(verts), _IDENTITY, c, float(np.linalg.norm(verts - c, axis=1).max()),
                  samples=(verts, 0.0))  # its vertices; _query adds their midpoints
    shapes.append(_Shape("palm", (palm,)))
    return Collider(shapes)


#: Pairs of body shapes not checked against each other, and why:
#: a segment and the next one of its finger (they share a joint); any two metacarpals, and the
#: palm with any metacarpal (the palm is their hull); the palm with each proximal phalanx
#: (it starts at the palm's MCP edge); and, for neighbouring fingers, each one's metacarpal
#: with the other's proximal phalanx (they meet in the knuckles' web). The model's finger
#: bases are closer together than a finger is thick (index-middle MCPs 11 mm apart at HL 190,
#: against capsule radii of 10.6 and 10.7 mm), so neighbouring fingers overlap at the MCP in
#: every posture: how much they overlap when straight is :func:`self_allowance`.
def _excluded() -> frozenset:
    names = _body.shape_names()
    out = set()
    for a, b in zip(names, names[1:]):
        if a.split("_")[0] == b.split("_")[0]:
            out.add(frozenset((a, b)))
    mcs = [n for n in names if n.endswith("_metacarpal")]
    out |= {frozenset((a, b)) for a in mcs for b in mcs if a != b}
    out |= {frozenset(("palm", m)) for m in mcs}
    out |= {frozenset(("palm", n)) for n in names if n.endswith("_proximal")}
    fingers = ("index", "middle", "ring", "small")
    for a, b in zip(fingers, fingers[1:]):
        out |= {frozenset((f"{a}_metacarpal", f"{b}_proximal")),
                frozenset((f"{a}_proximal", f"{b}_metacarpal"))}
    return frozenset(out)


SELF_EXCLUDED: frozenset = _excluded()


def self_pairs() -> tuple[tuple[str, str], ...]:
    """The pairs of body shapes :func:`self_distances` checks (finger–finger, finger–palm)."""
    names = _body.shape_names() + ("palm",)
    return tuple((a, b) for i, a in enumerate(names) for b in names[i + 1:]
                 if frozenset((a, b)) not in SELF_EXCLUDED)


def self_distances(hand: Hand, q) -> list[Distance]:
    """Finger–finger and finger–palm signed distances of one posture (wrist frame), one per
    pair of :func:`self_pairs`. Compare with :func:`self_allowance`: two fingers
    interpenetrate when their distance is below minus its allowance."""
    c = hand_collider(hand, q, frame="wrist")
    return c.distances(c, self_pairs())


_ALLOWANCES = ModelCache("self-collision allowances", maxsize=16)


def self_allowance(hand: Hand) -> dict:
    """``{(shape_a, shape_b): mm}`` per pair of :func:`self_pairs`: how far the two overlap
    with every joint at 0 (straight fingers, no ab/ad), 0 if they are apart. The model's
    neighbouring fingers overlap there by up to ~10 mm at the MCP (their bases are closer
    together than real fingers are thick), so a check for crossed fingers counts an overlap
    beyond it."""
    zero = np.zeros(len(hand.joint_names))
    out = _ALLOWANCES.get(hand.model, (), lambda: {
        (d.shape_a, d.shape_b): max(0.0, -d.distance) for d in self_distances(hand, zero)})
    return dict(out)
