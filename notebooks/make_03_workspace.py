"""Write notebooks/03_workspace.ipynb, executed: workspace analysis (thesis Chapter 4).

Run: ``python notebooks/make_03_workspace.py``
"""

from __future__ import annotations

import nb03_thumb_ranges as thumb_ranges
from nbbuild import code, figure, md, write

md(r"""
# 03 — Workspace analysis (thesis Chapter 4)

The thesis finds each finger's reach envelope by row-rank deficiency of the Jacobian of the
fingertip position Φ(q) (eqs. 4.1–4.12, after Abdel-Malek et al.): singular sets of three types,
each substituted into Φ gives a surface in two free joint angles. The original did the symbolic
part in Mathematica; handsym derives it with SymPy (`derive/steps/workspace.py`) and stores every
set in `generated/workspace_sets.json`, solved joints as generated CasADi functions.

Units: mm and rad; tables print degrees.
""")

code(r"""
%matplotlib inline
import itertools
import math

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Math, display

from derive import symbolic as sy
from handsym import workspace as W
from handsym.hand import Hand

plt.rcParams["figure.dpi"] = 50  # small stored figures (each notebook stays under 1 MB)

hand = Hand()  # HL 190, HB 90 (Section 5.5)
""")

md(r"""
## Eq. 4.1: the fingertip as a product of D-H transforms

For the thumb, in its base frame, in the polynomial form `c_k = cos q_k`, `s_k = sin q_k`:
""")

code(r"""
fs = sy.finger_symbols("thumb")
Phi = sy.fingertip_local("thumb")
Phi_trig = sp.Matrix([sy.to_trig(sp.factor_terms(e), fs) for e in Phi])
Phi_trig
""")

md(r"""
## Eqs. 4.2–4.5: the augmented formulation

With the ranges of motion written as $q_i = a_i + b_i \sin\lambda_i$ ($a_i$ the mid-range,
$b_i$ the half-range), the constraint $H = [\Phi(q) - x_p;\ q - a - b\sin\lambda] = 0$ has the
$(3+n)\times 2n$ Jacobian $H_q = \begin{bmatrix}\Phi_q & 0\\ I & q_\lambda\end{bmatrix}$ with
$q_\lambda = \operatorname{diag}(-b_i\cos\lambda_i)$ (eq. 4.5; the sign follows the printed eq.).
We build it symbolically for the thumb and show that its rank is $n + \operatorname{rank}
\Phi_{q,F}$ where $F$ are the joints *not* at a limit ($\cos\lambda_i \ne 0$): the three types.
""")

code(r"""
n = 5
lam = sp.symbols("lambda1:6", real=True)
b = sp.symbols("b1:6", positive=True)
Jq = sy.position_jacobian("thumb", "local")
Hq = sp.BlockMatrix([[Jq, sp.zeros(3, n)],
                     [sp.eye(n), sp.diag(*[-b[i] * sp.cos(lam[i]) for i in range(n)])]]).as_explicit()
print("H_q is", Hq.shape)

rng = np.random.default_rng(0)
lim = hand.joint_limits[:5]
p = hand.parameters("thumb")
num = {fs.lengths[s]: v for s, v in zip(fs.chain.segments, p[:3])}
num.update({bi: (hi - lo) / 2 for bi, (lo, hi) in zip(b, lim)})

def rank_of(q, at_limit):
    sub = dict(num)
    for k in range(n):
        sub[fs.c[k]] = math.cos(q[k])
        sub[fs.s[k]] = math.sin(q[k])
        sub[lam[k]] = math.pi / 2 if k in at_limit else 0.3
    M = np.array(Hq.xreplace(sub).evalf(), dtype=float)
    return np.linalg.matrix_rank(M, tol=1e-8)

q = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random(n)
rows = []
for at in [(), (3,), (2, 3), (1, 2, 3)]:
    cols = [k for k in range(n) if k not in at]
    rJ = np.linalg.matrix_rank(hand.jacobian("thumb", q)[:, cols], tol=1e-8)
    rows.append((len(at), rank_of(q, set(at)), n + rJ))
    print(f"{len(at)} joints at a limit: rank H_q = {rows[-1][1]},  n + rank Phi_q,F = {rows[-1][2]}")
assert all(r1 == r2 for _, r1, r2 in rows)
assert rows[-1][1] < 3 + n  # n - 2 joints at limits: always deficient (Type III)
""")

