"""The hand's body as the grasp methods see it: the capsules of :mod:`handsym.body` along the
skeleton and its convex palm, posed in the object frame (mm), batched over postures where the
searches need it.

A capsule enters the object by ``r - sd`` (its radius less the object's signed distance at
its axis, taken at samples along the axis: exact for the primitives' Euclidean distance
fields). A pad (distal phalanx, palm) may be pressed in by its compliance depth
(``handsym.body.PADS``); any other segment by ``PENETRATION_TOL``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from handsym.body import PADS, body_model, palm_vertices, segment_arrays, shape_names
from handsym.cache import ModelCache
from handsym.hand import Hand
from handsym.model import FINGERS

__all__ = ["PAD_COMPRESSION", "CONTACT_CONE_DEG", "posed_arrays", "PENETRATION_TOL",
           "allowed_depth",
           "chain_segments", "chain_clearance", "body_depths", "object_normal", "pad_target",
           "distal_radius", "segment_radius", "tip_offset", "segment_contact", "contact_normal",
           "palm_standoff"]

PENETRATION_TOL = 0.5  #: mm: how deep a segment without a pad may dip into the object
#: deg: a contact is on a segment's palmar side when the object's normal there, reversed, is
#: within this of the segment's palmar normal. Wider than ``handsym.body.PAD_CONE_DEG`` (60°,
#: round the pad's centre) because the fingertip pulp wraps round the end of the distal
#: phalanx up to the nail (project's choice; 90° would be the fingertip's very end).
CONTACT_CONE_DEG = 75.0
#: mm: how far a fingertip target presses the distal pad (half its 2 mm compliance depth)
PAD_COMPRESSION = 0.5 * PADS["distal"].depth
AXIS_SAMPLES = 24


def segment_radius(hand: Hand, finger: str, segment: str) -> float:
    return float(body_model(hand.model).radii[finger][segment])


def distal_radius(hand: Hand, finger: str) -> float:
    return segment_radius(hand, finger, "distal")


def allowed_depth(segment: str) -> float:
    """How far (mm) the object may press into ``segment`` ("palm" or a phalanx name)."""
    if segment == "distal":
        return PADS["distal"].depth
    if segment == "palm":
        return PADS["palm"].depth
    return PENETRATION_TOL


def chain_segments(hand: Hand, frames, finger, start: int = 0):
    """The capsules of ``finger``'s chain beyond D-H frame ``start``, from ``frames`` (the
    finger's (…, n+1, 4, 4) in the object frame): a list of (segment, p0 (…, 3),
    p1 (…, 3), radius mm, unit palmar normal (…, 3))."""
    sign = -1.0 if hand.side == "left" else 1.0  # a mirror reverses cross products
    radii = body_model(hand.model).radii[finger]
    out = []
    for k, row in enumerate(FINGERS[finger].dh, start=1):
        if row.a is None or k - 1 < start:
            continue
        a, b = frames[..., k - 1, :3, 3], frames[..., k, :3, 3]
        if finger == "thumb" and row.a == "distal":  # as handsym.body.THUMB_PAD_NORMAL
            n = frames[..., k - 1, :3, 2] + 0.0 * a
        else:  # as handsym.body.segment_arrays, batched
            n = sign * np.cross(frames[..., k - 1, :3, 2], b - a)
        n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
        out.append((row.a, a, b, float(radii[row.a]), n))
    return out


#: mm beyond a capsule's radius up to which :func:`chain_clearance` is exact
CLEARANCE_BOUND = 10.0


def _axis_points(p0, p1, n=AXIS_SAMPLES):
    s = np.linspace(0.0, 1.0, n)
    return p0[..., None, :] + s[:, None] * (p1 - p0)[..., None, :]  # (…, n, 3)


def chain_clearance(obj, hand: Hand, Q, T, finger, start: int = 0) -> np.ndarray:
    """(N,) per posture of ``Q`` (N, 25): the smallest clearance (mm, negative inside) between
    the object and ``finger``'s capsules beyond D-H frame ``start``; ``T`` the wrist's pose.
    Exact up to ``CLEARANCE_BOUND`` mm; a chain farther from a mesh than that may read as
    exactly that far (its callers ask only whether it touches or enters)."""
    fr = hand.frames(Q)[finger]
    fr = np.einsum("ij,...jk->...ik", T, fr)
    segments = chain_segments(hand, fr, finger, start)
    if not segments:
        return np.full(len(Q), np.inf)
    # every segment's axis in one query (a mesh's cost is mostly per call); each segment's
    # bound beyond its radius keeps the sign of every clearance
    pts = np.stack([_axis_points(p0, p1) for _, p0, p1, _, _ in segments])  # (S, N, n, 3)
    r = np.array([seg[3] for seg in segments])
    d = obj.signed_distance(pts, bound=(r + CLEARANCE_BOUND)[:, None, None]).min(axis=-1)
    return (d - r[:, None]).min(axis=0)


def _palm_samples(verts) -> np.ndarray:
    """Points on the palm's convex hull: its vertices, edge midpoints and face centroids."""
    hull = ConvexHull(verts)
    tri = verts[hull.simplices]  # (m, 3, 3)
    mids = 0.5 * (tri + np.roll(tri, 1, axis=1))
    cent = tri.mean(axis=1)
    thirds = (2 * cent[:, None] + tri) / 3
    return np.concatenate([verts, mids.reshape(-1, 3), cent, thirds.reshape(-1, 3)])


