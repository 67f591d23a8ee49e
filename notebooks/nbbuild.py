"""What the ``notebooks/make_*.py`` scripts share: collect cells, write (and run) a notebook.

A script calls :func:`md` and :func:`code` in order, then :func:`write`. ``execute=True`` runs the
notebook once (in a scratch folder) so the file carries its outputs for readers; the test suite
executes every notebook again either way.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import nbformat

CELLS: list = []
HERE = Path(__file__).resolve().parent


def md(text: str) -> None:
    CELLS.append(nbformat.v4.new_markdown_cell(text.strip("\n")))


def code(text: str) -> None:
    CELLS.append(nbformat.v4.new_code_cell(text.strip("\n")))


def write(name: str, execute: bool = False) -> Path:
    """Write ``notebooks/<name>`` from the cells collected so far; return its path."""
    for k, cell in enumerate(CELLS):  # stable ids: regenerating changes nothing needlessly
        cell["id"] = f"cell-{k:02d}"
    nb = nbformat.v4.new_notebook(cells=CELLS, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"}})
    if execute:
        import nbclient

        with tempfile.TemporaryDirectory() as tmp:  # the notebook writes no files here
            nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                    resources={"metadata": {"path": tmp}}).execute()
    out = HERE / name
    nbformat.write(nb, out)
    print(f"wrote {out}")
    return out
