"""Shared wording of range checks (parameters and command-line values)."""


def format_range(lo: float | None, lo_open: bool, hi: float | None) -> str:
    """``"(0, inf)"``-style text for the allowed range of a value."""
    left = "(-inf" if lo is None else f"{'(' if lo_open else '['}{lo:g}"
    right = "inf)" if hi is None else f"{hi:g}]"
    return f"{left}, {right}"
