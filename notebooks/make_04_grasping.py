"""Write notebooks/04_grasping.ipynb, executed: task-oriented grasping (thesis Chapters 5-6).

Run: ``python notebooks/make_04_grasping.py``
"""

from nbbuild import code, figure, md, write

md("""
# Task-oriented grasping (thesis Chapters 5 and 6)

The virtual human chooses how to grasp an object from the object's attributes and the task
(the flowchart of Figure 5.7): **object → task → decision (perceptrons) → stability → hands
and fingers → wrist pose x_w = A x_c → reachability → contact targets → all 25 joint angles**.
`handsym.grasp.plan` runs it; objects are TOML data shipped in `handsym/data/objects`.
Every cell asserts its key numbers, so this notebook is also a test.

Every plan is checked on the hand's body (capsules over the skeleton, a convex palm, soft pads;
`Plan.checks`: penetration, finger-finger, finger order, finger-palm, support, contacts on the
pads, joint limits, opposition). The thesis judged its grasps on the skeleton: the fingertip
point on the surface. The project requires the pads on the surface with no penetration,
crossing or opposition failure, and several of the thesis's placements don't pass for this
model (HL 190 mm, HB 90 mm): the planner refuses them with a reason
(`plan(..., strict=False)` returns them with `feasible=False` and `reason`; docs/grasping.md,
"What the body checks changed"). The decision steps (perceptrons, stability, hands, fingers)
don't depend on the geometry and are asserted as the thesis gives them; each refused example
is asserted to be refused for its stated reason, each grasp still made is drawn.
""")

code("""
%matplotlib inline
import dataclasses
import itertools

import matplotlib.pyplot as plt
import numpy as np

from handsym import Hand
from handsym.grasp import finger_number, hands_needed, load_library, plan
from handsym.grasp.checks import REASONS
from handsym.grasp.decision import fit
from handsym.grasp.plotting import plot_plan
from handsym.grasp.stability import classify_equilibrium, tipping_check
from handsym.grasp.synthesis import thumb_index_gap

plt.rcParams["figure.dpi"] = 42  # small stored figures (each notebook stays under 1 MB)
hand = Hand()            # HL = 190 mm, HB = 90 mm (Section 5.5)
library = load_library()
print(f"{'object':<12}{'tasks':<14}{'V (cm³)':>9}{'W = Vγ (N)':>11}   centre of mass (mm)")
for name, o in library.items():
    com = np.round(o.center_of_mass, 1)
    print(f"{name:<12}{', '.join(o.tasks):<14}{o.volume/1e3:9.1f}{o.weight:11.2f}   {com}")
assert {"mug", "joystick", "ball", "basketball", "key", "door_handle", "bottle"} <= set(library)
assert library["ball"].parts["ball"].shape.radius == 27.5


def verdict(p):
    # a refused plan's verdict: its reason, the verdict line, the failing checks
    assert not p.feasible and p.q is None
    print(f"{p.object}, {p.task}: {p.action} on the {p.part} ({', '.join(p.fingers)}), "
          f"{p.hands} hand(s) -> refused, reason '{p.reason}': {REASONS[p.reason]}")
    print("  " + next(s for s in p.explanation.splitlines() if s.startswith("verdict:")))
    bad = [c for c in p.checks if not c.ok]
    for c in bad:
        v = "n/a" if c.value is None else f"{c.value:.2f}"
        print(f"  FAILS {c.name}: {v} {c.unit} (limit {c.limit:g}) at {c.where}")
    if not bad:
        print("  failing checks in p.checks: none (no grasp came out of the search to measure; "
              "the numbers are in the verdict)")
""")

md("""
## The decision (Sections 5.7, 6.3)

Inputs are ±1 (drink = 1 / move = -1, hot = 1 / normal = -1, heavy = 1 / normal = -1), the
other attributes 0. The thesis's perceptron is `y = hardlim(Wᵀz + b)` with
`Wᵀ = [1, 0, …, 0]`, `b = 0`: handle for drinking. A mug has t = 3 grasp types (handle, top,
side), so t - 1 = 2 perceptrons run in parallel (Figure 6.4); the second keeps a hot mug that is
moved from being held by its side. The table covers every attribute combination.
""")