def posed_arrays(hand: Hand, q, T):
    """Every capsule of one posture in the object frame: ``names``, p0, p1 (n, 3), radii (n,),
    palmar (n, 3), and the palm's hull vertices (k, 3)."""
    frames = hand.frames(q)
    p0, p1, nrm = segment_arrays(hand.model, frames)
    verts = palm_vertices(hand.model, p0, p1, nrm, frames["thumb"][0, :3, 3])
    R, t = T[:3, :3], T[:3, 3]
    names = shape_names()
    body = body_model(hand.model)
    radii = np.array([body.radii[n.split("_", 1)[0]][n.split("_", 1)[1]] for n in names])
    return names, p0 @ R.T + t, p1 @ R.T + t, radii, nrm @ R.T, verts @ R.T + t


def body_depths(obj, hand: Hand, q, T) -> list[tuple[str, str, float]]:
    """How deep each shape of the body enters the object (mm; negative: its clearance):
    (finger or "palm", segment, depth) for every capsule and the palm."""
    names, p0, p1, radii, _, verts = posed_arrays(hand, q, T)
    sd = obj.signed_distance(_axis_points(p0, p1)).min(axis=-1)
    out = [(n.split("_", 1)[0], n.split("_", 1)[1], float(r - d))
           for n, r, d in zip(names, radii, sd)]
    out.append(("palm", "palm", float(-obj.signed_distance(_palm_samples(verts)).min())))
    return out


def object_normal(obj, p, h: float = 1e-3) -> np.ndarray:
    """The object's outward unit normal near ``p`` (…, 3): the gradient of its signed
    distance by central differences (works for any object with a distance field)."""
    p = np.asarray(p, dtype=float)
    g = np.stack([obj.signed_distance(p + h * e) - obj.signed_distance(p - h * e)
                  for e in np.eye(3)], axis=-1)
    return g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-12)


def contact_normal(obj, achieved, axis_point, axis_distance: float) -> np.ndarray:
    """The outward unit normal (3,) of a capsule's contact: from the object's surface point
    ``achieved`` toward the capsule's axis point ``axis_point`` nearest the object (object
    frame, mm; ``axis_distance``: the object's signed distance there), i.e. the pair's witness
    direction, as coal reports it. On a smooth surface it
    is the object's normal at ``achieved``; at an edge (a flute's lip on the screwdriver's
    handle, a facet edge of a mesh, a box's edge) the surface has a cone of normals and the
    one of either face misstates which side of the capsule touches (measured on the
    screwdriver at HL 190: 68-90° off the palmar normal on one face for contacts 3-16° off it
    by this direction). An axis point on or inside the surface (a capsule sunk by more than
    its radius) falls back to the surface's normal."""
    w = np.asarray(axis_point, dtype=float) - np.asarray(achieved, dtype=float)
    d = float(np.linalg.norm(w))
    if d > 1e-6 and axis_distance > 1e-6:
        return w / d
    return object_normal(obj, achieved)


def tip_offset(hand: Hand, finger) -> float:
    """How far (mm) the skeleton's fingertip stays off a surface its pad presses on: the
    distal capsule's radius less PAD_COMPRESSION. Its end cap is palmar pulp within
    ``PAD_CONE_DEG`` of the pad's normal; the checks reject a contact outside that cone."""
    return distal_radius(hand, finger) - PAD_COMPRESSION


