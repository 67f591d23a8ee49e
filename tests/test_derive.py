"""The generated code is kept in sync with the derivation by a check, not by discipline."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from derive.pipeline import GENERATED_DIR, check, derive_all, write

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def derived():
    return derive_all(progress=lambda *a: None)


def test_generated_is_up_to_date(derived):
    assert check(derived) == []


def test_check_fails_after_a_hand_edit_of_any_generated_file(derived, tmp_path):
    out = tmp_path / "generated"
    shutil.copytree(GENERATED_DIR, out, ignore=shutil.ignore_patterns("__pycache__"))
    for rel in derived:
        path = out / rel
        original = path.read_text()
        path.write_text(original.replace("\n", "\n ", 1))  # one stray space
        problems = check(derived, out)
        assert problems and problems[0].startswith(f"stale: {rel}"), rel
        path.write_text(original)
    assert check(derived, out) == []


def test_check_names_missing_and_extra_files(derived, tmp_path):
    out = tmp_path / "generated"
    write(derived, out)
    first = sorted(derived)[0]
    (out / first).unlink()
    (out / "stray.py").write_text("x = 1\n")
    problems = check(derived, out)
    assert f"missing: {first}" in problems
    assert any("stray.py" in p for p in problems)


def test_write_deletes_files_no_longer_produced(derived, tmp_path):
    out = tmp_path / "generated"
    (out).mkdir()
    (out / "old.py").write_text("x = 1\n")
    changed = write(derived, out)
    assert "deleted old.py" in changed
    assert check(derived, out) == []


def test_cli_check_fails_in_a_fresh_process(tmp_path, derived):
    # A fresh process re-derives everything: the committed files matching the in-process
    # derivation (above) and this run flagging only the edited file shows determinism too.
    out = tmp_path / "gen"
    write(derived, out)
    victim = out / "fk.py"
    victim.write_text(victim.read_text() + "# edited\n")
    bad = subprocess.run([sys.executable, "-m", "derive", "--check", "--quiet", "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 1
    assert "stale: fk.py" in bad.stderr
    assert bad.stderr.count("stale:") == 1, bad.stderr