code("""
mug = library["mug"]
net = mug.decision
for p in net.perceptrons:
    print(f"perceptron '{p.grasp}': w = {list(p.weights)}, b = {p.bias}, g = {p.activation}")
print(f"default (no perceptron fires): {net.default}\\n")
print(f"{'task':<7}{'temperature':<13}{'weight':<8}{'z[:3]':<14}{'y1':>4}{'y2':>4}  grasp")
table = []
combos = itertools.product(("drink", "move"), ("hot", "normal"), ("heavy", "normal", "light"))
for task, temp, weight in combos:
    z = net.encode(task=task, temperature=temp, weight=weight)
    d = net.decide(z)
    ys = [int(p.output(z)) for p in net.perceptrons]
    table.append((task, temp, weight, d.grasp))
    z3 = str([int(v) for v in z[:3]])
    print(f"{task:<7}{temp:<13}{weight:<8}{z3:<14}{ys[0]:>4}{ys[1]:>4}  {d.grasp}")
assert net.perceptrons[0].weights == (1.0,) + (0.0,) * 9 and net.perceptrons[0].bias == 0.0
assert all(g == "handle" for t, _, _, g in table if t == "drink")
assert not any(g == "side" for t, h, _, g in table if t == "move" and h == "hot")
""")

md("""
### Learning the weights

The Widrow-Hoff (delta) rule, from zero weights, fits each perceptron to a labelled table of
(attributes → grasp type). On the mug's table it lands exactly on the hand-set weights.
""")

code("""
learned = fit(net.table(), net.grasp_types, net.encoding)
for a, b in zip(learned.perceptrons, net.perceptrons):
    print(a.grasp, np.round(a.weights, 12).tolist(), round(a.bias, 12))
    assert np.allclose(a.weights, b.weights, atol=1e-9) and abs(a.bias - b.bias) < 1e-9
""")

md("""
## The rules (Section 5.7)

Two hands if the dimension to grasp D exceeds the hand length HL; the number of fingers
besides the thumb for precision handling and pinch by the size ρ (the thesis prints the bands
as PL1..PL4, a misprint for PH: PL is pull); a power grasp uses five fingers, touch the index.
""")

code("""
for rho in (10, 27.5, 50, 80):
    print(f"rho = {rho:5} mm -> PH{finger_number(rho)}")
print("basketball D = 240 mm, HL = 190 mm ->", hands_needed(240, 190), "hands")
assert [finger_number(r) for r in (10, 27.5, 50, 80)] == [1, 2, 3, 4]
assert hands_needed(240, 190) == 2 and hands_needed(80, 190) == 1
""")

md("""
## The flowchart on the mug: Figures 6.5, 6.6, 6.7

Figure 6.5: drink, normal, light → the handle (PH3, thumb, index, middle, ring: ρ = 50 mm),
held as a person drinks: the index, middle and ring pass through the handle's opening and
curl round its bar, the thumb's fingertip on top of the handle (method `hook`).
Figure 6.6: move, normal, heavy → a power grasp of the side (PG).
Figure 6.7: move, hot, normal → the top with precision (PH4, ρ = 80 mm).

The decisions are the thesis's. With the body, all three grasps are made:
* 6.5 is made with fewer fingers through the handle than the thesis draws: the shipped
  handle's 44 × 22 mm opening fits one finger with a body at HB 90 (the fingers are 17-22 mm
  thick), so the index passes through and curls round the bar while the middle and ring curl
  outside it, under the handle (the thesis's skeleton fingers, lines, pass through it three
  abreast);
* 6.6 is made as the thesis draws it, as an oblique wrap: the hand turned 30° about the
  palm's normal (the mug's `oblique_deg`, Napier's oblique power grip) so that the thumb
  closes round the far side of the mug;
* 6.7 is made: the four fingers curled onto the top, the thumb's fingertip pulp on the rim
  across from them (its pad's centre cannot face the top; docs/grasping.md, `spread`).

6.6 holds the mug in MuJoCo (7 of 7 runs); 6.5's hook and 6.7's fingertips on the top do not
yet (the physics line of each explanation gives the drift; docs/holding.md says why the
ring-shaped handle turns: issue 13).
The verdicts are shown, not hidden.

Renders of 6.5 and 6.6: each segment is drawn as a capsule of its width; x marks a contact target on the
surface, o the point the finger reached.
""")

