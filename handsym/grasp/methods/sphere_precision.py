"""Sphere precision grasp (Figures 6.2-6.3): fingertips on the sphere's equator at the
thesis's placement, else the fingers curled onto the sphere with the thumb across from them."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from handsym.frames import mirror_points
from handsym.grasp.methods.base import GraspMethod
from handsym.grasp.methods.spread import spread
from handsym.grasp.synthesis.body import tip_offset
from handsym.grasp.synthesis.fingers import solve_tips, tip_grasp
from handsym.grasp.synthesis.geometry import palm_normal, pose, rotation
from handsym.grasp.synthesis.reach import maybe_reachable, opposition_hint, reach_depth
from handsym.grasp.synthesis.types import GraspError, HandGrasp
from handsym.hand import Hand

__all__ = ["THESIS_BALL_INDEX", "sphere_precision", "METHOD"]

#: The thesis's index target for the ρ = 27.5 mm ball (Section 6.2, HL = 200 mm; z sign per
#: SPEC §10 misprint 4), scaled by HL / 200 for other hands.
THESIS_BALL_INDEX = np.array([-11.22, 152.341, -77.4])


def sphere_precision(hand: Hand, obj, spec, part, fingers, side="right") -> HandGrasp:
    """Figures 6.2-6.3: thumb and fingers on the sphere's equator, parallel to the palm.

    The index sits at angle α from the wrist's +y axis (positive toward the ulna), the thumb
    opposite it, the other fingers spread evenly up to α + β; fingers not in the grasp keep
    the neutral posture. The thesis's placement comes first: the index target of Section 6.2
    (scaled by HL / 200) with the file's α, β. If that fails, the fingers are curled onto the
    sphere wherever their pads meet it and the thumb goes across from them (the ``spread``
    search: pads that oppose are what the grasp needs, not the equator); if that fails too,
    the nearest equator placement (centre of the sphere in the wrist frame, then α) where every
    finger reaches and nothing penetrates is used. The notes say which.
    """
    rho = float(part.shape.radius)
    a0 = math.radians(spec.options.get("alpha_deg", 0.0))
    b = math.radians(spec.options.get("beta_deg", 60.0))
    others = [f for f in fingers if f != "thumb"]
    if not others or others[0] != "index":
        raise GraspError("a sphere precision grasp needs the index among its fingers")
    def mirror(p):  # a left hand's placements are the right hand's mirrored in x
        return mirror_points(p) if hand.side == "left" else p

    def u(ang, lat=0.0):  # lat: above the equator, toward the palm (wrist +z)
        return mirror(np.array([math.cos(lat) * math.sin(ang), math.cos(lat) * math.cos(ang),
                                math.sin(lat)]))

    def targets_for(c, a, lat=0.0):
        angles = [a] if len(others) == 1 else list(np.linspace(a, a + b, len(others)))
        t = {f: c + rho * u(ang, lat) for f, ang in zip(others, angles)}
        if "thumb" in fingers:
            t["thumb"] = c + rho * u(a + math.pi, lat)
        return t

    c0 = mirror(THESIS_BALL_INDEX * hand.hl / 200.0) - rho * u(a0)
    N = part.shape.normal(*spec.at)
    R = rotation(-palm_normal(N), spec.fingers_along)  # the palm (-z) along N_H
    grid = np.stack(np.meshgrid(np.arange(-90.0, 61.0, 5.0), np.arange(0.0, 181.0, 5.0),
                                np.arange(-95.0, -24.0, 5.0), indexing="ij"), -1).reshape(-1, 3)
    grid = mirror(grid)
    cands = [(0.0, 0.0, -np.inf, 0.0, c0, a0)]
    # contacts above the equator (toward the palm) span less: for a hand too small for the
    # equator; up to 30°, the thumb's normal then 120° from the fingers' (opposition >= 60°)
    for lat in np.radians([0.0, 15.0, 30.0]):
        for da in np.radians([0, 15, -15, 30, -30, 45, -45, 60, -60, 75, -75, 90, -90]):
            a = a0 + da
            ok = np.ones(len(grid), bool)
            depth = np.full(len(grid), np.inf)
            for f, p in targets_for(np.zeros(3), a, lat).items():
                # where the fingertip goes: its pad's offset outside the surface
                tip = p * (1.0 + tip_offset(hand, f) / rho)
                ok &= maybe_reachable(hand, f, grid + tip)
                depth = np.minimum(depth, reach_depth(hand, f, grid + tip))
            for c, dep in zip(grid[ok], depth[ok]):
                cands.append((float(lat), abs(float(da)), -float(dep),
                              float(np.linalg.norm(c - c0)), c, a))
    # the thesis's placement, then per latitude and α the centres deepest inside every
    # finger's workspace (near its boundary the fingers stop short), nearest the thesis's
    cands.sort(key=lambda x: (round(x[0], 6), round(x[1], 6), x[2], x[3]))
    per_lat = {}
    cands = [c for c in cands if per_lat.setdefault(c[0], []).append(c) or
             len(per_lat[c[0]]) <= 14]  # the best 14 per latitude
    last, tried, seen = "no placement where every finger may reach", 0, None
    for lat, _, _, _, c, a in cands:
        tried += 1
        if tried > 40:
            break
        if tried == 2:
            # The thesis's placement failed. What a precision grasp of a ball needs is pad
            # contacts that oppose, not contacts on the equator: with a body the index's
            # middle phalanx enters the ball when its pad is on the equator from above, and
            # where it reaches the ring curls across the free middle finger. So next the
            # fingers are curled until their pads meet the ball, wherever that is, the thumb
            # across from them (the spread method's search), before the other equator
            # placements (docs/grasping.md).
            try:
                hg = spread(hand, obj, spec, part, fingers, side)
                return replace(hg, notes=(
                    f"sphere precision grasp: ρ = {rho:g} mm, not the thesis's placement "
                    f"(Section 6.2, the contacts on the equator: {last}); the fingers "
                    "curled onto the ball where their pads meet it, the thumb across from "
                    "them",) + hg.notes)
            except GraspError as exc:
                last = str(exc)
                seen = exc.grasp or seen
        T = pose(R, part.shape.centroid - R @ c)
        targets = {f: R @ p + T[:3, 3] for f, p in targets_for(c, a, lat).items()}
        q, left = solve_tips(hand, T, targets, obj)
        if left:
            last = "fingers cannot reach the equator: " + ", ".join(
                f"{f} {d:.1f} mm short" for f, d in left.items())
            continue
        try:
            hg = tip_grasp(hand, obj, q, T, targets, side)
        except GraspError as exc:
            last = str(exc)
            seen = exc.grasp or seen
            continue
        moved = float(np.linalg.norm(c - c0))
        where = ("the thesis's placement (Section 6.2)" if moved == 0 and a == a0 and not lat else
                 f"not the thesis's placement (Section 6.2), where not every fingertip reaches "
                 f"with this model: the sphere's centre moved {moved:.1f} mm")
        notes = (f"sphere precision grasp: ρ = {rho:g} mm, α = {math.degrees(a):g}° (file: "
                 f"{math.degrees(a0):g}°), β = {math.degrees(b):g}°; contacts "
                 + (f"{math.degrees(lat):.0f}° above the equator (toward the palm), "
                    if lat else "on the equator, ")
                 + f"the centre {abs(c[2]):.1f} mm below the palm plane; {where}",)
        return HandGrasp(side, T, q, hg.contacts, notes)
    hint = opposition_hint(hand, fingers)
    raise GraspError(f"no placement of the sphere gives the precision grasp ({last})" + hint,
                     "opposition" if hint else "reach", seen)


METHOD = GraspMethod("sphere_precision", sphere_precision, shapes=("sphere",), opposition=True)
