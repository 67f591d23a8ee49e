"""Forward kinematics and Jacobian speed: handsym compiled, CasADi's VM, a plain-numpy baseline.

Run standalone (``python benchmarks/bench_fk.py``, prints Markdown) or through
``benchmarks/run_all.py``. Every figure is a median over repeats, measured in this run beside
its baselines:

* **numpy baseline**: vectorised 4×4 D-H products written here from SPEC §3–4 (link matrices
  typed in again; segment lengths and base poses are the hand's numbers), checked against
  handsym before it is timed;
* **CasADi VM**: the same generated functions in CasADi's virtual machine (``backend="vm"``);
* **handsym compiled**: the default backend (``backend="compiled"``), numpy in and out.

Targets (issue #7): batch of 1e5 >= 3 M postures/s and >= 4x numpy; one whole-hand FK call
<= 3 us; one finger Jacobian <= 3 us; cold start (``import handsym; Hand()``, first FK call)
<= 1.5 s with a warm cache.
"""

from __future__ import annotations

import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from handsym import Hand, _functions  # noqa: E402

N_BATCH = 100_000
REPEAT = 7
PI2 = math.pi / 2

# SPEC §3: per finger, D-H rows (theta offset, segment index into the finger's lengths or
# None for a = 0, alpha); every d is 0.
DH = {
    "thumb": [(PI2, None, -PI2), (0, 0, PI2), (0, None, -PI2), (0, 1, PI2), (0, 2, -PI2)],
    "index": [(PI2, None, -PI2), (0, 0, 0), (0, 1, 0), (0, 2, 0)],
    "middle": [(PI2, None, -PI2), (0, 0, 0), (0, 1, 0), (0, 2, 0)],
    "ring": [(PI2, None, -PI2), (0, 0, PI2), (0, None, -PI2), (0, 1, 0), (0, 2, 0), (0, 3, 0)],
    "small": [(PI2, None, -PI2), (0, 0, PI2), (0, None, -PI2), (0, 1, 0), (0, 2, 0), (0, 3, 0)],
}


class NumpyFK:
    """Plain vectorised numpy forward kinematics: 4×4 D-H products over a batch."""

    def __init__(self, hand: Hand):
        self.fingers = []
        for finger, rows in DH.items():
            n_seg = len(hand.model.parameters[finger]) - 4
            lengths = hand.parameters(finger)[:n_seg]
            links = [(off, 0.0 if a is None else lengths[a], math.cos(al), math.sin(al))
                     for off, a, al in rows]
            self.fingers.append((list(hand.finger_joints(finger)), links,
                                 hand.base_transform(finger)))

    def fingertips(self, Q: np.ndarray) -> np.ndarray:
        """(N, 25) -> (N, 5, 3) fingertips, wrist frame (mm)."""
        Q = np.asarray(Q, dtype=float)
        out = np.empty((len(Q), 5, 3))
        for k, (joints, links, H) in enumerate(self.fingers):
            T = np.broadcast_to(H, (len(Q), 4, 4))
            for j, (off, a, ca, sa) in zip(joints, links):
                th = Q[:, j] + off
                ct, st = np.cos(th), np.sin(th)
                A = np.zeros((len(Q), 4, 4))
                A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -ca * st, sa * st, a * ct
                A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ca * ct, -sa * ct, a * st
                A[:, 2, 1], A[:, 2, 2], A[:, 3, 3] = sa, ca, 1.0
                T = T @ A
            out[:, k] = T[:, :3, 3]
        return out

    def jacobian(self, finger_index: int, q: np.ndarray) -> np.ndarray:
        """(25,) -> (3, n) geometric position Jacobian z_{i-1} × (p - o_{i-1})."""
        joints, links, H = self.fingers[finger_index]
        T, zs, os_ = H, [], []
        for j, (off, a, ca, sa) in zip(joints, links):
            zs.append(T[:3, 2])
            os_.append(T[:3, 3])
            th = q[j] + off
            ct, st = math.cos(th), math.sin(th)
            T = T @ np.array([[ct, -ca * st, sa * st, a * ct], [st, ca * ct, -sa * ct, a * st],
                              [0.0, sa, ca, 0.0], [0.0, 0.0, 0.0, 1.0]])
        return np.cross(np.array(zs), T[:3, 3] - np.array(os_)).T


