"""Small helpers shared across the package: concrete values of possibly traced inputs and
the wording of range checks (parameters and command-line values)."""

import jax
import numpy as np


def concrete(x, dtype=None) -> np.ndarray | None:
    """``x`` as a NumPy array (of ``dtype``) when its value is known, ``None`` when it is
    traced (under ``jit``, ``vmap``, ``grad``), so that checks run on concrete input only."""
    if isinstance(x, jax.core.Tracer):
        return None
    try:
        return np.asarray(x, dtype=dtype)
    except Exception:  # abstract values of any other kind
        return None


def concrete_float(x) -> float | None:
    """``float(x)`` for a known scalar ``x``, ``None`` when it is traced or not a scalar."""
    v = concrete(x, float)
    return None if v is None or v.size != 1 else float(v.reshape(()))


def format_range(lo: float | None, lo_open: bool, hi: float | None) -> str:
    """``"(0, inf)"``-style text for the allowed range of a value."""
    left = "(-inf" if lo is None else f"{'(' if lo_open else '['}{lo:g}"
    right = "inf)" if hi is None else f"{hi:g}]"
    return f"{left}, {right}"
