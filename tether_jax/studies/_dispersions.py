"""Parameter grids and random dispersions for sweeps.

:func:`grid` builds the cartesian product of named values; :func:`draw` samples named
distributions (:class:`Uniform`, :class:`Normal`, :class:`TruncatedNormal`,
:class:`LogNormal`, :class:`Fixed`). Both return ``{name: 1-D array}`` columns of one
length, ready for :func:`tether_jax.studies.stack_members` or as a dict batch.

Each name draws from its own key, ``jr.fold_in(key, crc32(name))``: adding or removing
one dispersed parameter leaves the samples of the others unchanged.
"""

from __future__ import annotations

import abc
import zlib
from collections.abc import Mapping
from typing import Any

import equinox as eqx
import jax.numpy as jnp
import jax.random as jr
import numpy as np
from jaxtyping import Array, Float, PRNGKeyArray


class AbstractDistribution(eqx.Module):
    """A scalar distribution that can be sampled with a key."""

    @abc.abstractmethod
    def sample(self, key: PRNGKeyArray, num: int) -> Float[Array, " num"]:
        """``num`` independent samples."""


class Uniform(AbstractDistribution):
    """Uniform on ``[low, high)``."""

    low: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    high: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def sample(self, key, num):
        return jr.uniform(key, (num,), minval=self.low, maxval=self.high, dtype=float)


class Normal(AbstractDistribution):
    """Normal with mean ``mean`` and standard deviation ``std``."""

    mean: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    std: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def sample(self, key, num):
        return self.mean + self.std * jr.normal(key, (num,), dtype=float)


class TruncatedNormal(AbstractDistribution):
    """Normal(``mean``, ``std``) conditioned on ``low <= x <= high``."""

    mean: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    std: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    low: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    high: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def sample(self, key, num):
        lo = (self.low - self.mean) / self.std
        hi = (self.high - self.mean) / self.std
        z = jr.truncated_normal(key, lo, hi, (num,), dtype=float)
        return jnp.clip(self.mean + self.std * z, self.low, self.high)


class LogNormal(AbstractDistribution):
    """``exp(N(mu, sigma))``: ``mu`` and ``sigma`` are those of ``log x``."""

    mu: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    sigma: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def sample(self, key, num):
        return jnp.exp(self.mu + self.sigma * jr.normal(key, (num,), dtype=float))


class Fixed(AbstractDistribution):
    """Always ``value``."""

    value: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def sample(self, key, num):
        del key
        return jnp.full((num,), self.value, dtype=float)


DISTRIBUTIONS: dict[str, tuple[type[AbstractDistribution], tuple[str, ...]]] = {
    "uniform": (Uniform, ("low", "high")),
    "normal": (Normal, ("mean", "std")),
    "truncated_normal": (TruncatedNormal, ("mean", "std", "low", "high")),
    "lognormal": (LogNormal, ("mu", "sigma")),
    "fixed": (Fixed, ("value",)),
}
"""Distribution names accepted by :func:`distribution_from_dict`, with their fields."""


def _name_key(key: PRNGKeyArray, name: str) -> PRNGKeyArray:
    return jr.fold_in(key, zlib.crc32(name.encode()) & 0x7FFFFFFF)


def draw(
    distributions: Mapping[str, AbstractDistribution], num: int, *, key: PRNGKeyArray
) -> dict[str, Float[Array, " num"]]:
    """Draw ``num`` samples of every named distribution.

    Args:
        distributions: ``{name: distribution}``.
        num: samples per name (the number of sweep members).
        key: JAX PRNG key; name ``k`` uses ``jr.fold_in(key, crc32(k))``.

    Returns:
        ``{name: array of shape (num,)}`` in the order of ``distributions``.

    Example:
        >>> import jax.random as jr
        >>> cols = draw({"m3": Uniform(0.0, 1000.0), "x3": Fixed(-1.0)}, 4, key=jr.key(0))
        >>> cols["m3"].shape, float(cols["x3"][0])
        ((4,), -1.0)
    """
    if not isinstance(num, int | np.integer) or isinstance(num, bool) or num < 1:
        raise ValueError(f"`num` must be a positive integer, got {num!r}.")
    out = {}
    for name, dist in distributions.items():
        if not isinstance(dist, AbstractDistribution):
            raise ValueError(f"`distributions[{name!r}]` is not a distribution: {dist!r}.")
        out[name] = dist.sample(_name_key(key, name), int(num))
    return out


def grid(axes: Mapping[str, Any]) -> dict[str, Float[Array, " n"]]:
    """Cartesian product of named 1-D value lists, first name varying slowest.

    Args:
        axes: ``{name: values}``; each ``values`` is a non-empty 1-D sequence.

    Returns:
        ``{name: array of shape (prod of lengths,)}``.

    Example:
        >>> g = grid({"l1": [100.0, 200.0], "F": [1.0, 2.0, 3.0]})
        >>> g["l1"].tolist(), g["F"].tolist()
        ([100.0, 100.0, 100.0, 200.0, 200.0, 200.0], [1.0, 2.0, 3.0, 1.0, 2.0, 3.0])
    """
    if not axes:
        raise ValueError("`axes` is empty; a grid needs at least one named axis.")
    values = []
    for name, v in axes.items():
        a = np.asarray(v, dtype=float)
        if a.ndim != 1 or a.shape[0] == 0:
            raise ValueError(
                f"grid axis {name!r} must be a non-empty 1-D list, got shape {a.shape}."
            )
        values.append(a)
    mesh = np.meshgrid(*values, indexing="ij")
    return {name: jnp.asarray(m.ravel()) for name, m in zip(axes, mesh, strict=True)}


def _number(spec: Mapping[str, Any], field: str, where: str) -> float:
    if field not in spec:
        raise ValueError(f"{where}.{field} is missing")
    v = spec[field]
    if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
        raise ValueError(f"{where}.{field} must be a finite number, got {v!r}")
    return float(v)


def distribution_from_dict(
    spec: Mapping[str, Any], *, where: str = "distribution"
) -> AbstractDistribution:
    """Build a distribution from ``{"dist": name, <fields>}`` with errors naming ``where``.

    Accepted: ``uniform`` (low < high), ``normal`` (std > 0), ``truncated_normal``
    (std > 0, low < high), ``lognormal`` (sigma > 0), ``fixed`` (value).

    Raises:
        ValueError: unknown ``dist``, a missing/extra/non-numeric field, or bad values;
            the message starts with ``where``.
    """
    if not isinstance(spec, Mapping):
        raise ValueError(f'{where} must be a table like {{dist = "uniform", low = 0, high = 1}}')
    kind = spec.get("dist")
    if kind not in DISTRIBUTIONS:
        raise ValueError(f"{where}.dist must be one of {sorted(DISTRIBUTIONS)}, got {kind!r}")
    cls, fields = DISTRIBUTIONS[kind]
    extra = sorted(set(spec) - {"dist", *fields})
    if extra:
        raise ValueError(
            f"{where}: unknown field(s) {extra} for dist {kind!r} (takes {list(fields)})"
        )
    vals = {f: _number(spec, f, where) for f in fields}
    for f in ("std", "sigma"):
        if f in vals and vals[f] <= 0:
            raise ValueError(f"{where}.{f} must be > 0, got {vals[f]}")
    if "low" in vals and not vals["low"] < vals["high"]:
        raise ValueError(f"{where}.low must be < {where}.high, got {vals['low']} >= {vals['high']}")
    return cls(**vals)
