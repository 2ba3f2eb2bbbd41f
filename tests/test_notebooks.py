"""Every notebook runs top to bottom (small sizes), so none can rot."""

import importlib.util
import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _cache_path(path: pathlib.Path) -> pathlib.Path:
    """Where the docs site (docs/_hooks.py) looks for the executed copy of ``path``."""
    spec = importlib.util.spec_from_file_location("_docs_hooks", ROOT / "docs" / "_hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    return hooks.notebook_cache_path(path)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
    # the site renders this executed copy (no second execution in `mkdocs build`)
    cached = _cache_path(path)
    cached.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, cached)


def test_notebooks_are_stored_without_outputs():
    """The repository keeps the notebooks without outputs (README: Layout)."""
    assert len(NOTEBOOKS) == 4
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        stored = [i for i, c in enumerate(nb.cells)
                  if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count"))]
        assert not stored, f"{path.name}: cells {stored} carry outputs; clear them"
