"""MkDocs hooks of the tether_jax site (``mkdocs.yml``: ``hooks``).

- The API reference pages ``api/<package>.md`` are generated from each package's
  ``__init__.py``: every name it re-exports (``from .x import name as name``, the public
  API) gets a mkdocstrings entry at its defining module, so a name added to the API is on
  the site without editing a page. A public name without a docstring is a warning, hence a
  failed ``mkdocs build --strict``.
- The notebooks (``notebooks/*.ipynb``, stored without outputs) are rendered with their
  outputs: the executed copy that ``tests/test_notebooks.py`` leaves in
  ``.cache/notebooks/`` for the same notebook source (keyed by its SHA-256), or, when
  there is none, the notebook executed here (``TETHER_JAX_DOCS_EXECUTE=0``: stored
  notebooks, no outputs).
- ``experiments/README.md`` becomes the page ``experiments/``; links between the
  repository's markdown files become links between the site's pages, and a link to a
  repository file that is no page (a script, a config) becomes its path in code.
- The nav lists every notebook, and a page added to ``docs/`` that ``mkdocs.yml`` does not
  name yet goes to the end of "User guide".
"""

from __future__ import annotations

import ast
import hashlib
import logging
import os
import re
import shutil
from pathlib import Path

try:
    from mkdocs.plugins import event_priority
except ModuleNotFoundError:  # imported by tests/test_notebooks.py without mkdocs

    def event_priority(priority):
        return lambda f: f

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / ".cache" / "notebooks"
log = logging.getLogger("mkdocs.hooks.tether_jax")

# API pages: (page, package, one-line description)
API = (
    ("tow", "tether_jax.tow", "The slosh tow: parameters, models, analysis, simulation."),
    ("tether", "tether_jax.tether", "Massive-tether deployment: bead chain, laws, deploy."),
    ("environment", "tether_jax.environment", "Gravity, frames, atmospheres, Sun, drag."),
    ("studies", "tether_jax.studies", "Sweeps, TOML configs, dispersions, statistics."),
    ("design", "tether_jax.design", "Gradient-based design of the tow and the deployment."),
)


def public_names(package: str) -> list[tuple[str, str]]:
    """``(name, defining path)`` of each name ``package/__init__.py`` re-exports, in order."""
    init = ROOT.joinpath(*package.split(".")) / "__init__.py"
    tree = ast.parse(init.read_text(encoding="utf-8"))
    names = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            for a in node.names:
                if a.asname == a.name and not a.name.startswith("_"):
                    names.append((a.name, f"{package}.{node.module}.{a.name}"))
    return names


def api_page(package: str, title: str) -> str:
    lines = [
        f"# `{package}`",
        "",
        title,
        "",
        f"::: {package}",
        "    options:",
        "      members: false",
        "      show_root_heading: false",
        "",
    ]
    for name, path in public_names(package):
        lines += [
            f"::: {path}",
            "    options:",
            "      show_root_full_path: false",
            f"      heading: {name}",
        ]
        if path in _UNPARSED:
            lines += ["      docstring_style: sphinx", "      docstring_options: {}"]
        lines.append("")
    return "\n".join(lines)


def cli_page() -> str:
    """The ``--help`` of ``tether-jax`` and of each of its commands."""
    import argparse
    import sys

    sys.path.insert(0, str(ROOT))
    from tether_jax.cli import build_parser

    lines = [
        "# Command line",
        "",
        "`tether-jax` (also `python -m tether_jax`): each command has `--help`; `--json`",
        "prints exactly one JSON object on stdout; bad input, including a size argument",
        "that does not fit in memory, exits with code 2 and a one-line message naming the",
        "argument; long runs show a progress bar on a terminal only. Generated from the",
        "parser, so it is the same text as `--help`.",
        "",
    ]

    def walk(parser, prog):
        os.environ["COLUMNS"] = "96"
        lines.extend([f"## `{prog}`", "", "```text", parser.format_help().rstrip(), "```", ""])
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, f"{prog} {name}")

    walk(build_parser(), "tether-jax")
    return "\n".join(lines)


# public objects whose docstring griffe's Google parser cannot read: rendered as plain text
# (and reported, so that a strict build fails until the docstring is fixed)
_UNPARSED: set[str] = set()
_DOCSTRING_OPTIONS = {"warn_unknown_params": False, "warn_missing_types": False,
                      "returns_multiple_items": False}  # as mkdocs.yml


def _check_docstrings() -> None:
    import griffe

    ext = griffe.load_extensions(f"{ROOT / 'docs' / '_griffe_docstrings.py'}:ProjectDocstrings")
    pkg = griffe.load("tether_jax", search_paths=[str(ROOT)], resolve_aliases=True,
                      resolve_external=False, extensions=ext)
    for _, package, _ in API:
        for name, path in public_names(package):
            try:
                obj = pkg[path.split(".", 1)[1]]
                obj = obj.final_target if obj.is_alias else obj
            except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
                log.warning("API: %s (%s) cannot be resolved", f"{package}.{name}", path)
                continue
            if not obj.docstring or not obj.docstring.value.strip():
                log.warning("API: public name %s.%s has no docstring", package, name)
                continue
            try:
                obj.docstring.parse("google", **_DOCSTRING_OPTIONS)
            except Exception as e:  # noqa: BLE001  (a griffe parser crash)
                _UNPARSED.add(path)
                log.warning("API: the docstring of %s does not parse as Google style (%s: %s)",
                            path, type(e).__name__, e)


