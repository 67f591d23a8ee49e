"""handsym.population: distributions, boundary family, Wilson interval, the engine (seeding,
Dask LocalCluster of 2 workers, resume, atomic output), the studies and the CLI's bad input."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from statistics import NormalDist

import numpy as np
import pandas as pd
import pytest

from handsym.population import (
    ANSUR_II_MALE,
    Accommodation,
    HandSize,
    Population,
    PopulationError,
    Reach,
    WorkspaceVolume,
    accommodation,
    ansur_ii,
    failure_reason,
    grasp_outcome,
    read_hands,
    run,
    wilson,
)
from handsym.population.studies import occupancy

CHI2_2_95 = 5.991464547107979  # chi-square, 2 degrees of freedom, 95 % (tables)


# ---- distributions ------------------------------------------------------------------------
def test_sampling_is_seeded_and_matches_the_moments():
    pop = ansur_ii("mixed", share_female=0.3)
    a, b = pop.sample(20000, rng=7), pop.sample(20000, rng=7)
    pd.testing.assert_frame_equal(a, b)
    assert not a.equals(pop.sample(20000, rng=8))
    X = a[["hl", "hb"]].to_numpy()
    se = np.sqrt(np.diag(pop.cov) / len(X))
    assert np.all(np.abs(X.mean(0) - pop.mean) < 4 * se)
    assert np.allclose(np.cov(X.T), pop.cov, rtol=0.05)
    assert abs((a.group == "female").mean() - 0.3) < 0.015
    men = a[a.group == "male"]
    assert abs(np.corrcoef(men.hl, men.hb)[0, 1] - ANSUR_II_MALE.rho) < 0.03


def test_mixture_moments_by_hand():
    f = HandSize("f", 180, 9, 80, 4, 0.5)
    m = HandSize("m", 194, 9, 90, 4, 0.5)
    pop = Population((f, m), (0.5, 0.5))
    assert np.allclose(pop.mean, [187, 85])
    # var = within (81) + between (7²) for HL; cov = within (0.5*9*4) + between (7*5)
    assert np.allclose(pop.cov, [[81 + 49, 18 + 35], [18 + 35, 16 + 25]])


def test_percentiles_single_and_mixture():
    one = ansur_ii("male")
    hl, hb = one.percentile(5)
    assert hl == pytest.approx(NormalDist(193.28, 9.95).inv_cdf(0.05), abs=1e-6)
    assert hb == pytest.approx(NormalDist(88.26, 4.39).inv_cdf(0.05), abs=1e-6)
    mix = ansur_ii("mixed")
    hl, hb = mix.percentile(95)
    cdf = 0.5 * NormalDist(181.08, 10.06).cdf(hl) + 0.5 * NormalDist(193.28, 9.95).cdf(hl)
    assert cdf == pytest.approx(0.95, abs=1e-9)
    t = mix.percentile_hands()
    assert list(t.name) == ["P5", "P50", "P95"] and t.hl.is_monotonic_increasing
    with pytest.raises(PopulationError, match="percentile"):
        mix.percentile(100)


def test_boundary_family_single_normal_lies_on_the_95_ellipse():
    pop = ansur_ii("female")
    fam = pop.boundary_family(0.95)
    assert list(fam.name) == ["centre"] + [f"B{k}" for k in range(1, 9)]
    inv = np.linalg.inv(pop.cov)
    d = fam[["hl", "hb"]].to_numpy() - pop.mean
    m2 = np.einsum("ni,ij,nj->n", d, inv, d)
    assert m2[0] == pytest.approx(0.0)
    assert np.allclose(m2[1:], CHI2_2_95)
    # and the ellipse holds 95 % of the hands
    X = pop.sample(40000, rng=3)[["hl", "hb"]].to_numpy() - pop.mean
    share = (np.einsum("ni,ij,nj->n", X, inv, X) <= CHI2_2_95).mean()
    assert share == pytest.approx(0.95, abs=0.005)


def test_boundary_family_of_a_mixture_is_on_its_95_percent_density_contour():
    pop = ansur_ii("mixed")
    fam = pop.boundary_family(0.95)
    X = pop.sample(40000, rng=4)[["hl", "hb"]].to_numpy()
    dens = pop.pdf(X)
    for hl, hb in fam[["hl", "hb"]].to_numpy()[1:]:
        share = (dens >= pop.pdf(np.array([hl, hb]))).mean()
        assert share == pytest.approx(0.95, abs=0.01)
    assert 0.95 < pop.share_supported() <= 1.0


def test_boundary_family_of_groups_far_apart_is_refused():
    pop = Population((HandSize("a", 160, 2, 70, 1, 0.3), HandSize("b", 220, 2, 100, 1, 0.3)),
                     (0.5, 0.5), "two clusters")
    with pytest.raises(PopulationError, match="does not surround its mean"):
        pop.boundary_family()


def test_bad_statistics():
    with pytest.raises(PopulationError, match="hl_sd"):
        HandSize("x", 190, -1, 90, 4, 0.5)
    with pytest.raises(PopulationError, match="rho"):
        HandSize("x", 190, 9, 90, 4, 1.0)
    with pytest.raises(PopulationError, match="sum to 1"):
        Population((ANSUR_II_MALE,), (0.5,))
    with pytest.raises(PopulationError, match="coverage"):
        ansur_ii().boundary_family(1.0)
    with pytest.raises(PopulationError, match="sex"):
        ansur_ii("other")


# ---- measured hands -------------------------------------------------------------------------
def test_read_hands_and_fit(tmp_path):
    rng = np.random.default_rng(0)
    f = tmp_path / "ansur.csv"  # the ANSUR II public data's column names
    rows = ["subjectid,Gender,handlength,handbreadth"]
    for i in range(300):
        sex = "Male" if i % 2 else "Female"
        hl = rng.normal(194 if sex == "Male" else 181, 9)
        rows.append(f"{i},{sex},{hl:.1f},{0.3 * hl + rng.normal(30, 2):.1f}")
    f.write_text("\n".join(rows) + "\n")
    hands = read_hands(f)
    assert len(hands) == 300 and set(hands.group) == {"female", "male"}
    pop = Population.fit(hands)
    male = [c for c in pop.components if c.label == "male"][0]
    d = hands[hands.group == "male"]
    assert male.hl_mean == pytest.approx(d.hl.mean())
    assert male.rho == pytest.approx(np.corrcoef(d.hl, d.hb)[0, 1])
    assert str(f) in male.source


@pytest.mark.parametrize("text, match", [
    ("length,hb\n190,90\n", r"no column 'hl'"),
    ("hl,hb\n190,abc\n", r"line 2: hb = 'abc' is not a number"),
    ("hl,hb\n190,90\n-3,80\n", r"line 3: hl = -3 must be a positive length"),
    ("hl,hb\n190,nan\n", r"line 2: hb = nan must be a positive length"),
    ("", "empty file"),
    ("hl,hb\n", "no hands"),
])
def test_read_hands_bad_files(tmp_path, text, match):
    f = tmp_path / "hands.csv"
    f.write_text(text)
    with pytest.raises(PopulationError, match=match) as e:
        read_hands(f)
    assert str(f) in str(e.value)


def test_read_hands_missing_file(tmp_path):
    with pytest.raises(PopulationError, match="nope.csv: cannot read"):
        read_hands(tmp_path / "nope.csv")


# ---- Wilson interval --------------------------------------------------------------------------
def _score_interval(k, n, z=1.959963984540054):
    """The Wilson interval by inverting the score test numerically (independent of the
    closed form): the p with |k/n - p| = z sqrt(p(1-p)/n)."""
    def g(p):
        return (k / n - p) ** 2 - z * z * p * (1 - p) / n

    def root(a, b):
        for _ in range(200):
            m = 0.5 * (a + b)
            a, b = (m, b) if (g(a) > 0) == (g(m) > 0) else (a, m)
        return 0.5 * (a + b)

    ph = k / n
    return (0.0 if k == 0 else root(0.0, ph)), (1.0 if k == n else root(ph, 1.0))


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (81, 263), (1999, 2000), (50, 50)])
def test_wilson_matches_the_inverted_score_test(k, n):
    assert wilson(k, n) == pytest.approx(_score_interval(k, n), abs=1e-9)


def test_wilson_known_value():
    assert wilson(0, 10)[1] == pytest.approx(0.2775, abs=1e-4)  # the "rule of 3" cousin


# ---- the engine (a cheap study, so only the machinery is timed) ---------------------------------
EVALUATED: list = []


@dataclass(frozen=True)
class Toy:
    fail_on: int | None = None
    name: str = field(default="toy", init=False)
    columns: tuple = field(default=("area", "noise"), init=False)

    def evaluate(self, hl, hb, rng=None):
        EVALUATED.append(round(hl, 6))
        if self.fail_on is not None and abs(hl - self.fail_on) < 1e-9:
            raise RuntimeError("interrupted")
        return {"area": hl * hb, "noise": float(np.random.default_rng(rng).random())}

    def describe(self):
        return {"study": "toy"}


def _hands(n=23):
    return ansur_ii().sample(n, rng=11)


def test_same_results_for_any_chunking_and_worker_count():
    from distributed import Client, LocalCluster

    hands = _hands()
    serial = run(Toy(), hands, seed=5, workers=0, chunk_size=23, progress=False)
    assert np.allclose(serial.area, hands.hl * hands.hb)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        dist = run(Toy(), hands, seed=5, client=client, chunk_size=4, progress=False)
    pd.testing.assert_frame_equal(serial, dist)
    other = run(Toy(), hands, seed=6, workers=0, chunk_size=7, progress=False)
    assert not np.allclose(other.noise, serial.noise)


def test_resume_computes_only_the_missing_chunks(tmp_path):
    hands = _hands()
    out = tmp_path / "r.parquet"
    full = run(Toy(), hands, seed=1, workers=0, chunk_size=5, progress=False)
    fail_at = float(hands.sort_values("hand").hl.iloc[12])  # in chunk 2 (hands 10-14)
    EVALUATED.clear()
    with pytest.raises(RuntimeError, match="interrupted"):
        run(Toy(fail_on=fail_at), hands, seed=1, workers=0, chunk_size=5, out=out,
            progress=False)
    assert not out.exists()  # nothing half-written
    parts = sorted(p.name for p in (tmp_path / "r.parquet.parts").iterdir())
    assert parts == ["manifest.json", "part-00000.parquet", "part-00001.parquet"]
    # a different study must not pick up these chunks
    with pytest.raises(PopulationError, match="another run"):
        run(Toy(), hands, seed=2, workers=0, chunk_size=5, out=out, progress=False)
    EVALUATED.clear()
    seen = []
    again = run(Toy(), hands, seed=1, workers=0, chunk_size=5, out=out,
                progress=lambda d, t: seen.append((d, t)))
    assert len(EVALUATED) == 23 - 10  # chunks 0 and 1 were not recomputed
    assert seen[0] == (10, 23) and seen[-1] == (23, 23)
    pd.testing.assert_frame_equal(again, full)
    pd.testing.assert_frame_equal(pd.read_parquet(out), full)
    assert not (tmp_path / "r.parquet.parts").exists()


def test_engine_bad_input(tmp_path):
    with pytest.raises(PopulationError, match="columns hand, hl, hb, group"):
        run(Toy(), pd.DataFrame({"hl": [190.0]}), workers=0)
    twice = pd.DataFrame({"hand": [0, 0], "hl": [190.0, 180.0], "hb": [90.0, 80.0],
                          "group": ["a", "a"]})
    with pytest.raises(PopulationError, match="number each hand once"):
        run(Toy(), twice, workers=0)
    with pytest.raises(PopulationError, match="chunk_size"):
        run(Toy(), _hands(3), workers=0, chunk_size=0)
    with pytest.raises(PopulationError, match="does not exist"):
        run(Toy(), _hands(3), workers=0, out=tmp_path / "no" / "r.parquet")
    with pytest.raises(PopulationError, match=r"scheduler tcp://127.0.0.1:1: cannot connect"):
        run(Toy(), _hands(3), scheduler="tcp://127.0.0.1:1", timeout=0.5,
            out=tmp_path / "r.parquet")
    assert list(tmp_path.iterdir()) == []  # nothing written


# ---- the studies ----------------------------------------------------------------------------
@pytest.mark.slow  # the planner takes seconds per hand
def test_grasp_outcome_and_reasons(monkeypatch):
    from handsym import Hand

    # the verdict agrees with the planner's own outcome, worked out here from plan() directly
    # (the planner's results change as the grasps improve; the agreement must not)
    from handsym.grasp import GraspError, load_object, plan

    for name, task in (("mug", "drink"), ("joystick", "pull")):
        obj = load_object(name)
        try:
            p = plan(Hand(), obj, task, verify=False)
            st = p.statics
            expected = (True, "") if st.feasible else (False, f"too weak: {st.verdict}")
        except GraspError as exc:
            msg = str(exc).splitlines()[0]
            expected = (False, f"{exc.reason or failure_reason(msg)}: {msg}")
        assert grasp_outcome(Hand(), obj, task, physics=False) == expected

    def refuse(*a, **k):
        raise GraspError("the right index's distal segment penetrates the object by 2.0 mm")

    monkeypatch.setattr("handsym.grasp.plan", refuse)
    ok, why = grasp_outcome(Hand(), load_object("mug"), "drink")
    assert not ok and why.startswith("penetration: the right index")
    assert failure_reason("joint angles outside their limits: ...") == "joint limits"
    assert failure_reason("every mug grasp for task 'x' would tip it over: ...") == "tips over"
    assert failure_reason("something new") == "other"


@pytest.mark.slow  # the planner takes seconds per hand
def test_accommodation_study_on_three_hands():
    # the bottle moved: a second a hand, and its verdicts reach the statics and the physics
    hands = pd.DataFrame({"hand": [0, 1, 2], "hl": [165.0, 190.0, 215.0],
                          "hb": [72.0, 90.0, 98.0], "group": ["female", "all", "male"]})
    r = run(Accommodation("bottle", "move"), hands, workers=0, progress=False)
    assert list(r.columns) == ["hand", "hl", "hb", "group", "supported", "ok", "reason",
                               "detail"]
    a = accommodation(r)
    assert (a.n, a.ok) == (3, int(r.ok.sum()))
    assert a.ci == wilson(a.ok, 3)
    assert sum(a.reasons.values()) == 3 - a.ok


#: In a fresh interpreter: the key turned (the lateral pinch: the finger IK's least squares)
#: and the bottle moved (the wrap) by one hand, then another hand's bottle and the first hand's
#: joystick pulled (the caches of each model and of the objects' geometry, MuJoCo's runs), then
#: the first two again in the other order; all a verdict is made of, floats exact (JSON).
_HISTORY = """
import json
from handsym import Hand
from handsym.grasp import load_object, plan