def per_call(fn, number: int, repeat: int = REPEAT) -> float:
    """Median seconds per call of ``fn()``."""
    times = timeit.repeat(fn, number=number, repeat=repeat)
    return statistics.median(times) / number


def cold_start(backend: str, runs: int = 5) -> tuple[float, float]:
    """Median seconds of ``import handsym; Hand(); first FK call`` inside a fresh process, and
    the median wall time of the whole process (interpreter start included)."""
    code = ("import time; t0 = time.perf_counter(); import handsym; "
            f"h = handsym.Hand(backend={backend!r}); h.fingertips(h.neutral_posture); "
            "print(time.perf_counter() - t0)")
    inner, wall = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, cwd=ROOT)
        wall.append(time.perf_counter() - t0)
        inner.append(float(out.stdout.split()[-1]))
    return statistics.median(inner), statistics.median(wall)


def derivation_time() -> float:
    """Seconds of ``python -m derive --out <tmp>`` (one run: it is the heavy one)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--out", tmp, "--quiet"], check=True,
                       cwd=ROOT, capture_output=True)
        return time.perf_counter() - t0


def measure(derive: bool = True) -> dict:
    hc = Hand(backend="compiled")
    hv = Hand(backend="vm")
    base = NumpyFK(hc)
    rng = np.random.default_rng(0)
    Q = hc.random_postures(N_BATCH, rng)
    q = Q[0].copy()
    p = hc.model.all_parameters
    np.testing.assert_allclose(base.fingertips(Q[:1000]), hc.fingertips(Q[:1000]), atol=1e-9)
    np.testing.assert_allclose(base.jacobian(1, q), hc.jacobian("index", q), atol=1e-9)
    np.testing.assert_allclose(hv.fingertips(Q[:1000]), hc.fingertips(Q[:1000]), atol=1e-12)

    r = {}
    # batch throughput, numpy in and out (postures/s)
    f_tips = _functions.evaluator("hand_fingertips", "compiled")
    r["batch_compiled"] = N_BATCH / per_call(lambda: hc.fingertips(Q), 1)
    nthreads = f_tips._nthreads
    f_tips._nthreads = 1
    r["batch_compiled_1thread"] = N_BATCH / per_call(lambda: hc.fingertips(Q), 1)
    f_tips._nthreads = nthreads
    r["threads"] = nthreads
    r["batch_vm"] = N_BATCH / per_call(lambda: hv.fingertips(Q), 1, repeat=3)
    r["batch_numpy"] = N_BATCH / per_call(lambda: base.fingertips(Q), 1, repeat=5)

    # one whole-hand FK call (s)
    r["single_compiled"] = per_call(lambda: hc.fingertips(q), 20000)
    r["single_evaluate"] = per_call(lambda: _functions.evaluate("hand_fingertips", q, p,
                                                                backend="compiled"), 20000)
    r["single_vm"] = per_call(lambda: hv.fingertips(q), 2000)
    r["single_numpy"] = per_call(lambda: base.fingertips(q[None]), 500)

    # one finger Jacobian (s)
    qi = q[list(hc.finger_joints("index"))].copy()
    pi = hc.parameters("index")
    r["jac_compiled"] = per_call(lambda: hc.jacobian("index", q), 20000)
    r["jac_evaluate"] = per_call(lambda: _functions.evaluate("index_jacobian", qi, pi,
                                                             backend="compiled"), 20000)
    r["jac_vm"] = per_call(lambda: hv.jacobian("index", q), 2000)
    r["jac_numpy"] = per_call(lambda: base.jacobian(1, q), 2000)

    # where a single call's time goes: the C code itself, the bare ctypes call, the layers
    r["c_per_posture"] = 1.0 / r["batch_compiled_1thread"]
    one = f_tips._one  # the single-point C entry: numpy objects in, data pointers read in C
    out = np.empty((5, 3))
    r["ctypes_call"] = per_call(lambda: one(id(q), id(p), id(out)), 20000)
    r["as_postures"] = per_call(lambda: _validate(q), 20000)

    r["cold_compiled"], r["cold_compiled_wall"] = cold_start("compiled")
    r["cold_vm"], r["cold_vm_wall"] = cold_start("vm")
    r["derive"] = derivation_time() if derive else float("nan")
    return r


def _validate(q):
    from handsym.hand import as_postures

    return as_postures(q)


def _us(s):
    return f"{s * 1e6:.2f} µs"


def _mps(x):
    return f"{x / 1e6:.2f} M/s"


def _ok(flag):
    return "met" if flag else "**not met**"


def report(r: dict) -> str:
    lines = [
        "## Forward kinematics (bench_fk.py)",
        "",
        "Medians; numpy in and out; all columns measured in the same run. *numpy baseline*: "
        "vectorised 4×4 D-H products written in the benchmark from SPEC §3–4 (checked "
        "against handsym to 1e-9 mm first). *CasADi VM*: `Hand(backend=\"vm\")`. "
        "*handsym compiled*: `Hand(backend=\"compiled\")` (the default `\"auto\"` when a C "
        f"compiler works), batches split over {r['threads']} threads.",
        "",
        "| measurement | handsym compiled | CasADi VM | numpy baseline | target | |",
        "|---|---|---|---|---|---|",
        f"| whole-hand FK, batch of {N_BATCH:.0e} (`hand.fingertips(Q)`) | "
        f"{_mps(r['batch_compiled'])} | {_mps(r['batch_vm'])} | {_mps(r['batch_numpy'])} | "
        f"≥ 3 M/s and ≥ 4× numpy ({r['batch_compiled'] / r['batch_numpy']:.1f}×) | "
        f"{_ok(r['batch_compiled'] >= 3e6 and r['batch_compiled'] >= 4 * r['batch_numpy'])} |",
        f"| same, one thread | {_mps(r['batch_compiled_1thread'])} | | | | |",
        f"| one whole-hand FK call, `hand.fingertips(q)` | {_us(r['single_compiled'])} | "
        f"{_us(r['single_vm'])} | {_us(r['single_numpy'])} | ≤ 3 µs | "
        f"{_ok(r['single_compiled'] <= 3e-6)} |",
        f"| same, `_functions.evaluate(\"hand_fingertips\", q, p)` | "
        f"{_us(r['single_evaluate'])} | | | ≤ 3 µs | {_ok(r['single_evaluate'] <= 3e-6)} |",
        f"| one index Jacobian, `hand.jacobian(\"index\", q)` | {_us(r['jac_compiled'])} | "
        f"{_us(r['jac_vm'])} | {_us(r['jac_numpy'])} | ≤ 3 µs | "
        f"{_ok(r['jac_compiled'] <= 3e-6)} |",
        f"| same, `_functions.evaluate(\"index_jacobian\", q, p)` | {_us(r['jac_evaluate'])} | "
        f"| | ≤ 3 µs | {_ok(r['jac_evaluate'] <= 3e-6)} |",
        f"| cold start: `import handsym; Hand()`, first FK call (warm cache) | "
        f"{r['cold_compiled']:.2f} s | {r['cold_vm']:.2f} s | | ≤ 1.5 s | "
        f"{_ok(r['cold_compiled'] <= 1.5)} |",
        f"| same, whole process incl. interpreter start | {r['cold_compiled_wall']:.2f} s | "
        f"{r['cold_vm_wall']:.2f} s | | | |",
        f"| derivation, `python -m derive --out tmp` (one run) | {r['derive']:.1f} s | | | "
        f"< 60 s | {_ok(r['derive'] < 60)} |",
        "",
        "Where one whole-hand FK call's time goes (same run):",
        "",
        "| layer | time |",
        "|---|---|",
        f"| the compiled C code for one posture (1 / single-thread batch rate) | "
        f"{_us(r['c_per_posture'])} |",
        f"| + the bare ctypes call (prepared arguments, no checks) | {_us(r['ctypes_call'])} |",
        f"| + `evaluate`: shape/dtype checks, output allocation | {_us(r['single_evaluate'])} |",
        f"| + `Hand.fingertips`: `as_postures` validation ({_us(r['as_postures'])} alone), "
        f"frame handling | {_us(r['single_compiled'])} |",
        "",
    ]
    return "\n".join(lines)


def run(derive: bool = True) -> str:
    return report(measure(derive=derive))


if __name__ == "__main__":
    print(run(derive="--no-derive" not in sys.argv))
    if os.environ.get("OPENBLAS_CORETYPE"):
        print(f"(OPENBLAS_CORETYPE={os.environ['OPENBLAS_CORETYPE']} was set)")