figure("""
figs = {}
for fig_no, task, attrs in (("6.5", "drink", dict(temperature="normal", weight="light")),
                            ("6.6", "move", dict(temperature="normal", weight="heavy")),
                            ("6.7", "move", dict(temperature="hot", weight="normal"))):
    p = plan(hand, mug, task, strict=False, **attrs)
    figs[fig_no] = p
    print(f"--- Figure {fig_no} ---")
    if not p.feasible:
        verdict(p)
        print()
        continue
    print(p.explanation, "\\n")
    title = f"Figure {fig_no}: mug, {task}, {attrs} -> {p.action} on the {p.part}"
    plot_plan(p, mug, hand, title=title)
    plt.show()
assert (figs["6.5"].part, figs["6.5"].action) == ("handle", "PH3")
assert figs["6.5"].fingers == ("thumb", "index", "middle", "ring")
assert figs["6.5"].feasible and all(c.ok for c in figs["6.5"].checks)
assert "index" in {c.finger for c in figs["6.5"].contacts}
assert (figs["6.6"].part, figs["6.6"].action) == ("side", "PG")
assert (figs["6.7"].part, figs["6.7"].action) == ("top", "PH4")
assert figs["6.7"].feasible and all(c.ok for c in figs["6.7"].checks)
assert "the thumb's fingertip pulp" in figs["6.7"].explanation
p = figs["6.6"]
assert p.feasible and p.reachable and p.q.shape == (25,)
assert p.checks and all(c.ok for c in p.checks)
assert max(c.distance for c in p.contacts) < 0.5
lim = hand.joint_limits
assert np.all(p.q >= lim[:, 0]) and np.all(p.q <= lim[:, 1])
""")

md("""
## The joystick: Figures 6.8 and 6.9

Two tasks, both power grasps of the stick: pulling it toward the operator (the palm on the
operator's side) and pushing it away (the palm on the far side). Its final position is its
initial one (it turns about a spherical joint at its base, Section 5.5).
""")

figure("""
joystick = library["joystick"]
for fig_no, task in (("6.8", "pull"), ("6.9", "push")):
    p = plan(hand, joystick, task)
    print(f"--- Figure {fig_no} ---")
    print(p.explanation, "\\n")
    title = f"Figure {fig_no}: joystick, {task} -> {p.action} on the {p.part}"
    plot_plan(p, joystick, hand, title=title)
    plt.show()
    assert p.action == "PG" and p.part == "stick"
    touching = {c.finger for c in p.contacts}
    assert {"index", "middle", "ring", "small"} <= touching
""")

md("""
## The ball: precision grasp of Figures 6.2 and 6.3

ρ = 27.5 mm, α = 0, β = 60°: the thumb, index and ring fingertips on the equator, the middle
(and small) finger neutral, at the thesis's own placement first: the index fingertip on Section
6.2's target [-11.22, 152.341, -77.4] mm (HL = 200 mm, z sign per SPEC §10 item 4), scaled by
HL/200. The thumb can oppose the index because the model reads Table 4.1's thumb CMC ab/ad range
as -60..0° (docs/model.md).

The thesis's placement is not made: it puts the skeleton's fingertip on the ball. With a body
the fingertip has to stay a pad radius (less 1 mm) outside it, and then the index cannot reach
the equator from there (2.4 mm short), and where it does, its middle phalanx enters the ball.
The thesis's own index angles (Tables 6.2, 6.3) already lay the distal segment's centre line
1.1-1.7 mm inside the ball. A precision grasp of a ball needs pads that oppose, not the
equator: the planner curls the index and ring until their pads meet the ball and puts the
thumb's fingertip pulp across from them (docs/grasping.md, `sphere_precision`). The decision
(PH2: ρ = 27.5 mm → two fingers and the thumb) is still the thesis's. The touch of the ball
(TO, the index) is made and passes every check too.
""")

