"""The compiled backend's cache: key, one compile per key across processes, pruning, and a
damaged library compiled again once before the VM takes over."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from handsym import Hand, _functions, backend, backend_cache

ROOT = Path(__file__).resolve().parent.parent
MODULE = "fk"



def test_cache_key_has_the_cpu_architecture(monkeypatch):
    source, compiler = backend.module_source(MODULE), backend.find_compiler()
    key = backend.cache_key(source, compiler)
    monkeypatch.setattr(backend.platform, "machine", lambda: "riscv64")
    assert backend.cache_key(source, compiler) != key


def _fake_entry(directory: Path, key: str, age_days: float, now: float) -> None:
    for ext in (".json", ".so"):
        p = directory / f"{MODULE}-{key}{ext}"
        p.write_text("{}")
        os.utime(p, (now - age_days * 86400,) * 2)


def test_prune_keeps_the_recent_and_the_few_newest(tmp_path):
    now = time.time()
    ages = {"current": 0, "a": 1, "b": 40, "c": 50, "d": 60}
    for key, age in ages.items():
        _fake_entry(tmp_path, key, age, now)
    (tmp_path / "ik-old.json").write_text("{}")  # another module: not this module's business
    os.utime(tmp_path / "ik-old.json", (now - 90 * 86400,) * 2)
    build = tmp_path / f".build-{MODULE}-x"
    build.mkdir()
    os.utime(build, (now - 2 * 86400,) * 2)
    deleted = backend_cache.prune(tmp_path, MODULE, keep="current", now=now)
    # kept: the current key + the KEEP_PER_MODULE - 1 = 2 most recently used (a, b); c and d
    # are beyond them and older than PRUNE_AFTER_DAYS
    assert backend_cache.KEEP_PER_MODULE == 3
    assert sorted(deleted) == sorted([f"{MODULE}-c", f"{MODULE}-d", build.name])
    left = sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith("."))
    assert left == sorted(["ik-old.json"] + [f"{MODULE}-{k}{e}" for k in ("current", "a", "b")
                                              for e in (".json", ".so")])


_CHILD = """
import json, os, shutil, sys, time
from pathlib import Path
from handsym import backend
go, source = Path(sys.argv[1]), Path(sys.argv[2])

def copy_compile(module, compiler, key, directory, progress=None):
    # the compile's bookkeeping without its 8 s of CPU: a second of "compiling" (what the
    # other process must wait out), then a copy of a library compiled before
    time.sleep(1.0)
    directory.mkdir(parents=True, exist_ok=True)
    meta = json.loads(source.with_suffix(".json").read_text())
    shutil.copyfile(source, directory / f".{os.getpid()}.so")
    os.replace(directory / f".{os.getpid()}.so", directory / f"{module}-{key}.so")
    (directory / f"{module}-{key}.json").write_text(json.dumps({**meta, "key": key}))
    print(f"handsym: compiled the generated '{module}'", file=sys.stderr)

backend._compile = copy_compile
(go.parent / f"ready-{os.getpid()}").write_text("")
while not go.exists():
    time.sleep(0.01)
lib = backend.load("fk")
print(sorted(lib.functions)[0])
"""


@pytest.mark.slow
def test_two_processes_compile_a_library_once(compiled_fk, fresh_cache, tmp_path):
    go = tmp_path / "go"
    env = {**os.environ, "HANDSYM_CACHE_DIR": str(fresh_cache)}
    procs = [subprocess.Popen([sys.executable, "-c", _CHILD, str(go), str(compiled_fk.path)],
                              cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True)
             for _ in range(2)]
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("ready-*"))) < 2:  # both past their imports: the same start
        assert time.monotonic() < deadline and all(p.poll() is None for p in procs), \
            [p.communicate() for p in procs if p.poll() is not None]
        time.sleep(0.01)
    go.write_text("")
    outs = [p.communicate(timeout=600) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert outs[0][0] == outs[1][0] != ""
    compiles = sum(err.count("handsym: compiled the generated 'fk'") for _, err in outs)
    assert compiles == 1, outs
    assert len(list(fresh_cache.glob("fk-*.so"))) == 1


def test_a_damaged_library_is_compiled_again_once(copy_compile, fresh_cache, capfd,
                                                  damaged_cache, monkeypatch):
    q = Hand().random_postures(4, 0)
    want = Hand(backend="vm").fingertips(q)
    now = time.time()
    fresh_cache.mkdir()
    for key, age in (("old1", 40), ("old2", 50), ("old3", 60)):
        _fake_entry(fresh_cache, key, age, now)
    lib = backend.load(MODULE)  # compiles, then prunes beyond the 2 newest other entries
    assert len(copy_compile.calls) == 1
    assert not (fresh_cache / f"{MODULE}-old3.so").exists()
    assert (fresh_cache / f"{MODULE}-old1.so").exists()
    so = lib.path
    capfd.readouterr()

    # a truncated library (a full disk, a killed copy): compiled again, right numbers
    damaged_cache(so, 1000)
    np.testing.assert_allclose(Hand(backend="compiled").fingertips(q), want, rtol=0, atol=1e-12)
    err = capfd.readouterr().err
    assert "does not load" in err and err.count("compiled the generated 'fk'") == 1
    assert len(copy_compile.calls) == 2

    # a library that never loads: one more compile, then the VM (with its one warning)
    _functions._reset_compiled()

    def broken(*args):
        raise OSError("invalid ELF header")

    broken.cache_clear = lambda: None  # _reset_compiled() clears it

    monkeypatch.setattr(backend, "_load_cached", broken)
    with pytest.raises(backend.CompileError, match="invalid ELF header"):
        backend.load(MODULE)
    assert len(copy_compile.calls) == 3 and len(set(copy_compile.calls)) == 1
    with pytest.warns(RuntimeWarning, match="compiled backend unavailable"):
        got = Hand(backend="auto").fingertips(q)
    np.testing.assert_allclose(got, want, rtol=0, atol=0)


def test_a_read_only_cache_still_loads(tmp_path, monkeypatch):
    # as root permissions do not stop writes: a lock file that cannot be created stands in
    lib = backend.load(MODULE)  # the user's cache, compiled once
    directory, key = lib.path.parent, lib.path.stem[len(MODULE) + 1:]
    real_open = os.open

    def read_only(path, flags, *args):
        if str(path).endswith(".lock"):
            raise PermissionError(13, "Read-only file system", str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(backend.os, "open", read_only)
    _functions._reset_compiled()
    try:
        again = backend._load(MODULE, key, backend.find_compiler(), directory, None)
        assert again.path == lib.path
    finally:
        _functions._reset_compiled()