md(r"""
So $H_q$ is row-rank deficient ($< 3 + n$) exactly when the columns of $\Phi_q$ of the joints
that are not at a limit have rank $< 3$:

* **Type I** (no joint at a limit, eq. 4.8): $\operatorname{rank}\Phi_q < 3$ — all 10 minors vanish;
* **Type II** (1 ≤ k ≤ n − 3 at limits, eq. 4.10): the reduced $\Phi_q$ is rank-deficient;
* **Type III** (n − 2 at limits, eq. 4.11): two columns left — always deficient.

## The ten minors of the thumb, factored

Each minor is independent of the joints up to its first column; handsym reduces it modulo
$c^2 + s^2 = 1$ and factors it (`derive/steps/workspace.py`):
""")

code(r"""
for m in W.minors("thumb"):
    display(Math(r"\det J_{(" + ",".join(m["columns"]) + r")} = " + m["latex"]))
""")

md(r"""
SPEC §7 reported two of them from a first factoring; we check both numerically (the Jacobian
comes from the forward kinematics only):
""")

code(r"""
l1, l2, l3 = p[:3]
Q = hand.random_postures(200, rng)[:, :5]
J = hand.jacobian("thumb", Q)
c4, s4, c5, s5 = np.cos(Q[:, 3]), np.sin(Q[:, 3]), np.cos(Q[:, 4]), np.sin(Q[:, 4])
d345 = np.linalg.det(J[:, :, [2, 3, 4]])
f345 = l2 * l3 * (l2 + l3 * c5) * s5 * c4
d234 = np.linalg.det(J[:, :, [1, 2, 3]])
f234 = -l1 * (l2 + l3 * c5) ** 2 * np.sin(2 * Q[:, 3]) / 2
print("max |det(q3,q4,q5)| - |SPEC|:", np.abs(np.abs(d345) - np.abs(f345)).max())
print("max |det(q2,q3,q4)| - |SPEC|:", np.abs(np.abs(d234) - np.abs(f234)).max())
assert np.allclose(np.abs(d345), np.abs(f345), atol=1e-6) and np.allclose(np.abs(d234), np.abs(f234), atol=1e-6)
""")

md(r"""
## The singular sets

Type I of the thumb: within the limits, $\det J_{(3,4,5)} = 0$ forces $q_5 = 0$
($\ell_{I-2} + \ell_{I-3}\cos q_5 > 0$, $\cos q_4 \ne 0$), then $\det J_{(2,3,4)}$ forces
$q_4 = 0$, and then the remaining minors force $q_3 = 0$:
""")

code(r"""
ws = hand.workspace("thumb")
t1 = [s for s in ws.singular_sets if s.type == 1]
for s in t1:
    print(s, s.notes)
assert len(t1) == 1 and dict(t1[0].fixed) == {"thumb_mcp_abd": 0.0, "thumb_mcp_flex": 0.0, "thumb_ip_flex": 0.0}
""")

md(r"""
The thesis's set {q3 = q4 = q5 = 0} is confirmed, with one remark: **q3 = 0 is q3's lower limit**
(Table 4.1: 0..60°), so by the thesis's own definition (no joint at a limit) it is on the border
between Types I and II. The thesis also says this set gives "a surface parameterized into three
generalized coordinates"; it has two free joints (q1, q2).

Counts of every finger's sets:
""")