def pad_target(obj, hand: Hand, finger, p) -> np.ndarray:
    """Where the skeleton's fingertip goes so that the distal pad presses PAD_COMPRESSION into
    the surface at ``p`` (object frame): ``p + n (r - δ)`` along the object's normal."""
    return np.asarray(p) + object_normal(obj, p) * tip_offset(hand, finger)


#: mm: :func:`segment_contact`'s ``near``: axis points this much farther from the object than
#: the nearest still touch it (a capsule along a face, tilted by the pad's compression)
NEAR_TIE = 0.5


def segment_contact(obj, hand: Hand, q, T, finger, segment, target=None, side="right",
                    face="palmar", tol: float = 0.25, near=None):
    """The contact of ``finger``'s ``segment`` capsule with the object in posture ``q``, or
    None if its clearance exceeds ``tol`` mm: the axis point nearest the object, the surface
    point under it (``achieved``), the object's normal there, the pad's compression and the
    angle of the contact from the segment's ``face`` normal ("palmar", or "radial": toward
    the thumb). ``near`` (3,) mm, object frame: of the axis points within :data:`NEAR_TIE`
    of the nearest (a capsule lying along a face touches it along a line), the one nearest
    ``near`` (where a pinch's other digit presses across the part)."""
    from handsym.grasp.synthesis.geometry import closest_on_object
    from handsym.grasp.synthesis.types import Contact

    fr = np.einsum("ij,...jk->...ik", T, hand.frames(q)[finger])
    for seg, p0, p1, r, palmar in chain_segments(hand, fr, finger):
        if seg != segment:
            continue
        pts = _axis_points(p0, p1, 200)
        sd = obj.signed_distance(pts)
        i = int(np.argmin(sd))
        if sd[i] - r > tol:
            return None
        if near is not None:
            tied = np.flatnonzero(sd <= sd[i] + NEAR_TIE)
            i = int(tied[np.argmin(np.linalg.norm(pts[tied] - near, axis=1))])
        achieved = closest_on_object(obj, pts[i])
        n = contact_normal(obj, achieved, pts[i], float(sd[i]))
        ref = palmar
        if face == "radial":  # toward the thumb: -x of the wrist (right hand), +x (left)
            x = T[:3, 0] * (1.0 if hand.side == "left" else -1.0)
            axis = (p1 - p0) / np.linalg.norm(p1 - p0)
            ref = x - axis * (x @ axis)
            ref = ref / np.linalg.norm(ref)
        ang = float(np.degrees(np.arccos(np.clip(-n @ ref, -1.0, 1.0))))
        if finger == "thumb" and segment == "distal" and face == "palmar":
            # the thumb's pulp spans its anatomical palmar side (where IP flexion moves the
            # tip) round to THUMB_PAD_NORMAL (where this model's opposition meets the
            # fingers, 90° from it): a contact within the cone of either is on the pulp
            k = len(FINGERS["thumb"].dh)
            sign = -1.0 if hand.side == "left" else 1.0
            flex = sign * np.cross(fr[k - 1, :3, 2], p1 - p0)
            flex = flex / np.linalg.norm(flex)
            ang = min(ang, float(np.degrees(np.arccos(np.clip(-n @ flex, -1.0, 1.0)))))
        return Contact(finger, segment, achieved if target is None else np.asarray(target),
                       achieved, side, n, float(max(r - sd[i], 0.0)), ang, face)
    raise ValueError(f"the {finger} has no {segment} segment")


def palm_standoff(hand: Hand) -> float:
    """How far (mm) the metacarpals' axes stay from a surface the palm rests on: the palm's
    palmar thickness less half its pad's compliance depth."""
    return float(body_model(hand.model).palm_palmar - 0.5 * PADS["palm"].depth)


_LONG_FINGERS = ("index", "middle", "ring", "small")
#: a metacarpal and the neighbouring finger's proximal phalanx meet at the MCPs, which in the
#: model are closer than a finger is thick (as handsym.collision.SELF_EXCLUDED says of the
#: neighbouring proximal phalanges): not checked against each other
MCP_NEIGHBOURS = frozenset(frozenset((f"{a}_metacarpal", f"{b}_proximal"))
                           for a in _LONG_FINGERS for b in _LONG_FINGERS
                           if abs(_LONG_FINGERS.index(a) - _LONG_FINGERS.index(b)) == 1)