figure("""
ball = library["ball"]
gap = thumb_index_gap(hand)
print(f"thumb to index, nearest over sampled postures: {gap:.1f} mm")
assert gap < 5
p = plan(hand, ball, "hold", strict=False)
print(p.explanation)
assert p.action == "PH2" and p.fingers == ("thumb", "index", "ring") and p.hands == 1
assert p.feasible and all(c.ok for c in p.checks)
assert "not the thesis's placement" in p.explanation
assert min(c.value for c in p.checks if c.name == "opposition") > 150
plot_plan(p, ball, hand, title="ball, hold: PH2, the index and ring curled onto it, the thumb "
          "across")
plt.show()
t = plan(hand, ball, "touch")
print()
print(t.explanation)
assert t.feasible and (t.action, t.fingers) == ("TO", ("index",))
assert t.checks and all(c.ok for c in t.checks)
plot_plan(t, ball, hand, title="ball, touch: TO with the index")
plt.show()
""")

md("""
## The key: the lateral pinch of Figure 5.6 (PI1)

"The virtual human is using the thumb and the index finger laterally" (Section 5.6): the bow
(2.5 mm thick) lies against the radial side of the curled index's middle phalanx and the
thumb's fingertip presses it from the other face. The thesis calls the action "PL1" there (a
misprint: PL is pull).

In the skeleton model the index's plane is the bow's face and the contact a point of the
middle phalanx. With a body the bow lies in no finger's plane: it is clamped between the
thumb's pulp and the radial side of the curled index's middle phalanx, the wrist placed for it
(a key in its lock needs no support). The planner samples the thumb's postures, takes the bow's
faces parallel to both capsules and keeps the pairs whose surfaces are the bow's thickness
apart, both contacts within 60° of their normals (the checks allow 75°), each where the two
digits' axes cross. The decision (PI1, thumb and index, on the bow) is the thesis's. Two point
contacts cannot resist a twist about the line through them (no force closure), but the soft
pads' patches carry a torsional friction in MuJoCo, and with the hand carrying its own weight
(the thumb's 71 g no longer sagging onto the 16 g key while the fingers close) the bow stays
within a millimetre in all seven runs at HL 165, 190 and 215 (docs/holding.md).
""")

code("""
key = library["key"]
p = plan(hand, key, "turn")
assert (p.action, p.part, p.fingers) == ("PI1", "bow", ("thumb", "index"))
assert p.feasible and p.checks and all(c.ok for c in p.checks)
for c in p.contacts:
    print(f"{c.finger} {c.segment}: {c.face} side, {c.face_deg:.0f}° off its normal")
assert [(c.finger, c.face) for c in p.contacts] == [("thumb", "palmar"), ("index", "radial")]
assert all(c.face_deg <= 60.5 for c in p.contacts)
physics = next(s for s in p.explanation.splitlines() if s.startswith("physics:"))
print(physics)
assert "physics: held in MuJoCo (7 of 7 runs held" in physics
""")

md("""
## The object's final position (eq. 5.10): is the task feasible in advance?

"Knowledge of final position permits us to know a priori if the virtual human can do the task"
(Section 5.5): x_f = B x_c. The key ends in its lock turned 90° about the blade; the mug is put
back on the table where it was (its final position is its initial one). The hand, holding the
object, turns with it: the planner splits that turn about the wrist's axes (forearm rotation,
wrist flexion, deviation) and compares each with its arc in the reference table the thesis's
Tables 2.3-2.5 quote (forearm pronation/supination 70/85°, wrist 70/75° and 20/35°); a final
position elsewhere would need the arm or the body (walking, advancing), which handsym does not
model, and the plan says so. The check needs only the wrist's orientation: here the key is judged
with the wrist's axes along the key's (the forearm's axis,
y, along the blade, as the file's `fingers_along` puts the fingers); the mug with the grasp of
Figure 6.6.
""")