def made(hl, hb, obj, task, verify=True):
    p = plan(Hand(hl, hb), load_object(obj), task, strict=False, verify=verify)
    return {"q": list(map(float, p.q)), "explanation": p.explanation,
            "checks": [[c.name, c.value, c.ok] for c in p.checks],
            "statics": [p.statics.verdict, p.statics.forces is not None
                        and p.statics.forces.tolist()],
            "physics": verify and [[r.name, r.held, r.drift_mm, r.drift_deg]
                                   for r in p.physics.runs]}

A = [(175.0, 80.0, "key", "turn"), (175.0, 80.0, "bottle", "move")]
first = [made(*a) for a in A]
made(205.0, 95.0, "bottle", "move", verify=False)
made(175.0, 80.0, "joystick", "pull")
print(json.dumps([first, [made(*a) for a in A[::-1]][::-1]]))
"""


@pytest.mark.slow  # a fresh interpreter and six plans, five with their physics: ~10 s CPU
def test_a_plan_does_not_depend_on_what_was_planned_before_it():
    """A population's verdicts come from one process planning hand after hand: plans made
    first in a fresh process and the same plans made after others are identical (angles,
    checks, statics, every physics run), so a hand's row does not depend on its worker."""
    import json
    import subprocess
    import sys

    run_ = subprocess.run([sys.executable, "-c", _HISTORY], capture_output=True, text=True)
    assert run_.returncode == 0, run_.stderr[-3000:]
    first, again = json.loads(run_.stdout.splitlines()[-1])
    for what, a, b in zip(("key turned", "bottle moved"), first, again):
        assert a["physics"] and a["checks"]  # a plan that reached the physics check
        for key in a:
            assert b[key] == a[key], (what, key)


