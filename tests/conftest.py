"""Fixtures shared by the test files.

The derivation (``python -m derive``, about a minute and a half) runs once per test run, in a
fresh process: :func:`derived` is its output, shared by every test that needs it. A grasp plan
(a few seconds to half a minute each) is made once per test process: :func:`planned` is the
cache the grasp test files share, and :func:`pytest_collection_modifyitems` puts every test of
one plan in one xdist worker.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# No timing in unit tests (speed lives in benchmarks/): hypothesis's per-example deadline would
# fail a correct test on a loaded 2-core machine. Seeded examples, so a run repeats exactly.
settings.register_profile("handsym", deadline=None, derandomize=True)
settings.load_profile("handsym")

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def derived(tmp_path_factory) -> dict[str, str]:
    """Every file a fresh ``python -m derive`` process writes: {path in generated/: text}.

    A fresh process (not this one, which has imported the runtime) also shows the derivation
    does not depend on the state of the interpreter that runs it."""
    from derive.pipeline import _existing

    out = tmp_path_factory.mktemp("derive") / "generated"
    run = subprocess.run([sys.executable, "-m", "derive", "--quiet", "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True)
    if run.returncode:
        pytest.fail(f"python -m derive failed (exit {run.returncode}):\n{run.stderr[-4000:]}")
    return _existing(out)


@functools.cache
def _plan(hl: float, hb: float, obj: str, task: str):
    from handsym import Hand
    from handsym.grasp import GraspError, load_object, plan

    hand = Hand(hl=hl, hb=hb)
    try:
        return hand, plan(hand, load_object(obj), task, strict=False, verify=False)
    except GraspError as exc:  # refused before any hand is tried (every grasp would tip it)
        return hand, exc


@pytest.fixture(scope="session")
def planned():
    """``planned(obj, task, hl=190, hb=90) -> (hand, plan)``: the library object's plan for
    ``task`` by a hand of that size, ``plan(..., strict=False, verify=False)`` (a refusal is a
    plan with ``feasible=False`` and its reason; a refusal before any hand is tried, the
    GraspError), made once per test process. A test reading it is grouped with the plan's
    other tests by its parameters ``obj``, ``task`` (and ``hl``) or by its mark
    ``@pytest.mark.plan(obj, task, hl=190)``."""
    def get(obj: str, task: str, hl: float = 190.0, hb: float = 90.0):
        return _plan(float(hl), float(hb), obj, task)

    return get


def plan_group(obj: str, task: str, hl: float = 190.0) -> str:
    """The xdist group of the tests of one shared plan (:func:`planned`)."""
    return f"plan-{obj}-{task}-{float(hl):g}"


@pytest.fixture(scope="session")
def compiled_fk():
    """The compiled ``fk`` library of the user's cache (compiled there once per machine, as any
    compiled-backend test would): the source of :func:`copy_compile`'s copies."""
    from handsym import backend

    return backend.load("fk")


@pytest.fixture
def copy_compile(compiled_fk, monkeypatch):
    """``backend._compile`` replaced by a copy of :func:`compiled_fk` under the requested key,
    for the tests of the cache's bookkeeping: which key, how often, what is pruned and recompiled.
    A real compile of ``fk`` costs about 8 s of CPU; one test (the first use) still does it.
    ``copy_compile.calls`` lists the keys "compiled"."""
    import json
    import os
    import shutil

    from handsym import backend

    def fake(module, compiler, key, directory, progress=None):
        assert module == "fk", module
        fake.calls.append(key)
        directory.mkdir(parents=True, exist_ok=True)
        meta = json.loads(compiled_fk.path.with_suffix(".json").read_text())
        so_tmp, meta_tmp = directory / f".copy-{key}.so", directory / f".copy-{key}.json"
        shutil.copyfile(compiled_fk.path, so_tmp)
        meta_tmp.write_text(json.dumps({**meta, "key": key}))
        os.replace(so_tmp, directory / f"{module}-{key}.so")
        os.replace(meta_tmp, directory / f"{module}-{key}.json")
        (progress or backend._stderr)(f"handsym: compiled the generated '{module}' functions "
                                      f"(a copy, for the test) (cached in {directory})")

    fake.calls = []
    monkeypatch.setattr(backend, "_compile", fake)
    return fake


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty compiled-backend cache folder and no library loaded yet; restored afterwards."""
    from handsym import functions

    monkeypatch.setenv("HANDSYM_CACHE_DIR", str(tmp_path / "cache"))
    functions._reset_compiled()
    yield tmp_path / "cache"
    functions._reset_compiled()


@pytest.fixture
def damaged_cache(monkeypatch):
    """``damaged_cache(so, keep)``: a second cache folder beside ``so``'s holding ``so`` cut to
    ``keep`` bytes (a full disk, a killed copy) with its intact record, made the cache, no
    library loaded; returns the folder. A second folder because this process has ``so`` mapped
    (dlopen goes by the path)."""
    from handsym import functions

    def make(so, keep: int):
        other = so.parent.parent / "other"
        other.mkdir()
        (other / so.name).write_bytes(so.read_bytes()[:keep])
        record = so.with_suffix(".json")
        (other / record.name).write_bytes(record.read_bytes())
        monkeypatch.setenv("HANDSYM_CACHE_DIR", str(other))
        functions._reset_compiled()
        return other

    return make


#: The longest tests (seconds on a quiet 2-core machine, ``pytest --durations``), started
#: first: xdist hands out work in collection order, and one of these begun last is the run's
#: tail (the population notebook begun after everything else made the suite 2 minutes longer).
LONG_FIRST = {
    "tests/test_notebooks.py::test_notebook_executes[make_05_population]": 150,
    "tests/test_notebooks.py::test_notebook_executes[make_04_grasping]": 80,
    "tests/test_view.py::test_browser_shows_the_hand_and_a_slider_moves_a_fingertip": 25,
    "tests/test_notebooks.py::test_notebook_executes[make_03_workspace]": 24,
    "tests/test_cli.py::test_demo_writes_its_figures": 20,
}


def pytest_collection_modifyitems(config, items):
    """The longest tests first (:data:`LONG_FIRST`); tests that share an expensive
    per-process result run in the same xdist worker (``--dist loadgroup`` in pyproject.toml):
    a grasp plan per object × task × hand size, a finger's workspace (its envelope). Split
    across the two workers each would be computed twice."""
    items.sort(key=lambda item: -LONG_FIRST.get(item.nodeid, 0))  # stable: the rest in order
    for item in items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        mark = item.get_closest_marker("plan")
        if mark is not None:
            group = plan_group(*mark.args, **mark.kwargs)
        elif "obj" in params and "task" in params:
            group = plan_group(params["obj"], params["task"], params.get("hl", 190.0))
        elif "finger" in params and item.module.__name__.endswith("test_workspace"):
            group = f"workspace-{params['finger']}"
        elif "derived" in item.fixturenames:  # the derivation once, not once per worker
            group = "derive"
        else:
            continue
        item.add_marker(pytest.mark.xdist_group(group))