def notebook_cache_path(src: Path) -> Path:
    """Where the executed copy of notebook ``src`` is kept (tests/test_notebooks.py writes
    it there too): ``.cache/notebooks/<name>-<SHA-256 of the source, 16 hex>.ipynb``."""
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:16]
    return CACHE / f"{src.stem}-{digest}.ipynb"


def _notebook(src: Path) -> Path:
    """The executed copy of notebook ``src`` (see the module docstring)."""
    cached = notebook_cache_path(src)
    if cached.exists() or os.environ.get("TETHER_JAX_DOCS_EXECUTE", "1") == "0":
        return cached if cached.exists() else src
    import tempfile

    import nbformat
    from nbclient import NotebookClient

    log.info("executing %s (once; cached in %s)", src.name, CACHE)
    nb = nbformat.read(src, as_version=4)
    with tempfile.TemporaryDirectory() as tmp:
        NotebookClient(nb, timeout=900, kernel_name="python3",
                       resources={"metadata": {"path": tmp}}).execute()
    CACHE.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, cached)
    return cached


def _nav_paths(nav) -> set[str]:
    paths: set[str] = set()
    for item in nav or []:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        if isinstance(value, list):
            paths |= _nav_paths(value)
        elif isinstance(value, str):
            paths.add(value)
    return paths


def _title(md: Path) -> str:
    for line in md.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip().replace("`", "")
    return md.stem.replace("_", " ")


def on_config(config, **kwargs):
    """Every notebook under "Notebooks"; a guide page in docs/ that the nav does not name
    yet goes to the end of "User guide" (so a new page or notebook is never left out)."""
    nav = config["nav"]
    listed = _nav_paths(nav)
    extra = [{_title(md): md.name} for md in sorted(Path(config["docs_dir"]).glob("*.md"))
             if md.name not in listed]
    for item in nav:
        if isinstance(item, dict) and "Notebooks" in item:
            item["Notebooks"] = [f"notebooks/{p.name}"
                                 for p in sorted((ROOT / "notebooks").glob("*.ipynb"))]
        if isinstance(item, dict) and "User guide" in item:
            item["User guide"] = item["User guide"] + extra
    return config


def on_pre_build(config, **kwargs) -> None:
    _check_docstrings()


@event_priority(100)  # before mkdocs-jupyter's on_files, which turns notebooks into pages
def on_files(files, config, **kwargs):
    from mkdocs.structure.files import File

    for page, package, title in API:
        files.append(File.generated(config, f"api/{page}.md", content=api_page(package, title)))
    files.append(File.generated(config, "api/cli.md", content=cli_page()))
    # a real file under its page's name (mkdocs-jupyter reads notebooks from src_dir/src_uri)
    stage = CACHE.parent / "site"
    (stage / "notebooks").mkdir(parents=True, exist_ok=True)
    for src in sorted((ROOT / "notebooks").glob("*.ipynb")):
        shutil.copyfile(_notebook(src), stage / "notebooks" / src.name)
        files.append(File(f"notebooks/{src.name}", src_dir=str(stage),
                          dest_dir=config["site_dir"],
                          use_directory_urls=config["use_directory_urls"]))
    files.append(File.generated(config, "experiments/README.md",
                                abs_src_path=str(ROOT / "experiments" / "README.md")))
    return files


_LINK = re.compile(r"(?<!!)\[([^\]\n]+)\]\(([^)\s]+)\)")
# pages that live outside docs/: repository path -> page on the site
_OUTSIDE = {"experiments/README.md": "experiments/README.md"}


def _relink(markdown: str, real_dir: str, site_dir: str) -> str:
    """Links between the repository's markdown files, as the site's pages: a link that
    leaves docs/ points at the page it shows (docs/x.md, experiments/README.md) or, for a
    repository file that is no page (a script, a config), becomes the path in code."""

    def fix(m: re.Match) -> str:
        text, target = m.group(1), m.group(2)
        if re.match(r"^[a-z]+:|^#|^/", target):
            return m.group(0)
        path, _, anchor = target.partition("#")
        repo = os.path.normpath(os.path.join(real_dir, path)).replace(os.sep, "/")
        if repo.startswith("docs/"):
            site = repo[5:]
        elif repo in _OUTSIDE:
            site = _OUTSIDE[repo]
        elif (ROOT / repo).exists() and not repo.startswith(".."):
            return f"{text} (`{repo}`)"
        else:
            return m.group(0)  # broken: mkdocs reports it
        rel = os.path.relpath(site, site_dir or ".").replace(os.sep, "/")
        return f"[{text}]({rel}{'#' + anchor if anchor else ''})"

    out, fenced = [], False
    for line in markdown.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        out.append(line if fenced else _LINK.sub(fix, line))
    return "\n".join(out)


def on_page_markdown(markdown, page, config, files, **kwargs):
    src = page.file.src_uri
    real = next((repo for repo, site in _OUTSIDE.items() if site == src), f"docs/{src}")
    return _relink(markdown, os.path.dirname(real), os.path.dirname(src))
