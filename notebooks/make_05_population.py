"""Write notebooks/05_population.ipynb, executed: populations of hands.

Run: ``python notebooks/make_05_population.py``
"""

from nbbuild import code, figure, md, write

md("""
# Populations of hands: who can grasp it? (issue 16)

The thesis's parametric hand "permits the simulation of almost all the population" (Sections
3.7, 5.5): every bone length follows from the hand length HL and breadth HB. The question a
product designer asks is which share of the users can grasp a product for a task, and which
hands cannot. `handsym.population` answers it:

* **distributions** of (HL, HB): a bivariate normal per sex (ANSUR II, the US Army's 2012
  survey) and their mixture, or hands measured by you (a CSV);
* **percentile hands** (5th / 50th / 95th, each dimension on its own) and the **multivariate
  boundary family** (Bittner's method; AIST's digital hand family): the centre and 8 hands on
  the boundary of the region holding 95 % of the population;
* **studies** run for every hand (here: the grasp planner's verdict, fingertip reach,
  workspace volumes) on one engine, `handsym.population.run`: this process, the machine's
  cores or a Dask cluster, the same results for the same seed.

Every cell asserts its key numbers. Lengths in mm.
""")

code("""
%matplotlib inline
import logging
import math
from concurrent.futures import ThreadPoolExecutor

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from distributed import Client, LocalCluster

from handsym.population import (
    Accommodation,
    Reach,
    WorkspaceVolume,
    accommodation,
    ansur_ii,
    run,
    supported,
    wilson,
)
from handsym.population.plotting import plot_accommodation

plt.rcParams["figure.dpi"] = 60  # small stored figures
logging.getLogger("distributed").setLevel(logging.ERROR)  # no cluster chatter in the outputs
pop = ansur_ii("mixed", share_female=0.5)
for c, w in zip(pop.components, pop.weights):
    print(f"{c.label:<7} weight {w:.2f}: HL {c.hl_mean} ± {c.hl_sd} mm, HB {c.hb_mean} ± "
          f"{c.hb_sd} mm, rho {c.rho}")
print("source:", pop.components[0].source)
print(f"mixture: mean {np.round(pop.mean, 1)} mm, SD {np.round(np.sqrt(np.diag(pop.cov)), 1)} mm,"
      f" rho {pop.cov[0, 1] / math.sqrt(pop.cov[0, 0] * pop.cov[1, 1]):.2f}")
share = pop.share_supported()
print(f"inside the supported range HL 160-220, HB 70-100 mm: {share:.1%} of the population")
assert np.allclose(pop.mean, [(181.08 + 193.28) / 2, (78.15 + 88.26) / 2])  # docs/population.md
assert 0.97 < share < 1.0
""")

md("""
## Percentile hands and the boundary family

A "5th-percentile hand" takes each dimension at its own 5th percentile; no real hand need be
both that short and that narrow, and a design that fits the 5th and the 95th hands need not
fit 90 % of the users. The boundary family instead takes the region that holds 95 % of the
(HL, HB) population — for a single normal the ellipse (x-μ)ᵀΣ⁻¹(x-μ) = χ²₂(0.95) = 5.991, for
the two-sex mixture its highest-density region — and puts 8 hands on its boundary, at the
ends of its principal axes and halfway between. The assertion checks that each boundary hand's
density contour holds 95 % of a fresh sample.
""")

code("""
percentiles = pop.percentile_hands()
family = pop.boundary_family(0.95)
print(percentiles.round(1).to_string(index=False))
print(family.round(1).to_string(index=False))
X = pop.sample(40000, rng=99)[["hl", "hb"]].to_numpy()
dens = pop.pdf(X)
inside = [(dens >= pop.pdf(np.array([hl, hb]))).mean() for hl, hb in family[["hl", "hb"]].to_numpy()[1:]]
print("share of hands inside each boundary hand's contour:", np.round(inside, 3))
assert all(abs(s - 0.95) < 0.01 for s in inside)
out = family[~supported(family.hl, family.hb)]
print("boundary hands outside the supported range (HL 160-220, HB 70-100 mm):",
      ", ".join(out.name) or "none")
# the family's short, narrow corner touches HL 160: at most a millimetre outside, simulated and flagged
assert supported(family.hl + np.sign(187 - family.hl), family.hb + np.sign(85 - family.hb)).all()
""")

