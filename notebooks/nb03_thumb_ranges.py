"""The thumb's CMC ab/ad section of notebook 03: which reading of Table 4.1 reaches which
target (a limit-aware search over four readings of q1's and q3's ranges), and Figures 4.1-4.2 as
printed beside the chosen reading.

``make_03_workspace.py`` calls :func:`add_cells` where the section stands in the notebook; the
cells use the notebook's earlier names (``hand``, ``ws``, ``rng``, ``ball_thumb_target``...).
"""

from __future__ import annotations

from nbbuild import code, figure, md


def add_cells() -> None:
    """Append the section's cells, in order, to the notebook being built."""
    md(r"""
## The thumb's CMC ab/ad: which reading of Table 4.1 reaches which target

Table 4.1 prints the range of q1 (CMC ab/ad) as 0..60° and of q3 (MCP ab/ad) as 0..60° (Section
4.4 announces it as "Table 4.5": docs/misprints.md, item 13). With the
D-H sign of Figure 3.6 a positive q1 turns the thumb about its base's dorsal z axis *away* from
the fingers. The thesis leaves the sign convention open (SPEC §5); handsym reads q1 as
−60..0° (preset `thesis`) and keeps the printed range as the preset `thesis_as_printed`. The
four candidate readings, judged by the targets the thesis needs the thumb to reach:

* each fingertip (opposition: the thumb against a finger, Kapandji), with both fingers free;
* **the ball's thumb target** of Figures 6.2–6.3: the index on Section 6.2's target (scaled to
  HL = 190 mm), the ball (ρ = 27.5 mm) beside it, the thumb opposite the index on the equator
  (α = 0), the point the planner asks the thumb to reach.

Random sampling misses the postures that matter: the closest approaches lie on joint limits.
The search below is limit-aware: projected Levenberg-Marquardt (a joint held at a bound when the
gradient pushes it out) from all 32 corners of the thumb's joint box and its centre, the best
two polished by SciPy's bounded trust-region least squares (`least_squares(method="trf")`).
""")

    code(r"""
from dataclasses import replace

from scipy.optimize import least_squares, minimize

READINGS = {  # (q1 range, q3 range), degrees
    "as printed (q1 0..60)": ((0, 60), (0, 60)),
    "chosen: q1 -60..0": ((-60, 0), (0, 60)),
    "q3 reversed: -60..0": ((0, 60), (-60, 0)),
    "both reversed": ((-60, 0), (-60, 0)),
}
TH = list(hand.finger_joints("thumb"))


def with_thumb_ranges(q1, q3):
    lim = np.array(hand.joint_limits)
    lim[0], lim[2] = np.radians(q1), np.radians(q3)
    return Hand.from_model(replace(hand.model, joint_limits=lim))


def closest(h, finger=None, point=None):
    # min |thumb tip - (finger's tip or point)| over the joint box of the thumb (and finger)
    J = TH + ([] if finger is None else list(h.finger_joints(finger)))
    lo, hi = h.joint_limits[J, 0], h.joint_limits[J, 1]
    corners = list(itertools.product(*zip(lo[:5], hi[:5]))) + [(lo[:5] + hi[:5]) / 2]
    Z = np.hstack([np.array(corners), np.tile((lo[5:] + hi[5:]) / 2, (len(corners), 1))])

    def full(Z):
        Q = np.tile(h.neutral_posture, (len(Z), 1))
        Q[:, J] = Z
        return Q

    def res(Z):
        Q = full(Z)
        return h.fingertip("thumb", Q) - (point if finger is None else h.fingertip(finger, Q))

    def jac(Z):
        Q = full(Z)
        Jt = h.jacobian("thumb", Q)
        return Jt if finger is None else np.concatenate([Jt, -h.jacobian(finger, Q)], axis=2)

    lam = np.full(len(Z), 1e-2)
    for _ in range(60):
        r, Jm = res(Z), jac(Z)
        g = np.einsum("mxk,mx->mk", Jm, r)
        held = ((Z <= lo + 1e-12) & (g > 0)) | ((Z >= hi - 1e-12) & (g < 0))
        Jf = np.where(held[:, None, :], 0.0, Jm)
        H = np.einsum("mxk,mxl->mkl", Jf, Jf)
        H = H + (lam[:, None] * (1 + np.einsum("mkk->mk", H)) + held)[:, :, None] * np.eye(len(J))
        Zn = np.clip(Z - np.linalg.solve(H, np.where(held, 0, g)[..., None])[..., 0], lo, hi)
        better = (res(Zn) ** 2).sum(1) < (r ** 2).sum(1)
        Z = np.where(better[:, None], Zn, Z)
        lam = np.clip(np.where(better, lam * 0.3, lam * 10), 1e-12, 1e8)
    polished = [least_squares(lambda z: res(z[None])[0], Z[k], jac=lambda z: jac(z[None])[0],
                              bounds=(lo, hi), method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14)
                for k in np.argsort(np.linalg.norm(res(Z), axis=1))[:2]]
    best = min(polished, key=lambda s: np.linalg.norm(s.fun))
    return float(np.linalg.norm(best.fun)), best.x


def most_ulnar(h):
    # the largest x (toward the ulna, wrist frame) the thumb's tip reaches
    lo, hi = h.joint_limits[TH, 0], h.joint_limits[TH, 1]

    def f(z):
        q = h.neutral_posture.copy()
        q[TH] = z
        return -h.fingertip("thumb", q)[0], -h.jacobian("thumb", q)[0]

    return -min(minimize(f, np.array(c), jac=True, bounds=list(zip(lo, hi)),
                         method="L-BFGS-B").fun for c in itertools.product(*zip(lo, hi)))


rho = 27.5
index_target = np.array([-11.22, 152.341, -77.4]) * hand.hl / 200   # Section 6.2, scaled
ball_thumb_target = index_target - 2 * rho * np.array([0.0, 1.0, 0.0])  # opposite, alpha = 0
OTHERS = ("index", "middle", "ring", "small")
print(f"{'reading':<24}" + "".join(f"{f:>8}" for f in OTHERS) + f"{'ball thumb':>12}{'max x':>8}")
thumb_table = {}
for name, (q1, q3) in READINGS.items():
    h = with_thumb_ranges(q1, q3)
    d = [closest(h, f)[0] for f in OTHERS]
    d_ball, q_ball = closest(h, point=ball_thumb_target)
    thumb_table[name] = (*d, d_ball, most_ulnar(h))
    print(f"{name:<24}" + "".join(f"{v:8.2f}" for v in thumb_table[name][:5])
          + f"{thumb_table[name][5]:8.1f}")
print("(mm; fingertip columns: smallest thumb-tip to fingertip distance; 'max x': the most "
      "ulnar point of the thumb's tip)")
small_mcp_x = hand.joint_positions(hand.neutral_posture)["small"][1, 0]
print(f"for scale: x of the index MCP {hand.base_transform('index')[0, 3]:.1f} mm, "
      f"of the small finger's MCP {small_mcp_x:.1f} mm")

printed, chosen = thumb_table["as printed (q1 0..60)"], thumb_table["chosen: q1 -60..0"]
q3rev, both = thumb_table["q3 reversed: -60..0"], thumb_table["both reversed"]
assert np.allclose(printed[:4], [22.17, 23.89, 33.79, 36.85], atol=0.01)  # never opposes
assert printed[4] > 40                                   # the ball's thumb target: 43 mm away
assert max(chosen[:5]) < 1e-6                            # every target, exactly
assert max(q3rev[:4]) < 1e-6 and 1.8 < q3rev[4] < 2.0    # fingertips yes, the ball's target no
assert max(both[:5]) < 1e-6 and both[5] > small_mcp_x + 20  # everything, and across the palm
""")

    md(r"""
What a limit-aware search finds (HL = 190 mm):

* **As printed** (q1 0..60°): the thumb's tip comes no nearer than **22.2 mm** to the index's
  tip (23.9, 33.8, 36.9 mm to the middle, ring and small) and stays **43 mm** from the ball's
  thumb target: no opposition, no ball grasp. (docs/model.md used to say 44 mm from random
  sampling; the closest postures sit on joint limits, which sampling never hits.)
* **Chosen, q1 −60..0°**: every fingertip and the ball's thumb target are reached **exactly**.
* **q3 reversed instead** (q1 as printed, q3 −60..0°): every fingertip is reached exactly too
  (the MCP ab/ad then swings the distal thumb across), but the ball's thumb target is missed by
  **1.9 mm**: the ball grasp of Figures 6.2–6.3 cannot be made.
* **Both reversed**: every target is reached, but the thumb's tip also reaches x = +68.6 mm,
  past the small finger's MCP (x ≈ 37 mm): it sweeps across the whole palm, which no thumb does.

So the reading that reaches every target the thesis uses, without a thumb that crosses the
palm, is q1 −60..0° with q3 as printed. The sign is the convention the thesis leaves open.

### Figures 4.1–4.2 as printed, beside the chosen reading

The singular sets do not depend on q1: it is the first joint, a rotation of the whole chain
about the base's z axis, so it changes no rank of Φq (checked below). The as-printed sets are
therefore the derived ones with q1's limits moved from −60/0° to 0/60°, and the as-printed
workspace is the chosen one turned by +60° about the CMC ab/ad axis. The derived sets
(`generated/workspace_sets.json`) hold the limit values of the shipped limits, so the
as-printed hand's `Workspace` refuses to hand them out (only its `reachable()` works); the
as-printed surfaces are drawn from the derived postures with q1 shifted by +60°.
""")

    figure(r"""
from handsym.plotting import TYPE_COLOURS, skeleton_points

hand_printed = Hand(preset="thesis_as_printed")
shift = np.zeros(25)
shift[0] = math.radians(60.0)
Qr = hand.random_postures(300, rng)


def sv(Q):
    return np.linalg.svd(hand.jacobian("thumb", Q), compute_uv=False)


assert np.allclose(sv(Qr), sv(Qr + shift), atol=1e-9)   # q1 changes no singular value of Φq


def thumb_meshes(h, shift_q1, n=10):
    out = {}
    for s in ws.singular_sets:
        Qs = ws.postures(s.index, n).reshape(-1, 5)
        ok = np.isfinite(Qs).all(1)
        Q = np.tile(h.neutral_posture, (len(Qs), 1))
        Q[:, :5] = np.where(ok[:, None], Qs, 0.0)
        Q[:, 0] += shift_q1
        assert not ok.any() or h.check_limits(Q[ok], tol=1e-9).ok
        P = h.fingertip("thumb", Q)
        P[~ok] = np.nan
        out[s.index] = (s.type, P.reshape(n, n, 3))
    return out


fig = plt.figure(figsize=(12, 10))
for row_k, (h, dq, label) in enumerate(((hand, 0.0, "chosen reading, q1 -60..0"),
                                        (hand_printed, math.radians(60), "as printed, q1 0..60"))):
    meshes = thumb_meshes(h, dq)
    for k, view in enumerate(((20, -60), (75, -90))):
        ax = fig.add_subplot(2, 2, 2 * row_k + k + 1, projection="3d")
        for t, P in meshes.values():
            if np.isfinite(P).sum() >= 3:
                ax.plot_surface(P[..., 0], P[..., 1], P[..., 2], color=TYPE_COLOURS[t],
                                alpha=0.35, linewidth=0, rstride=1, cstride=1)
        for f, pts in skeleton_points(h, h.neutral_posture).items():
            ax.plot(*pts[1:].T, "-o", color="k" if f == "thumb" else "0.5", lw=2, ms=3)
        ax.plot(*ball_thumb_target, "m*", ms=14)
        ax.view_init(*view)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"thumb, {label}")
        ax.set_xlabel("x (mm)"), ax.set_ylabel("y (mm)"), ax.set_zlabel("z (mm)")
fig.suptitle("Figures 4.1-4.2: thumb workspace, chosen reading (top) and as printed (bottom); "
             "magenta star: the ball's thumb target")
fig.tight_layout()
""")
