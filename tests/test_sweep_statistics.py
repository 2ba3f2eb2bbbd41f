"""Wilson intervals and running proportions of Monte-Carlo flags."""

import numpy as np
import pytest
from scipy import stats

from tether_jax.studies import running_proportion, wilson_interval


def test_wilson_interval_known_values():
    # k = 0: the upper end solves n p = z^2 (1 - p): z^2 / (n + z^2)
    z = stats.norm.ppf(0.975)
    p, lo, hi = wilson_interval(0, 1000)
    assert p == 0.0 and abs(lo) < 1e-15 and np.isclose(hi, z**2 / (1000 + z**2), rtol=1e-12)
    # symmetric about 1/2 at k = n/2, and the textbook value for 50/100: [0.4038, 0.5962]
    p, lo, hi = wilson_interval(50, 100)
    assert np.isclose(lo + hi, 1.0) and np.allclose([lo, hi], [0.40383, 0.59617], atol=1e-5)
    with pytest.raises(ValueError):
        wilson_interval(5, 3)


def test_wilson_interval_covers_the_truth():
    rng = np.random.default_rng(0)
    n, p_true = 200, 0.1
    k = rng.binomial(n, p_true, size=4000)
    _, lo, hi = wilson_interval(k, np.full_like(k, n))
    coverage = np.mean((lo <= p_true) & (p_true <= hi))
    assert 0.93 < coverage < 0.97  # nominal 95%; 4000 trials give +-0.7% (2 sigma)


def test_running_proportion():
    flags = np.array([True, False, False, True] * 25)
    ns, p, lo, hi = running_proportion(flags, ns=[4, 8, 100])
    assert ns.tolist() == [4, 8, 100] and np.allclose(p, 0.5)
    assert np.all(np.diff(hi - lo) < 0)  # narrows with n
    ns, p, *_ = running_proportion(flags)
    assert ns[0] == 10 and ns[-1] == 100 and np.all(np.diff(ns) > 0)
    assert p[-1] == 0.5