_OVERLAPS = ModelCache("finger base overlaps", maxsize=64)
_PAIRS = ModelCache("self-clearance pairs", maxsize=64)


def base_overlaps(hand: Hand) -> dict:
    """Per pair of neighbouring long fingers (a frozenset of names): how much their proximal
    capsules overlap at the MCPs (mm, >= 0), the model's MCPs being closer than the fingers
    are thick (cached per hand model)."""
    def make():
        r = body_model(hand.model).radii
        out = {}
        for a, b in zip(_LONG_FINGERS, _LONG_FINGERS[1:]):
            gap = float(np.linalg.norm(hand.base_transform(a)[:3, 3]
                                       - hand.base_transform(b)[:3, 3]))
            out[frozenset((a, b))] = max(0.0, r[a]["proximal"] + r[b]["proximal"] - gap)
        return out

    return _OVERLAPS.get(hand.model, (), make)


def palm_pair(a: str, b: str) -> bool:
    """A pair with the palm or a metacarpal (inside the palm): a finger–palm distance."""
    return any(n == "palm" or n.endswith("_metacarpal") for n in (a, b))


def self_limit(hand: Hand, a: str, b: str) -> float:
    """The smallest signed distance (mm) shapes ``a`` and ``b`` may have: two soft sides may
    press into each other by two pad depths (``SELF_TOL``), neighbouring fingers by that plus
    their proximal phalanges' overlap at the MCPs; a finger into the palm by the palm pad's
    depth (the limits of :func:`handsym.grasp.checks.check_grasp_body`)."""
    if palm_pair(a, b):
        return -PADS["palm"].depth
    pair = frozenset((a.split("_")[0], b.split("_")[0]))
    return -(SELF_TOL + base_overlaps(hand).get(pair, 0.0))


def self_clearance(hand: Hand, q, finger: str, others=None) -> float:
    """How far (mm) ``finger``'s shapes stay inside their limits (:func:`self_limit`) with the
    rest of the hand (the palm, the metacarpals and the fingers ``others``, default all), by
    :func:`handsym.collision.self_distances` (wrist frame): negative when a pair presses
    into each other more than its limit allows."""
    from handsym.collision import hand_collider, self_pairs

    def make():
        def other(name):
            f = name.split("_")[0]
            return (name == "palm" or name.endswith("_metacarpal")
                    or others is None or f in others) and f != finger

        pairs = [(a, b) for a, b in self_pairs()
                 if ((a.startswith(finger + "_") and other(b))
                     or (b.startswith(finger + "_") and other(a)))
                 and frozenset((a, b)) not in MCP_NEIGHBOURS]
        return pairs, [-self_limit(hand, a, b) for a, b in pairs]

    pairs, offsets = _PAIRS.get(hand.model, (finger, None if others is None else tuple(others)),
                                make)
    if not pairs:
        return np.inf
    c = hand_collider(hand, q, frame="wrist")
    return c.smallest(c, pairs, offsets)


#: mm: how far a finger may press into another (two soft sides)
SELF_TOL = 2.0 * PADS["distal"].depth


def support_height(obj, hand: Hand, q, T, finger: str | None = None,
                   skip: str | None = None) -> float:
    """The height (mm) of the body's lowest point above the object's support plane (object
    frame; +inf without a support): exact for capsules and the palm's hull against a plane,
    their end points' (vertices') heights less the radius. ``finger``: only its capsules;
    ``skip``: the whole body but that finger's capsules."""
    s = getattr(obj, "support", None)
    if s is None:
        return np.inf
    n = np.asarray(s.normal, dtype=float)
    off = float(n @ np.asarray(s.point, dtype=float))
    names, p0, p1, radii, _, verts = posed_arrays(hand, q, T)
    h = np.minimum(p0 @ n, p1 @ n) - off - radii
    if finger is not None:
        return float(min(h[k] for k, nm in enumerate(names) if nm.startswith(finger + "_")))
    if skip is not None:
        h = h[np.array([not nm.startswith(skip + "_") for nm in names])]
    return float(min(h.min(), (verts @ n).min() - off))
