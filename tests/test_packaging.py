"""A plain ``pip install .`` must carry every subpackage and data file (the README's quick
start installs that way, not in editable mode)."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_subpackage_is_listed():
    listed = set(_config()["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "handsym").rglob("__init__.py")}
    assert found - listed == set(), "add these to [tool.setuptools] packages"


def test_every_data_file_is_covered():
    patterns = _config()["package-data"]["handsym"]
    data = [p for p in (ROOT / "handsym" / "data").rglob("*") if p.is_file()]
    assert data
    missing = [p for p in data
               if not any(p.relative_to(ROOT / "handsym").match(pat) for pat in patterns)]
    assert missing == [], "add patterns for these to [tool.setuptools.package-data]"


def test_every_data_folder_is_listed():
    # setuptools takes a folder under handsym/ as an importable (namespace) package and warns
    # at every build that it "would be ignored" unless it is listed (its files come from
    # package-data either way)
    listed = set(_config()["packages"])
    folders = {".".join(p.relative_to(ROOT).parts) for p in (ROOT / "handsym" / "data").rglob("*")
               if p.is_dir() and p.name.isidentifier() and "__pycache__" not in p.parts}
    assert folders and folders - listed == set(), "add these to [tool.setuptools] packages"