md("""
## Accommodation: the mug and two mesh objects

Each hand's verdict is `handsym.population.grasp_outcome`: the planner finds a grasp that
passes its checks (penetration, joint limits, contacts on the surface), then the statics (can
the contacts hold the task's load within the fingers' strength and skin's friction?) and last
the physics check (does the object stay in the hand in MuJoCo?); the first that fails is the
reason. The studies run on a local Dask cluster of two worker processes.

* **Populations** (12 hands drawn from the mixed population, seed 5, with a Wilson 95 %
  interval): the mug's drinking grasp (the hook through the handle), the bottle moved (a
  power grasp), and the two shipped mesh objects: the mesh mug moved and the screwdriver
  turned.
* **The boundary family**: the mug and the bottle for all 9 of its hands (the designer's
  shortcut, 9 hands standing for 95 % of the users); the mesh objects for its centre and its
  4 axis ends (B1, B3, B5, B7), whose verdicts cost one to two CPU seconds per hand (the suite
  runs this notebook).
""")

code("""
hands = pop.sample(12, rng=5)
extra = family
extra_hands = pd.DataFrame({"hand": np.arange(len(extra)), "hl": extra.hl, "hb": extra.hb,
                            "group": extra.name})
population_cases = [("mug", "drink"), ("bottle", "move")]
mesh_cases = [("mug_mesh", "move"), ("screwdriver", "turn")]
results, fam_results = {}, {}
# the eight runs submitted together (one thread each waits on the shared client), so that
# neither worker idles while another run's last chunk finishes
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                       dashboard_address=":0", env={"HANDSYM_NUM_THREADS": "1"})
with cluster, Client(cluster) as client, ThreadPoolExecutor(8) as pool:
    jobs = {}
    for obj, task in population_cases + mesh_cases:
        study = Accommodation(obj, task)
        few = extra_hands if (obj, task) in population_cases else \
            extra_hands[extra_hands.group.isin(["centre", "B1", "B3", "B5", "B7"])]
        jobs[obj] = (pool.submit(run, study, hands, seed=5, client=client, chunk_size=3,
                                 progress=False),
                     pool.submit(run, study, few, client=client, chunk_size=1, progress=False))
    for obj, (pop_job, fam_job) in jobs.items():
        results[obj], fam_results[obj] = pop_job.result(), fam_job.result()


def before_physics(table):  # passed the checks and the statics (held or dropped in MuJoCo)
    return table.ok | (table.reason == "drops the object")


rows = []
for obj, task in population_cases + mesh_cases:
    fam = fam_results[obj]
    is_p = fam.group.str.startswith("P")
    row = dict.fromkeys(["hands", "pass checks + statics", "accommodated", "95 % CI",
                         "failures by reason"], "–")
    row.update(object=obj, task=task)
    if obj in results:
        a = accommodation(results[obj])
        row.update({"hands": a.n, "pass checks + statics": f"{before_physics(results[obj]).mean():.0%}",
                    "accommodated": f"{a.share:.1%}", "95 % CI": f"{a.ci[0]:.1%}-{a.ci[1]:.1%}",
                    "failures by reason": ", ".join(f"{r} {c}" for r, c in a.reasons.items()) or "none"})
        assert a.ci[0] <= a.share <= a.ci[1] and a.ci == wilson(a.ok, a.n)
        assert sum(a.reasons.values()) == a.n - a.ok
    row.update({"family grasping": f"{int(fam.ok[~is_p].sum())}/{int((~is_p).sum())}",
                "family past statics": f"{int(before_physics(fam)[~is_p].sum())}/{int((~is_p).sum())}",
                "family reasons": ", ".join(f"{r} {c}" for r, c in fam.reason[~is_p & ~fam.ok].value_counts().items()) or "none"})
    rows.append(row)
summary = pd.DataFrame(rows).set_index(["object", "task"])
summary.T
""")