code(r"""
table = []
for f in hand.fingers:
    c = hand.workspace(f).counts()
    table.append((f, c[1], c[2], c[3]))
    print(f"{f:7s} Type I {c[1]:3d}  Type II {c[2]:3d}  Type III {c[3]:3d}")
n_of = {"thumb": 5, "index": 4, "middle": 4, "ring": 6, "small": 6}
assert all(t3 == math.comb(n_of[f], 2) * 2 ** (n_of[f] - 2) for f, _, _, t3 in table)
assert dict((f, t3) for f, _, _, t3 in table)["thumb"] == 80
""")

md(r"""
### The 80 Type III surfaces of the thumb
""")

code(r"""
t3 = [s for s in ws.singular_sets if s.type == 3]
for s in t3:
    fx = ", ".join(f"{j.split('_', 1)[1]}={math.degrees(v):g}" for j, v in s.fixed.items())
    print(f"#{s.index:3d} free {s.free[0].split('_', 1)[1]:>8s},{s.free[1].split('_', 1)[1]:>8s}   {fx}")
assert len(t3) == 80
""")

md(r"""
A Type II set with a **solved** joint (SPEC §7): with q4, q5 at limits the (q1, q2, q3) minor
factors (modulo $c^2+s^2=1$) into $\ell_{I-1}\,F_1(q_3)\,F_2(q_2, q_3)$; $F_2 = 0$ makes q2 a function
of q3 (two roots), a generated CasADi function evaluates it:
""")

code(r"""
sol = [s for s in ws.singular_sets if s.solved == "thumb_cmc_flex"
       and set(s.limits) == {"thumb_mcp_flex", "thumb_ip_flex"}]
for s in sol:
    Qs = ws.postures(s.index, 9).reshape(-1, 5)
    Qs = Qs[np.isfinite(Qs).all(1)]
    print(s, "-", len(Qs), "of 81 grid points have a root within the range of q2")
assert not any(np.isfinite(ws.postures(s.index, 9)).all(-1).any() for s in sol)
""")

md(r"""
So the $F_2 = 0$ branch gives $\tan q_2 = (\ell_{I-1} + \dots)/(\sin q_4 (\ell_{I-2} + \ell_{I-3}\cos q_5))$,
i.e. $q_2 \approx -84°$ or $63°$: **outside q2's range (−25..35°) for every limit combination** of
q4 and q5 — the surface SPEC §7 describes does not exist within the limits of Table 4.1.

The $F_1 = 0$ branch fixes q3 to a constant. Over the integers $F_1$ is hidden inside the
irreducible 17-term minor; the derivation finds it as the common root of the coefficients $A, B, C$
of the minor written as $A\cos q_2 + B\sin q_2 + C$ (where every q2 solves it):
""")

code(r"""
f1 = [s for s in ws.singular_sets if set(s.limits) == {"thumb_mcp_flex", "thumb_ip_flex"}
      and "thumb_mcp_abd" in s.fixed and s.fixed_kind["thumb_mcp_abd"] == "root"]
for s in f1:
    print(s)
l1, l2, l3 = p[:3]
for s in f1:
    q4, q5, q3 = s.fixed["thumb_mcp_flex"], s.fixed["thumb_ip_flex"], s.fixed["thumb_mcp_abd"]
    F1 = l2 * math.sin(q3) * math.cos(q4) + l3 * math.sin(q3) * math.cos(q4) * math.cos(q5) + l3 * math.sin(q5) * math.cos(q3)
    assert abs(F1) < 1e-9, F1
    Qs = ws.postures(s.index, 7).reshape(-1, 5)
    sv = np.linalg.svd(hand.jacobian("thumb", Qs)[:, :, :3], compute_uv=False)
    print("  F1 =", F1, " max sigma_3/sigma_1 of the (q1, q2, q3) columns:", (sv[:, 2] / sv[:, 0]).max())
    assert (sv[:, 2] / sv[:, 0]).max() < 1e-9
assert len(f1) == 2
""")

