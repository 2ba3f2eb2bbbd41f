"""The member axis: building a batch, naming its leaves, and reading members back out of
a sweep dataset (failed members, grid view)."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import PyTree

MEMBER = "member"
"""Name of the batch dimension of every sweep dataset."""


def _leaf_name(path) -> str:
    name = jax.tree_util.keystr(path, simple=True, separator=".")
    return name or "value"


def batch_leaves(batch: PyTree) -> tuple[dict[str, np.ndarray], PyTree, Any, int]:
    """Split ``batch`` into named host arrays, the static part, the treedef and ``n``.

    Raises:
        ValueError: no array leaf, a 0-d leaf, or leading axes of different lengths.
    """
    dynamic, static = eqx.partition(batch, eqx.is_array_like)
    flat, treedef = jax.tree_util.tree_flatten_with_path(dynamic)
    if not flat:
        raise ValueError("`batch` has no array leaves to sweep over.")
    columns: dict[str, np.ndarray] = {}
    n = None
    for path, leaf in flat:
        name = _leaf_name(path)
        arr = np.asarray(leaf)
        if arr.ndim == 0:
            raise ValueError(
                f"`batch` leaf {name!r} is a scalar; every array leaf needs a leading "
                "member axis (build the batch with `stack_members` or `jax.vmap`)."
            )
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise ValueError(
                f"`batch` leaf {name!r} has {arr.shape[0]} members along its leading axis, "
                f"others have {n}."
            )
        if name in columns:
            raise ValueError(f"`batch` has two leaves named {name!r}.")
        columns[name] = arr
    assert n is not None
    if n == 0:
        raise ValueError("`batch` has no members (leading axis of length 0).")
    return columns, static, treedef, n


def stack_members(build: Callable[..., PyTree], columns: Mapping[str, Any]) -> PyTree:
    """Build a batch by calling ``build(**scalars)`` once per member, vmapped.

    Every value in ``columns`` is a 1-D array of the same length; ``build`` receives one
    scalar of each and returns one member (e.g. ``TowParams(l1=l1, F=F)``). Leaves that
    do not depend on the columns are broadcast along the member axis.

    Example:
        >>> import jax.numpy as jnp
        >>> build = lambda a, b: {"a": a, "c": jnp.zeros(3)}
        >>> b = stack_members(build, {"a": [1.0, 2.0], "b": [0.0, 0.0]})
        >>> b["c"].shape
        (2, 3)
    """
    cols = {k: jnp.asarray(v) for k, v in columns.items()}
    sizes = {k: v.shape for k, v in cols.items()}
    if any(len(s) != 1 for s in sizes.values()) or len({s[0] for s in sizes.values()}) > 1:
        raise ValueError(f"`columns` must be 1-D arrays of one length, got shapes {sizes}.")
    return eqx.filter_vmap(lambda c: build(**c))(cols)


def failed_members(dataset) -> list[dict[str, Any]]:
    """Parameters of the members of a sweep dataset whose ``success`` is ``False``."""
    bad = np.flatnonzero(~np.asarray(dataset["success"].values, dtype=bool))
    out = []
    names = [c for c in dataset.coords if c != MEMBER and MEMBER in dataset[c].dims]
    for i in bad:
        row: dict[str, Any] = {MEMBER: int(dataset[MEMBER].values[i])}
        for c in names:
            v = np.asarray(dataset[c].values[i])
            row[c] = v.item() if v.ndim == 0 else v.tolist()
        out.append(row)
    return out


def unstack_members(dataset, names: Sequence[str] | None = None):
    """A grid sweep's dataset with ``member`` replaced by one dimension per grid axis.

    Args:
        dataset: from :func:`run_sweep` / :func:`load_sweep`.
        names: the grid coordinates; default the dataset attribute ``grid_axes``
            (written by :func:`tether_jax.studies.run_config` for a ``[grid]``).

    Returns:
        :class:`xarray.Dataset` with dimensions ``names`` (in that order) instead of
        ``member``.
    """
    if names is None:
        raw = dataset.attrs.get("grid_axes")
        if raw is None:
            raise ValueError("`names` not given and the dataset has no `grid_axes` attribute.")
        names = json.loads(raw) if isinstance(raw, str) else list(np.atleast_1d(raw))
    names = [str(n) for n in names]
    ds = dataset.reset_coords([c for c in dataset.coords if c not in (MEMBER, *names)])
    ds = ds.drop_vars(MEMBER).set_index({MEMBER: names}).unstack(MEMBER)
    return ds.transpose(*names, ...)