def test_reach_study():
    from handsym import Hand

    h = Hand()
    tip = h.fingertip("index", h.neutral_posture)
    study = Reach((("index", tuple(tip)), ("thumb", (0.0, 0.0, 1000.0))))
    row = study.evaluate(190.0, 90.0)
    assert row["reached"] == 1 and not row["ok"] and row["worst_mm"] > 500
    assert Reach((("index", tuple(tip)),)).evaluate(190.0, 90.0)["ok"]
    with pytest.raises(ValueError, match="unknown finger"):
        Reach((("toe", (0, 0, 0)),))


def test_voxel_volume_of_a_ball():
    rng = np.random.default_rng(0)
    P = rng.uniform(-30, 30, (400000, 3))
    P = P[(P**2).sum(1) <= 30**2]
    h = 2.0
    v = occupancy({"ball": P}, h, close=False)["ball"].sum() * h**3
    # a dense occupancy counts the whole surface layer of cells: more than the ball, less
    # than the ball grown by the layer's mean width 0.75 h (E|n|_1 h / 2, n a unit normal)
    V, A = 4 / 3 * math.pi * 30**3, 4 * math.pi * 30**2
    assert V < v < V + 0.75 * A * h


def test_closing_fills_sampling_gaps_but_keeps_the_volume():
    rng = np.random.default_rng(1)
    P = rng.uniform(-30, 30, (20000, 3))  # 0.74 points per 2-mm cell of the cube: gaps
    raw = occupancy({"c": P}, 2.0, close=False)["c"].sum() * 8.0
    closed = occupancy({"c": P}, 2.0)["c"].sum() * 8.0
    # a cell stays empty with probability exp(-0.74) = 48 %; closing fills most of them
    assert raw == pytest.approx(60**3 * (1 - math.exp(-20000 / 27000)), rel=0.03)
    assert 0.85 * 60**3 < closed <= 60**3