code("""
from handsym.grasp.rules import final_position_check

chk = final_position_check(library["key"], np.eye(4))
print("key, turn:", chk.verdict)
assert chk.feasible and chk.travel < 1e-6
assert abs(chk.turn - 90) < 1e-6 and abs(chk.forearm) > 80  # mostly the forearm
p = figs["6.6"]  # the mug, move, heavy: put back where it was
print("mug, move:", next(s for s in p.explanation.splitlines() if "eq. 5.10" in s))
# the plan's world is the object's frame moved to its initial position (no turn)
chk = final_position_check(mug, p.hand_grasps[0].world_T_wrist)
assert chk.feasible and chk.travel < 1e-6 and chk.turn < 1e-6
far = dataclasses.replace(mug, final_position=np.array([0.0, 400.0, 0.0]))
chk = final_position_check(far, p.hand_grasps[0].world_T_wrist)
print("mug put down 400 mm further:", chk.verdict)
assert not chk.feasible and abs(chk.travel - 400) < 1e-6
""")

md("""
## Two hands: the basketball

D = 240 mm > HL = 190 mm, so the planner uses both hands (the left hand is the mirror image of
the right), each to put its five fingertips on the ball (PH4).

With the body the grasp is made: each hand's fingers curled onto the ball until their pads
touch, the palm 160 mm from its centre, each thumb's pad on the ball beside its fingers where it
reaches (`thumb_across_deg`; at HL 190 both stay clear); a two-handed grasp is checked for
opposition between the two hands rather than for each hand's thumb. The decision (two hands,
PH4) is the thesis's. It holds in MuJoCo in all seven runs at HL 165, 190 and 215.
""")

code("""
bb = library["basketball"]
p = plan(hand, bb, "hold", strict=False)
print(p.explanation)
assert p.hands == 2 and p.action == "PH4" and len(p.fingers) == 5
assert p.feasible and all(c.ok for c in p.checks)
assert "physics: held in MuJoCo (7 of 7 runs held" in p.explanation
big = Hand(hl=250.0)
print("with HL = 250 mm:", hands_needed(bb.parts["ball"].shape.size, big.hl), "hand")
assert hands_needed(bb.parts["ball"].shape.size, big.hl) == 1
""")

md("""
## Stability: the tall bottle (Section 5.5)

Tilting by s about the base edge (radius r) with the centre of mass at height h and a push F at
height H: V(s) = W (r sin s + h cos s) - F H sin s. The bottle stays up while dV/ds(0+) > 0;
the tilted equilibrium s* has d²V/ds² < 0 (unstable). A touch of 1 N on the cap would tip the
empty bottle over, so the planner touches its side low down instead.
""")

figure("""
bottle = library["bottle"]
W, r, h = bottle.weight, bottle.stability.base_radius, float(bottle.center_of_mass[2])
for H in (324.0, 150.0, 40.0):
    c = tipping_check(W, r, h, bottle.stability.push_force, H)
    print(f"push 1 N at {H:5.0f} mm: {c.verdict}")
c = tipping_check(W, r, h, 1.0, 40.0)
assert classify_equilibrium(c.potential, c.tipping_angle) == "unstable"
p = plan(hand, bottle, "touch")
print(p.explanation)
assert p.part == "body" and "refused" in p.explanation
assert p.feasible and p.checks and all(c.ok for c in p.checks)
plot_plan(p, bottle, hand, title="bottle, touch: the side low down (a touch on the cap would "
          "tip it)")
plt.show()
""")

md("""
## Grasps the body checks pass: the bottle moved, the door handle pulled

Moving the bottle is a power grasp of its body (PG); pulling the door's lever handle uses four
fingers (PL4, the largest pull Section 5.5 defines) hooked round the lever, the door a wall the
hand must not go through (the `support` check). Both pass every check.

The physics check (MuJoCo, `plan(..., verify=True)`, the default) is a separate verdict: it
holds the door handle's pull, the joystick's and the bottle's wrap (an oblique wrap, the hand
turned 30° about the palm's normal so that the thumb closes round the far side; square across
the palm, the thumb could only lie beside it and the squeeze pushed the bottle out of the
open side; each explanation's `physics:` line, docs/holding.md). This notebook records that
verdict and doesn't assert it.
""")