figure("""
fig, axes = plt.subplots(2, 2, figsize=(11, 9))
for ax, (obj, task) in zip(axes.flat, population_cases + mesh_cases):
    fam = fam_results[obj].rename(columns={"group": "name"})
    plot_accommodation(results[obj], fam[~fam.name.str.startswith("P")], ax=ax,
                       title=f"{obj} / {task}: {results[obj].ok.mean():.0%} of {len(hands)} hands")
    ax.scatter(percentiles.hl, percentiles.hb, marker="D", c="none", edgecolors="b", s=50)
fig.tight_layout()
by_sex = {obj: {g: f"{a.share:.0%}" for g, a in accommodation(results[obj], by="group").items()}
          for obj, _ in population_cases + mesh_cases}
print("by sex:", by_sex)
for obj, _ in mesh_cases:
    f = fam_results[obj]
    print(obj, dict(zip(f.group, np.where(f.ok, "grasps", f.reason))))
""")

md("""
## Reach and workspace across the boundary family

Reach: three buttons of a panel, fixed in the wrist frame (a 190 × 90 mm hand's relaxed index,
thumb and small fingertips moved 10-20 mm away from the palm): which hands reach all three?
Workspace: each finger's fingertip volume and the thumb-opposition volumes (the thumb's
envelope ∩ each finger's) by Sobol-sampled postures on a 4 mm voxel grid (2¹⁴ postures per
finger here: a coarse, fast setting that underestimates the volumes by some 10-20 %;
docs/population.md gives the convergence).
""")

code("""
from handsym import Hand

h = Hand()
tips = h.fingertips(h.neutral_posture)
panel = (("index", tuple(tips[1] + [0, 10, -20])), ("thumb", tuple(tips[0] + [0, 10, -10])),
         ("small", tuple(tips[4] + [0, 15, 0])))
fam_hands = extra_hands[extra_hands.group.isin(family.name)].reset_index(drop=True)
reach = run(Reach(panel), fam_hands, workers=0, progress=False)
vol = run(WorkspaceVolume(log2_postures=14, voxel=4.0), fam_hands, seed=1, workers=0,
          progress=False)
table = reach[["group", "hl", "hb", "ok", "reached", "worst_mm"]].copy()
for col in ("index", "thumb", "thumb_index", "thumb_small"):
    table[f"{col} (cm³)"] = vol[f"{col}_mm3"] / 1e3
print(table.round(1).to_string(index=False))
longest, shortest = fam_hands.hl.idxmax(), fam_hands.hl.idxmin()
assert reach.reached[longest] >= reach.reached[shortest] + 2  # long fingers reach the panel
assert (vol.thumb_index_mm3 <= np.minimum(vol.thumb_mm3, vol.index_mm3)).all()
assert vol.index_mm3[longest] > vol.index_mm3[shortest]  # the longest hand's index sweeps more than the shortest's
""")

md("""
## Closing note

* The tables above are today's verdicts of main's planner (body checks, statics, MuJoCo);
  they are recomputed on every run. At this notebook's last run every sampled hand moved the
  bottle and turned the screwdriver, 8 of 12 moved the mesh mug (the other 4 too weak for its
  load: the contacts cannot balance it within the fingers' strength), and none drank from the
  mug by its handle (too weak: the hook's contacts on the ring-shaped handle all push through
  its axis, so nothing but friction resists the mug's turn about it; docs/holding.md). The
  bottle and the mesh mug were held by none until the wrap became oblique (the hand turned
  30° about the palm's normal, so that the thumb closes round the far side; before, the
  fingers covered about 125° of the bottle and the squeeze pushed it out of the open side);
  the screwdriver by 2 of the 5 family hands until the mesh's signed distance was exact. These
  are findings about today's grasps (issues 12-13), not about the population: as the grasps
  improve, the shares, the reasons and the failing family members will follow. (An earlier
  run, before the body checks, found the bottle's statics failing for the shortest hands
  only, HL ≤ 176 mm: the kind of size limit this study exists to find.)
* 12 hands give an interval of 24 points even at 0 % or 100 %; `handsym population mug --task
  drink --n 2000` narrows it to 0.2 points (Wilson, 0/2000: 0-0.19 %).
* The ANSUR II statistics are computed from the survey's public data (4082 men, 1986 women;
  `scripts/ansur_ii_hands.py`, docs/population.md); fit your own measured hands with
  `Population.fit(read_hands("hands.csv"))`.
""")



def main() -> None:
    write("05_population.ipynb")


if __name__ == "__main__":
    main()
