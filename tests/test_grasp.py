"""Task-oriented grasping (thesis Chapters 5-6): objects, decision, rules, shapes, stability
(the plans themselves: tests/test_grasp_plans.py)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from handsym import Hand
from handsym.grasp import (
    Action,
    ActionKind,
    GraspError,
    ObjectFileError,
    finger_number,
    hands_needed,
    library_names,
    load_object,
    plan,
)
from handsym.grasp.decision import fit, fit_perceptron, hardlim, satlins
from handsym.grasp.object_types import GRAVITY
from handsym.grasp.objects import parse_object
from handsym.grasp.shapes import Box, Cylinder, Sphere, Torus, frame_from_axis
from handsym.grasp.stability import classify_equilibrium, tipping_check
from handsym.model import FINGER_NAMES

HAND = Hand()


# ---------------------------------------------------------------------------------------------
# Decision (Sections 5.7, 6.3)
# ---------------------------------------------------------------------------------------------

def test_activations():
    n = np.array([-3.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0])
    assert satlins(n).tolist() == [-1.0, -1.0, -0.5, 0.0, 0.5, 1.0, 1.0]
    assert hardlim(n).tolist() == [0, 0, 0, 1, 1, 1, 1]


def test_mug_weights_are_the_thesis_ones():
    net = load_object("mug").decision
    p1 = net.perceptrons[0]
    assert p1.grasp == "handle"
    assert p1.weights == (1.0,) + (0.0,) * 9 and p1.bias == 0.0  # Section 6.3
    assert len(net.perceptrons) == len(net.grasp_types) - 1  # t - 1 in parallel


def test_mug_decision_table():
    net = load_object("mug").decision
    seen = 0
    for task, temp, weight in itertools.product(("drink", "move"), ("hot", "normal"),
                                                ("heavy", "normal", "light")):
        g = net.decide(net.encode(task=task, temperature=temp, weight=weight)).grasp
        expected = "handle" if task == "drink" else ("top" if temp == "hot" else "side")
        assert g == expected, (task, temp, weight)
        if task == "move" and temp == "hot":
            assert g != "side"  # Section 5.5: a hot mug that is moved is never held by its side
        seen += 1
    assert seen == 12
    rows = net.table()
    assert len(rows) == 8  # light and normal weight share the code -1


def test_unknown_attribute_values_are_errors():
    net = load_object("mug").decision
    with pytest.raises(ValueError, match="unknown temperature 'warm'"):
        net.encode(task="drink", temperature="warm")
    with pytest.raises(ValueError, match="unknown attribute"):
        net.encode(colour="red")


def test_learning_reproduces_the_hand_set_weights():
    mug = load_object("mug")
    rows = [(a, g) for a, g in mug.decision.table()]
    learned = fit(rows, mug.decision.grasp_types, mug.decision.encoding)
    for p_learned, p_set in zip(learned.perceptrons, mug.decision.perceptrons):
        assert p_learned.grasp == p_set.grasp
        np.testing.assert_allclose(p_learned.weights, p_set.weights, atol=1e-9)
        assert abs(p_learned.bias - p_set.bias) < 1e-9
    # independent: the minimum-norm least-squares fit of the first perceptron's targets
    Z = np.array([mug.decision.encode(**a) for a, _ in rows])
    A = np.hstack([Z, np.ones((len(Z), 1))])
    t = np.array([1.0 if g == "handle" else -1.0 for _, g in rows])
    sol = np.linalg.lstsq(A, t, rcond=None)[0]
    np.testing.assert_allclose(sol[:-1], learned.perceptrons[0].weights, atol=1e-9)
    assert all(learned.decide(learned.encode(**a)).grasp == g for a, g in rows)


def test_perceptron_rule_separates_the_table():
    Z = np.array(list(itertools.product((1.0, -1.0), repeat=3)))
    t = Z[:, 0] > 0
    w, b = fit_perceptron(Z, t, rule="perceptron")
    assert all((w @ z + b >= 0) == bool(y) for z, y in zip(Z, t))
    xor = (Z[:, 0] * Z[:, 1]) > 0
    with pytest.raises(ValueError, match="not linearly separable"):
        fit_perceptron(Z, xor, rule="perceptron")


# ---------------------------------------------------------------------------------------------
# Rules (Section 5.7)
# ---------------------------------------------------------------------------------------------

def test_finger_number_bands():
    assert [finger_number(r) for r in (1, 10, 20, 27.5, 40, 50, 60, 80, 90)] == \
        [1, 1, 1, 2, 2, 3, 3, 4, 4]
    for bad in (0.5, 95.0):
        with pytest.raises(ValueError, match="outside the finger-number bands"):
            finger_number(bad)


def test_one_or_two_hands():
    assert hands_needed(240.0, 190.0) == 2
    assert hands_needed(190.0, 190.0) == 1
    assert hands_needed(80.0, 190.0) == 1


def test_actions_vocabulary():
    assert str(Action.parse("PH3")) == "PH3" and Action.parse("PG").kind is ActionKind.POWER_GRASP
    assert Action.parse("TO").fingers == ("index",)
    assert Action.parse("PG").fingers == FINGER_NAMES
    assert Action.parse("PH3").fingers == ("thumb", "index", "middle", "ring")
    assert Action.parse("PL4").fingers == ("index", "middle", "ring", "small")
    for bad in ("PH5", "PG2", "XX1", "P"):
        with pytest.raises(ValueError):
            Action.parse(bad)


# ---------------------------------------------------------------------------------------------
# Shapes (eqs. 5.1-5.4)
# ---------------------------------------------------------------------------------------------

def _shapes():
    R = frame_from_axis([0.3, -0.4, 0.866])
    c = np.array([5.0, -3.0, 12.0])
    return [Sphere(c, R, radius=27.5), Cylinder(c, R, radius=20.0, height=60.0),
            Box(c, R, extent=(30.0, 20.0, 10.0)), Torus(c, R, major_radius=22.0,
                                                          minor_radius=5.0, arc=math.pi)]


@pytest.mark.parametrize("shape", _shapes(), ids=lambda s: s.kind)
def test_surface_points_and_normals(shape):
    rng = np.random.default_rng(4)
    (u0, u1), (v0, v1) = shape.domain
    u = rng.uniform(u0, u1, 200)
    v = rng.uniform(v0 + 0.05 * (v1 - v0), v1 - 0.05 * (v1 - v0), 200)
    X = shape.point(u, v)
    assert np.abs(shape.signed_distance(X)).max() < 1e-9
    N = shape.normal(u, v)  # eq. 5.4
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-12)
    if shape.kind == "box":
        keep = np.abs(shape.signed_distance(X + 0.5 * N)) > 0.49  # off the edges
        X, N = X[keep], N[keep]
    # independent: a step along the normal leaves the solid by that much
    np.testing.assert_allclose(shape.signed_distance(X + 0.3 * N), 0.3, atol=1e-4)


@pytest.mark.parametrize("shape", _shapes(), ids=lambda s: s.kind)
def test_volume_and_centroid_by_monte_carlo(shape):
    rng = np.random.default_rng(1)
    lo, hi = shape.center - 40.0, shape.center + 40.0
    P = rng.uniform(lo, hi, (400_000, 3))
    inside = shape.signed_distance(P) < 0
    vol = inside.mean() * np.prod(hi - lo)
    assert abs(vol - shape.volume) < 0.03 * shape.volume
    np.testing.assert_allclose(P[inside].mean(axis=0), shape.centroid, atol=0.6)


def test_closest_point_lies_on_the_surface():
    rng = np.random.default_rng(2)
    for s in _shapes():
        P = s.center + rng.normal(0, 30, (100, 3))
        assert np.abs(s.signed_distance(s.closest_point(P))).max() < 1e-6


# ---------------------------------------------------------------------------------------------
# Objects as data
# ---------------------------------------------------------------------------------------------

def test_library_has_the_thesis_objects():
    names = library_names()
    for n in ("mug", "joystick", "ball", "basketball", "key", "door_handle", "bottle"):
        assert n in names
    ball = load_object("ball")
    assert ball.parts["ball"].shape.radius == 27.5
    # W = V gamma, gamma = density g (independent arithmetic)
    V = 4 / 3 * math.pi * 27.5 ** 3
    assert math.isclose(ball.weight, V * 0.4e-3 * 1e-3 * GRAVITY, rel_tol=1e-12)
    mug = load_object("mug")
    assert set(mug.parts) == {"side", "top", "handle"}
    assert mug.center_of_mass[0] > 0  # the handle pulls it toward +x
    assert np.all(np.linalg.eigvalsh(mug.inertia) > 0)


def test_a_folder_and_a_non_hand_are_named(tmp_path):
    with pytest.raises(ValueError, match="is a folder, not a .toml file"):
        load_object(tmp_path)  # said "does not exist"
    with pytest.raises(ValueError, match="hand must be a handsym.Hand, got 'right'"):
        plan("right", "mug", "drink")  # was an AttributeError on 'str'.hl


def test_load_from_a_users_path(tmp_path):
    text = (load_object.__globals__["resources"].files("handsym") / "data" / "objects"
            / "ball.toml").read_text()
    p = tmp_path / "my_ball.toml"
    p.write_text(text.replace('name = "ball"\ndescription', 'name = "my_ball"\ndescription', 1))
    assert load_object(p).name == "my_ball"
    assert load_object(str(p)).name == "my_ball"


GOOD = """
name = "cup"
density = 1.0
tasks = ["drink"]
[[part]]
name = "body"
shape = "cylinder"
radius = 30.0
height = 80.0
center = [0.0, 0.0, 40.0]
[decision]
default = "side"
[decision.encoding]
task = { drink = 1 }
[grasp.side]
part = "body"
action = "PG"
method = "wrap"
fingers_along = [1.0, 0.0, 0.0]
"""

BAD = {
    "syntax": (GOOD.replace("density = 1.0", "density = = 1"), "(syntax)", "valid TOML"),
    "missing": (GOOD.replace("density = 1.0\n", ""), "density", "missing"),
    "type": (GOOD.replace("density = 1.0", 'density = "heavy"'), "density", "positive number"),
    "negative": (GOOD.replace("radius = 30.0", "radius = -3.0"), "part[0].radius",
                 "positive number"),
    "shape": (GOOD.replace('shape = "cylinder"', 'shape = "cone"'), "part[0].shape",
              "one of sphere"),
    "unknown field": (GOOD.replace("density = 1.0", "density = 1.0\ncolour = 'red'"), "colour",
                      "known fields"),
    "code": (GOOD.replace("drink = 1 }", "drink = 2 }"), "decision.encoding.task.drink",
             "+1 or -1"),
    "task code": (GOOD.replace('tasks = ["drink"]', 'tasks = ["drink", "move"]'),
                  "decision.encoding.task", "missing: move"),
    "weights": (GOOD.replace('default = "side"', 'default = "side"\n[[decision.perceptron]]\n'
                             'grasp = "top"\nweights = [1, 0]'),
                "decision.perceptron[0].weights", "10 numbers"),
    "grasp missing": (GOOD.replace('default = "side"', 'default = "top"'), "grasp.top",
                      "decision can choose"),
    "part": (GOOD.replace('part = "body"', 'part = "lid"'), "grasp.side.part", "name of a part"),
    "action": (GOOD.replace('action = "PG"', 'action = "PX"'), "grasp.side.action",
               "elementary action"),
    "vector": (GOOD.replace("[1.0, 0.0, 0.0]", "[1.0, 0.0]"), "grasp.side.fingers_along",
               "3-vector"),
    # a wrap's obliquity: one angle in [0, 90) deg, or a list of them for the physics gate
    "oblique text": (GOOD + 'oblique_deg = "steep"\n', "grasp.side.oblique_deg",
                     "a number of degrees in [0, 90)"),
    "oblique empty": (GOOD + "oblique_deg = []\n", "grasp.side.oblique_deg", "non-empty list"),
    "oblique repeat": (GOOD + "oblique_deg = [30.0, 30]\n", "grasp.side.oblique_deg",
                       "without repeats"),
    "oblique range": (GOOD + "oblique_deg = [30.0, 90.0]\n", "grasp.side.oblique_deg",
                      "in [0, 90)"),
    "oblique negative": (GOOD + "oblique_deg = -10.0\n", "grasp.side.oblique_deg", "in [0, 90)"),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_malformed_object_files(kind, tmp_path):
    text, field, expected = BAD[kind]
    p = tmp_path / f"{kind.replace(' ', '_')}.toml"
    p.write_text(text)
    with pytest.raises(ObjectFileError) as info:
        load_object(p)
    msg = str(info.value)
    assert str(p) in msg and f"'{field}'" in msg and expected in msg, msg


def test_good_file_parses():
    cup = parse_object(GOOD, "cup.toml")
    assert cup.name == "cup" and cup.decision.grasp_types == ("side",)


def test_a_wraps_obliquity_is_one_angle_or_several():
    """``oblique_deg``: a number, or a list tried in order by the physics gate (the mug's
    30, 20); a bad value in a spec made in Python is an InputError naming the grasp and the
    option, raised by the planner before any hand is posed."""
    from dataclasses import replace
    from types import MappingProxyType

    from handsym.errors import InputError
    from handsym.grasp.methods.wrap import variants

    one = parse_object(GOOD + "oblique_deg = 30\n", "cup.toml").grasps["side"]
    assert one.options["oblique_deg"] == 30.0 and len(variants(one)) == 1
    cup = parse_object(GOOD + "oblique_deg = [30, 20.0]\n", "cup.toml")
    spec = cup.grasps["side"]
    assert spec.options["oblique_deg"] == (30.0, 20.0)
    assert [(label, s.options["oblique_deg"]) for label, s in variants(spec)] == [
        ("oblique_deg = 30°", 30.0), ("oblique_deg = 20°", 20.0)]
    assert load_object("mug").grasps["side"].options["oblique_deg"] == (30.0, 20.0)
    for bad in ([30.0, "20"], float("nan"), True, (), 95.0):
        odd = replace(cup, grasps=MappingProxyType({"side": replace(
            spec, options=MappingProxyType({"oblique_deg": bad}))}))
        with pytest.raises(InputError, match=r"grasp 'side': oblique_deg: expected a number "
                                             r"of degrees in \[0, 90\)"):
            plan(HAND, odd, "drink", verify=False)


@pytest.mark.parametrize("support, center, through", [
    ("", "[0.0, 0.0, 20.0]", 20.0),  # the table z = 0 by default: the centre at 20, not 40
    ('[support]\npoint = [0.0, 0.0, 10.0]\n', "[0.0, 0.0, 40.0]", 10.0),
])
def test_a_part_through_its_table_is_named(support, center, through):
    """An object whose part reaches through its table was planned as if the table were not
    there (the hand above it, the object half inside); a wall or no support is not checked
    (a lever's post stands in its door)."""
    text = GOOD.replace("center = [0.0, 0.0, 40.0]", f"center = {center}") + support
    with pytest.raises(ObjectFileError, match=r"part\[0\]\.center.*'body' reaches "
                                              f"{through:.1f} mm through it"):
        parse_object(text, "cup.toml")
    sunk = GOOD.replace("center = [0.0, 0.0, 40.0]", "center = [0.0, 0.0, 39.5]")
    assert parse_object(sunk, "cup.toml").parts["body"]  # within the 1 mm of a mesh's rounding
    wall = GOOD.replace("center = [0.0, 0.0, 40.0]", "center = [0.0, 0.0, 0.0]")
    assert parse_object(wall + '[support]\nkind = "wall"\nnormal = [0.0, 1.0, 0.0]\n',
                        "cup.toml").support.kind == "wall"


# ---------------------------------------------------------------------------------------------
# Stability (Section 5.5)
# ---------------------------------------------------------------------------------------------

def test_hook_needs_a_handle(tmp_path):
    path = tmp_path / "cup.toml"
    path.write_text(GOOD.replace('method = "wrap"', 'method = "hook"'))
    with pytest.raises(GraspError, match="hook grasp goes through a handle's opening: the "
                                         "body is a cylinder, not a torus"):
        plan(HAND, load_object(path), "drink", verify=False)


def test_classify_equilibrium():
    assert classify_equilibrium(lambda s: 1 - math.cos(s), 0.0) == "stable"
    assert classify_equilibrium(lambda s: math.cos(s), 0.0) == "unstable"
    assert classify_equilibrium(lambda s: 5.0, 0.3) == "neutral"
    assert classify_equilibrium(lambda s: s ** 4, 0.0) == "stable"
    with pytest.raises(ValueError, match="not an equilibrium"):
        classify_equilibrium(lambda s: s, 0.0)


def test_tipping_of_a_tall_bottle():
    bottle = load_object("bottle")
    W, r, h = bottle.weight, 37.0, float(bottle.center_of_mass[2])
    top = tipping_check(W, r, h, 1.0, 324.0)
    low = tipping_check(W, r, h, 1.0, 40.0)
    assert not top.stays and low.stays
    # dV/ds at 0+ by finite differences of the potential (independent of the formula)
    e = 1e-6
    assert math.isclose((low.potential(e) - low.potential(0.0)) / e, W * r - 40.0, rel_tol=1e-4)
    # the tilted equilibrium is unstable (dV/ds = 0, d2V/ds2 < 0)
    assert classify_equilibrium(low.potential, low.tipping_angle) == "unstable"


def test_touching_the_bottle_top_is_refused():
    p = plan(HAND, "bottle", "touch", verify=False)
    assert p.action == "TO" and p.part == "body"
    assert "refused" in p.explanation and "tips over" in p.explanation
    assert p.stability is not None and p.stability.stays
hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies


@hypothesis.given(st.lists(st.floats(-3, 3), min_size=10, max_size=10), st.floats(-2, 2),
                  st.lists(st.sampled_from((-1.0, 0.0, 1.0)), min_size=10, max_size=10))
def test_satlins_and_hardlim_take_the_same_decisions(w, b, z):
    from handsym.grasp.decision import Perceptron

    hl = Perceptron("a", tuple(w), b, "hardlim")
    sl = Perceptron("a", tuple(w), b, "satlins")
    assert hl.fires(z) == sl.fires(z) == (hl.output(z) == 1.0)
    assert (sl.output(z) >= 0) == hl.fires(z) and -1.0 <= sl.output(z) <= 1.0


@hypothesis.given(st.floats(0.0, 2 * math.pi), st.floats(0.01, math.pi - 0.01),
                  st.floats(1.0, 200.0))
def test_sphere_normal_is_radial(u, v, r):
    s = Sphere(np.array([1.0, 2.0, 3.0]), np.eye(3), radius=r)
    n = s.normal(u, v)
    np.testing.assert_allclose(n, (s.point(u, v) - s.center) / r, atol=1e-6)

