"""The house rules of the package (README.md, "Layout"), checked on the source tree:

- only faces are imported across packages: a module of one top-level package
  (``tether_jax.tow``, ``.design`` ...) never imports a private module (``_x``) of another;
  the root's private modules (``tether_jax._config``, ``_xla``, ``_misc``) are shared;
- a face (``__init__.py``) re-exports its names as ``from ._x import name as name``;
- no hand-written file over 600 lines (GENERATED files are written by their generator) and
  no function over 150 lines.
"""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "tether_jax"
SOURCES = sorted(PKG.rglob("*.py"))


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    base = PKG.parent.joinpath(*name.split("."))
    return base.with_suffix(".py").exists() or (base / "__init__.py").exists()


def _imports(path: Path):
    """``(line, absolute target)`` of every ``tether_jax`` import in ``path``: the module
    named, or the submodule when a name imported from it is one."""
    here = _module(path).split(".")
    if path.name != "__init__.py":
        here = here[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("tether_jax"):
                continue
            subs = [f"{target}.{a.name}" for a in node.names if _is_module(f"{target}.{a.name}")]
            for t in subs or [target]:
                yield node.lineno, t
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("tether_jax"):
                    yield node.lineno, a.name


def _generated(path: Path) -> bool:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return "GENERATED, do not edit" in doc.split("\n", 1)[0]


def test_no_private_module_across_packages():
    bad = []
    for path in SOURCES:
        mine = _module(path).split(".")[1:2]
        for line, target in _imports(path):
            parts = target.split(".")
            if parts[1:2] == mine or len(parts) == 2:  # same package, or the root's own
                continue
            if any(p.startswith("_") for p in parts[1:]):
                bad.append(f"{path.relative_to(PKG.parent)}:{line} imports {target}")
    assert not bad, "private modules imported across packages:\n" + "\n".join(bad)


def test_faces_reexport_explicitly():
    bad = []
    for path in PKG.rglob("__init__.py"):
        if path.parent.name == "cli":  # the command line's own module, no API face
            continue
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                for a in node.names:
                    if not a.name.startswith("_") and a.asname != a.name:
                        bad.append(f"{path.relative_to(PKG.parent)}: {a.name}")
    assert not bad, "face names not re-exported as `X as X`:\n" + "\n".join(bad)


@pytest.mark.parametrize("path", [p for p in SOURCES if not _generated(p)],
                         ids=lambda p: str(p.relative_to(PKG)))
def test_sizes(path):
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= 600, f"{path.name}: {text.count(chr(10))} lines (at most 600)"
    long = [f"{n.name} ({n.end_lineno - n.lineno + 1} lines)" for n in ast.walk(ast.parse(text))
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            and n.end_lineno - n.lineno + 1 > 150]
    assert not long, f"{path.name}: functions over 150 lines: {long}"


def test_generated_files_are_known():
    """The GENERATED files (exempt from the size rule) are the two lean fields."""
    assert sorted(str(p.relative_to(PKG)) for p in SOURCES if _generated(p)) == [
        "tow/planar/_lean.py", "tow/spatial/_lean.py"]