def test_workspace_volume_study():
    study = WorkspaceVolume(log2_postures=12, voxel=6.0)
    row = study.evaluate(190.0, 90.0, 0)
    assert row == study.evaluate(190.0, 90.0, 0)
    for f in ("index", "middle", "ring", "small"):
        assert 0 < row[f"thumb_{f}_mm3"] <= min(row["thumb_mm3"], row[f"{f}_mm3"])
    big = study.evaluate(220.0, 100.0, 0)
    assert big["index_mm3"] > row["index_mm3"]  # a longer finger sweeps more
    with pytest.raises(ValueError, match="log2_postures"):
        WorkspaceVolume(log2_postures=2)


@pytest.mark.slow
def test_default_local_cluster_of_processes_gives_the_serial_results():
    hands = _hands(4)
    # the door handle pulled: a third of a second a hand with its physics (the bottle, held
    # since the oblique wrap, runs all seven MuJoCo runs: 1.5 s); the rows carry each hand's
    # HL and HB, so a mixed-up order of the results shows
    study = Accommodation("door_handle", "pull")
    serial = run(study, hands, workers=0, progress=False)
    pd.testing.assert_frame_equal(run(study, hands, workers=2, chunk_size=1, progress=False),
                                  serial)


# ---- CLI ------------------------------------------------------------------------------------
@pytest.mark.slow
def test_cli_runs_and_writes(tmp_path, capsys):
    from handsym.cli import main

    out, png = tmp_path / "r.parquet", tmp_path / "acc.png"
    assert main(["population", "joystick", "--task", "pull", "--n", "3", "--workers", "0",
                 "--out", str(out), "--plot", str(png), "--quiet", "--no-family"]) == 0
    text = capsys.readouterr().out
    assert "accommodated (" in text and "B8" not in text
    assert len(pd.read_parquet(out)) == 3 and png.stat().st_size > 0