md(r"""
## Figures 4.1–4.6

Thumb, index and ring; two views each; colour by type (red I, orange II, blue III); the hand in
its neutral posture drawn in grey (the finger itself in black).
""")

figure(r"""
def draw(finger, which="all", n=10):
    fig = plt.figure(figsize=(12, 5.5))
    w = hand.workspace(finger)
    for k, view in enumerate(((20, -60), (75, -90))):
        w.plot(fig.add_subplot(1, 2, k + 1, projection="3d"), which=which, n=n, view=view)
    fig.suptitle(f"{finger}: {len(w.singular_sets)} singular surfaces ({which})")
    fig.tight_layout()
    return fig

draw("thumb");  # Figures 4.1, 4.2
""")

figure(r"""
draw("index");  # Figures 4.3, 4.4
""")

figure(r"""
draw("ring", n=7);  # Figures 4.5, 4.6
""")

md(r"""
The envelope only (`which="boundary"`), for the index:
""")

figure(r"""
draw("index", which="boundary", n=16);
""")

thumb_ranges.add_cells()  # the thumb's CMC ab/ad readings: nb03_thumb_ranges.py

md(r"""
## Reachability

`hand.reachable(finger, point)` → (bool, distance in mm): 0 inside, else the distance to the
closest reachable point (joint-limited least-distance solve, refined by the IK core).
""")

code(r"""
tip = hand.fingertip("index", hand.neutral_posture)
print(hand.reachable("index", tip))
print(hand.reachable("index", tip + [0, 0, 80.0]))
ok, d = hand.reachable("index", tip + [0, 0, 80.0])
assert hand.reachable("index", tip)[0] and not ok and d > 10
""")

md(r"""
## Closing note

* **What the envelopes look like.** The index (and middle) envelope is a thick curved shell: the
  outer sphere-like cap is the straight finger (PIP at 0°, DIP at 0° — a Type II set with the
  DIP solved to 0) swept by MCP flexion and ab/adduction; the inner wall is the fully flexed
  finger; the two flat sides are the ab/adduction limits (−13°, 42°), where the planar
  flexion chain is singular everywhere (a 3-dimensional set in joint space whose image is a planar
  region). The ring's shell is thinner sideways (ab/ad −14..20°) and is displaced by the small CMC
  motion (0..10°). The thumb's envelope is a thick C-shaped shell (seen from the back of the
  hand) around its CMC joint, opening toward the palm and spanning about −90..+60 mm in z; its
  outer cap is the Type I set (the straight thumb, q3 = q4 = q5 = 0) swept by the two CMC joints,
  its inner wall the flexed thumb, its ends the CMC limits.
* **Surprises.** (1) The thumb's Type I set lies on q3's lower limit. (2) Index/middle have a
  Type I set the thesis does not mention: the fingertip on the MCP ab/ad axis (the fingertip
  does not move when the abduction turns), whose image is a curve — kept and marked. (3) The
  factorisation must be taken modulo $c^2 + s^2 = 1$: over the integers the (q1, q2, q3) minor of
  the thumb is irreducible, yet it is $\ell_{I-1} F_1 F_2$ on the circle (SPEC §7); handsym splits
  off hidden factors $\sin q_k$, $\cos q_k$ and finds hidden one-joint factors such as $F_1$ as
  common roots of the solved relation's coefficients. (4) SPEC §7's $q_2 = g(q_3)$ surface lies
  outside q2's range for every limit combination; its $F_1$ sets (q3 = 6.79° and 11.56°) are real.
  (5) Some branches are not solved in closed form (a factor not linear in any one joint's
  cos/sin, or two joints to solve at once); they are listed per finger in
  `generated/workspace_sets.json` (`not_closed_form`) and in docs/workspace.md.
""")


def main() -> None:
    write("03_workspace.ipynb")


if __name__ == "__main__":
    main()
