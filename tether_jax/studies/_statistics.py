"""Monte-Carlo estimates: proportions with Wilson intervals and their convergence."""

from __future__ import annotations

import numpy as np

Z95 = 1.959963984540054
"""Two-sided 95% standard-normal quantile."""


def wilson_interval(k, n, z: float = Z95):
    """Wilson score interval of a binomial proportion ``k / n``.

    Unlike the normal approximation it stays inside [0, 1] and is informative at
    ``k = 0`` (the upper end is about ``z^2 / n``).

    Args:
        k: successes (array-like), ``0 <= k <= n``.
        n: trials (array-like), ``n >= 1``.
        z: standard-normal quantile (default: 95% two-sided).

    Returns:
        ``(estimate, low, high)`` as float arrays.

    Example:
        >>> p, lo, hi = wilson_interval(0, 1000)
        >>> float(p), round(float(hi), 5)
        (0.0, 0.00383)
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n):
        raise ValueError("`wilson_interval` needs 0 <= k <= n and n >= 1.")
    p = k / n
    den = 1.0 + z**2 / n
    centre = (p + z**2 / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return p, np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


def running_proportion(flags, ns=None, z: float = Z95):
    """The estimate of ``P(flag)`` from the first ``n`` members, for each ``n`` in ``ns``.

    Args:
        flags: boolean array, one per member, in sampling order.
        ns: sample counts (default about 60 log-spaced counts from 10 to ``len(flags)``).
        z: standard-normal quantile of the interval.

    Returns:
        ``(ns, estimate, low, high)``.
    """
    flags = np.asarray(flags, dtype=bool)
    if flags.ndim != 1 or flags.size == 0:
        raise ValueError("`flags` must be a non-empty 1-D array.")
    if ns is None:
        lo = min(10, flags.size)
        ns = np.unique(np.geomspace(lo, flags.size, 60).round().astype(int))
    ns = np.asarray(ns, dtype=int)
    k = np.cumsum(flags)[ns - 1]
    return (ns, *wilson_interval(k, ns, z))