figure("""
for name, task in (("bottle", "move"), ("door_handle", "pull")):
    obj = library[name]
    p = plan(hand, obj, task)
    print(f"--- {name}, {task} ---")
    print(p.explanation, "\\n")
    assert p.feasible and p.checks and all(c.ok for c in p.checks)
    plot_plan(p, obj, hand, title=f"{name}, {task} -> {p.action} on the {p.part}")
    plt.show()
    if name == "bottle":
        assert (p.action, p.part) == ("PG", "body")
    else:
        assert (p.action, p.part) == ("PL4", "lever")
        assert p.fingers == ("index", "middle", "ring", "small")
""")

md("""
## Reachability (Section 5.7)

With the wrist kept where it is (`place_wrist=False`), an object out of reach gives a verdict
and the correction: how far and in which direction the wrist must move (the heavy mug's power
grasp of Figure 6.6, which the body checks pass, the mug 600 mm away).
""")

code("""
far_mug = dataclasses.replace(mug, initial_position=np.array([600.0, 200.0, 0.0]))
p = plan(hand, far_mug, "move", weight="heavy", place_wrist=False)
print(next(s for s in p.explanation.splitlines() if s.startswith("reachability:")))
print("wrist correction (mm):", np.round(p.wrist_correction, 1))
assert not p.reachable and p.q is None and np.linalg.norm(p.wrist_correction) > 500
""")

md("""
## Notes on the thesis

* Section 5.7 prints the precision-handling finger bands as PL1..PL4 (PL is pull); they are
  PH1..PH4. Section 5.6 likewise calls the key's pinch "PL1" (it is PI1).
* Section 6.4 uses ρ = 80 mm for the mug's side and top although a one-handed mug is about
  80 mm across: the number reads as the diameter, while the sphere rule of Section 5.7 uses the
  radius. The mug file sets ρ = 80 mm for its side and top to reproduce PH4.
* Chapter 5's "SVM" is a perceptron (SPEC §10, misprint 7); Section 5.7 uses satlins, Section
  6.3 hardlim: both give the same decisions here.
* The thesis's ball grasp needs an opposing thumb. With Table 4.1's thumb CMC ab/ad range read
  as printed (0..60°) and the D-H sign of Figure 3.6 the thumb cannot reach the fingers; the
  model reads it as -60..0° (docs/model.md, "Thumb CMC ab/ad sign").
* The thesis's index angles for the ball (Tables 6.2, 6.3) put the index's distal segment
  1.1-1.7 mm inside the ball: beyond the project's 0.5 mm penetration tolerance, not an error
  of the thesis (which checks no penetration).
* The thesis judges a grasp on the skeleton (the fingertip point on the surface, segments as
  lines). The project checks it on the body (pads on the surface, no penetration, crossing or
  opposition failure), so for this model the ball's hold is not on the equator (the fingers
  curled onto the ball, the thumb's fingertip pulp across from them), the mug's hot move puts
  the thumb's pulp on the rim, and the mug's drink passes one finger through the handle
  instead of three. The decisions stay the thesis's. docs/grasping.md, "What the body checks changed",
  tabulates what changed.
* Pull uses four fingers (PL4, the largest pull Section 5.5 defines: "one, two, three, or four
  fingers"); Section 5.7's "we always use five fingers, similar to pulling" (said of push, PS5)
  is read that way: a reading, listed in docs/grasping.md.
* Fragility has no decision rule: the thesis says only that it "can help decide what type of
  grasp is required", with no weights or example, so no shipped object's decision takes it as
  an input (an object file may, with its own weights).
""")



def main() -> None:
    write("04_grasping.ipynb")


if __name__ == "__main__":
    main()