@pytest.mark.parametrize("args, match", [
    (["--hands", "{tmp}/bad.csv"], r"bad.csv, line 2: hb = 'x' is not a number"),
    (["--hands", "{tmp}/none.csv"], r"none.csv: cannot read"),
    (["--scheduler", "tcp://127.0.0.1:1", "--timeout", "0.5"],
     r"scheduler tcp://127.0.0.1:1: cannot connect"),
    (["--n", "0"], "--n must be"),
    (["--coverage", "1.5"], "--coverage must be"),
    (["--out", "{tmp}"], "is a folder"),
    (["--plot", "{tmp}/acc.xyz"], "extension"),
    (["--task", "fly"], "unknown task 'fly'"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, args, match):
    from handsym.cli import main

    (tmp_path / "bad.csv").write_text("hl,hb\n190,x\n")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    argv = ["population", "mug", "--task", "drink", "--n", "3", "--workers", "0", "--quiet",
            "--out", str(tmp_path / "r.parquet")] + args
    if "--task" in args:
        argv = argv[:3] + argv[5:]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and re_search(match, err)
    assert not (tmp_path / "r.parquet").exists()
    assert not (tmp_path / "r.parquet.parts").exists()


def re_search(pattern, text):
    import re

    return re.search(pattern, text) is not None


def test_grasp_outcome_reads_checks_statics_and_physics(monkeypatch):
    """The verdict's later sources (Plan.checks, statics, the physics check), on stand-in
    plans: each failure is reported with its category; the physics flag reaches plan()."""
    from types import SimpleNamespace

    from handsym import Hand

    seen = {}

    class FakePlan:
        reachable = True
        explanation = "decision: ...\nphysics: dropped along -z after 0.4 s"

        def __init__(self, checks=None, feasible=True, verified=True):
            self.checks = checks
            self._statics = SimpleNamespace(feasible=feasible, verdict="too heavy: ring 31 N")
            self.verified = verified
            self.physics = SimpleNamespace()

        @property
        def statics(self):
            return self._statics

    def fake(plan_obj):
        def plan(hand, obj, task, *, place_wrist=True, verify=True, **a):
            seen["verify"] = verify
            return plan_obj
        return plan

    def gate(p):
        seen["gated"] = seen.get("gated", 0) + 1
        return p

    monkeypatch.setattr("handsym.population.studies._physics_gate", gate)

    cases = [
        (FakePlan(), True, ""),
        (FakePlan(checks={"collision": SimpleNamespace(ok=False, reason="the palm enters "
                                                       "the mug by 3 mm")}),
         False, "collision: the palm enters the mug by 3 mm"),
        (FakePlan(checks=[SimpleNamespace(name="pads", passed=True)]), True, ""),
        (FakePlan(feasible=False), False, "too weak: too heavy: ring 31 N"),
        (FakePlan(verified=False), False, "drops the object: physics: dropped along -z"),
    ]
    for plan_obj, ok, why in cases:
        monkeypatch.setattr("handsym.grasp.plan", fake(plan_obj))
        got = grasp_outcome(Hand(), None, "drink")
        assert got[0] is ok and got[1].startswith(why), got
    assert seen["verify"] is False  # plan() never runs physics itself: the gate comes last
    gated = seen["gated"]
    monkeypatch.setattr("handsym.grasp.plan", fake(FakePlan(verified=False)))
    assert grasp_outcome(Hand(), None, "drink", physics=False) == (True, "")
    monkeypatch.setattr("handsym.grasp.plan", fake(FakePlan(feasible=False)))
    grasp_outcome(Hand(), None, "drink")
    assert seen["gated"] == gated  # no physics for a grasp that already failed statics

    # a drop whose grasp lists other ways (a wrap's obliquities): the planner's own gate's
    # verdict (plan() with verify), as plan() and `handsym grasp --simulate` give it
    first, second = FakePlan(verified=False), FakePlan(verified=True)
    first.variant = "oblique_deg = 30°"
    asked = []

    def planner(hand, obj, task, *, place_wrist=True, verify=True, **a):
        asked.append(verify)
        return second if verify else first

    monkeypatch.setattr("handsym.grasp.plan", planner)
    assert grasp_outcome(Hand(), None, "move") == (True, "")
    assert asked == [False, True]
    second.verified = False
    assert grasp_outcome(Hand(), None, "move")[1].startswith("drops the object")
    first.variant = ""  # no other way: the first verdict stands, no second plan
    asked.clear()
    assert grasp_outcome(Hand(), None, "move")[1].startswith("drops the object")
    assert asked == [False]
