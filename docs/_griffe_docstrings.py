"""Griffe extension of the tether_jax site: reads the project's docstring conventions as
Google style before mkdocstrings renders them.

- Doctest sections are titled ``Example:``, which Google style reads as an admonition of
  prose (``>>>`` lines would render as quotes, printed lists as broken links): read as the
  ``Examples:`` section, rendered as code.
- ``Args:``/``Attributes:`` entries are often written several on a line
  (``l0: initial length [m]; v0: initial rate [m/s]``): split into one entry each. Where
  continuation lines sit at the entries' indentation, Google entries would parse into wrong
  names (or crash the parser on a line that starts with ``:``): such a section is rendered
  as one paragraph instead.
- Sphinx roles (``:class:`X```, ``:func:`f```) become inline code.
"""

import re

import griffe

_EXAMPLE = re.compile(r"(?m)^(\s*)Example:[ \t]*$")
_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|obj|exc):`~?([^`]+)`")
_SECTION = re.compile(r"^(Args|Arguments|Parameters|Attributes|Other Parameters):[ \t]*$")
# one entry: ``name:``, ``a, b:``, ``name (type):``, ``*args:``
_NAMES = r"\**[A-Za-z_]\w*(?:\s*,\s*\**[A-Za-z_]\w*)*(?:\s*\([^)]*\))?:"
_ENTRY = re.compile(rf"^{_NAMES}(\s|$)")
_NEXT_ENTRY = re.compile(rf";\s+(?={_NAMES}\s)")  # "a: ... [m]; b: ..." on one line


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def normalise(text: str) -> str:
    """The docstring ``text`` (dedented) with the two conventions above rewritten."""
    text = _ROLE.sub(r"`\1`", _EXAMPLE.sub(r"\1Examples:", text))
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = _SECTION.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        j = i + 1
        while j < len(lines) and (_indent(lines[j]) > 0 or not lines[j].strip()):
            if not lines[j].strip() and (j + 1 >= len(lines) or _indent(lines[j + 1]) == 0):
                break  # a blank line that ends the section
            j += 1
        body = [ln for ln in lines[i + 1 : j] if ln.strip()]
        if body:
            base = min(_indent(ln) for ln in body)
            heads = [ln.strip() for ln in body if _indent(ln) == base]
            if not all(_ENTRY.match(h) for h in heads):
                out += [f"*{m.group(1)}:* " + " ".join(ln.strip() for ln in body)]
                i = j
                continue
        out.append(lines[i])
        for ln in lines[i + 1 : j]:  # one entry per line
            if ln.strip() and _indent(ln) == base:
                pad = " " * base
                out += [pad + part for part in _NEXT_ENTRY.split(ln.strip())]
            else:
                out.append(ln)
        i = j
    return "\n".join(out)


class ProjectDocstrings(griffe.Extension):
    """Apply :func:`normalise` to every docstring before it is parsed."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = normalise(obj.docstring.value)
