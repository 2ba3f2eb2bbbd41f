"""The documentation site's helpers (docs/_hooks.py, docs/_griffe_docstrings.py): the API
pages list every re-exported public name, and the docstring conventions are read right.
The build itself (`mkdocs build --strict`) runs in .ci/run."""

import importlib
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _module(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


hooks = _module("_hooks")


@pytest.mark.parametrize("package", [p for _, p, _ in hooks.API])
def test_api_pages_list_every_public_name(package):
    names = hooks.public_names(package)
    mod = importlib.import_module(package)
    assert names and len({n for n, _ in names}) == len(names)
    for name, path in names:
        obj = getattr(mod, name)  # re-exported at runtime ...
        defining = importlib.import_module(path.rsplit(".", 1)[0])
        assert getattr(defining, name) is obj  # ... from the module the page points at
    page = hooks.api_page(package, "title")
    assert all(f"::: {path}\n" in page for _, path in names)


def test_docstring_conventions():
    g = pytest.importorskip("griffe")
    del g
    norm = _module("_griffe_docstrings").normalise
    text = norm(
        "Summary.\n\nAttributes:\n    l0: initial length [m]; v0: initial rate [m/s];\n"
        "    w0: rate, see :class:`KinematicLaw`.\n\nExample:\n    >>> 1 + 1\n    2\n"
    )
    assert "    l0: initial length [m]\n    v0: initial rate [m/s];\n" in text
    assert "`KinematicLaw`" in text and ":class:" not in text
    assert "\nExamples:\n    >>> 1 + 1" in text
    # continuation lines at the entries' indentation (one starting with ':') -> a paragraph
    text = norm("S.\n\nAttributes:\n    a: x [m]; b: y\n    [s]; c: see\n    :func:`f`.\n")
    assert "*Attributes:* a: x [m]; b: y [s]; c: see `f`." in text


def test_nav_gets_every_notebook_and_new_guide_pages(tmp_path):
    (tmp_path / "index.md").write_text("# Home\n")
    (tmp_path / "tow.md").write_text("# Tow\n")
    (tmp_path / "new_model.md").write_text("intro\n# The `new` model\n")
    nav = [{"Home": "index.md"}, {"User guide": [{"Tow": "tow.md"}]}, {"Notebooks": []}]
    config = hooks.on_config({"nav": nav, "docs_dir": str(tmp_path)})
    assert config["nav"][1]["User guide"] == [{"Tow": "tow.md"}, {"The new model": "new_model.md"}]
    notebooks = sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert config["nav"][2]["Notebooks"] == [f"notebooks/{n}" for n in notebooks]


def test_links_out_of_docs_become_site_links_or_paths():
    md = ("[a](../experiments/README.md#x) [b](sweeps.md) [c](../experiments/main_job.py) "
          "[d](https://jax.dev) ![e](img.png)\n```\n[f](../x)\n```")
    out = hooks._relink(md, "docs", "")
    assert out == ("[a](experiments/README.md#x) [b](sweeps.md) c (`experiments/main_job.py`) "
                   "[d](https://jax.dev) ![e](img.png)\n```\n[f](../x)\n```")
    # from experiments/README.md (the page experiments/README.md) into docs/
    out = hooks._relink("[g](../docs/deployment.md#experiments) [h](configs/)", "experiments",
                        "experiments")
    assert out == "[g](../deployment.md#experiments) h (`experiments/configs`)"
