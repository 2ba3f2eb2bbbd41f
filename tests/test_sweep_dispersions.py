"""Grids and dispersions: ordering, moments, bounds, keys, validation messages."""

import jax.numpy as jnp
import jax.random as jr
import numpy as np
import pytest
from scipy import stats

from tether_jax.studies import (
    Fixed,
    LogNormal,
    Normal,
    TruncatedNormal,
    Uniform,
    distribution_from_dict,
    draw,
    grid,
)

N = 20_000
# Monte-Carlo tolerance: 5 standard errors of a mean of N samples with unit variance.
SE5 = 5.0 / np.sqrt(N)


def test_grid_is_cartesian_first_axis_slowest():
    g = grid({"a": [1.0, 2.0], "b": [10.0, 20.0, 30.0]})
    assert g["a"].tolist() == [1, 1, 1, 2, 2, 2]
    assert g["b"].tolist() == [10, 20, 30, 10, 20, 30]
    assert g["a"].dtype == jnp.float64
    with pytest.raises(ValueError, match="grid axis 'b'"):
        grid({"a": [1.0], "b": []})
    with pytest.raises(ValueError, match="empty"):
        grid({})


def test_moments_and_bounds():
    cols = draw(
        {
            "u": Uniform(2.0, 4.0),
            "n": Normal(1.0, 3.0),
            "t": TruncatedNormal(0.0, 1.0, -0.5, 2.0),
            "l": LogNormal(0.5, 0.25),
            "f": Fixed(-1.0),
        },
        N,
        key=jr.key(1),
    )
    u, n, t, l, f = (np.asarray(cols[k]) for k in "untlf")
    assert all(c.shape == (N,) and c.dtype == np.float64 for c in (u, n, t, l, f))
    assert u.min() >= 2.0 and u.max() < 4.0 and abs(u.mean() - 3.0) < SE5 * (2 / np.sqrt(12))
    assert abs(n.mean() - 1.0) < SE5 * 3.0 and abs(n.std() / 3.0 - 1.0) < 0.03
    ref = stats.truncnorm(-0.5, 2.0)
    assert t.min() >= -0.5 and t.max() <= 2.0 and abs(t.mean() - ref.mean()) < SE5 * ref.std()
    assert abs(np.log(l).mean() - 0.5) < SE5 * 0.25 and abs(np.log(l).std() / 0.25 - 1) < 0.03
    assert np.all(f == -1.0)
    # Kolmogorov-Smirnov against the exact distributions
    assert stats.kstest(t, ref.cdf).pvalue > 1e-3
    assert stats.kstest(u, stats.uniform(2.0, 2.0).cdf).pvalue > 1e-3


def test_keys_reproducible_and_names_independent():
    a = draw({"x": Normal(0.0, 1.0), "y": Uniform(0.0, 1.0)}, 5, key=jr.key(7))
    b = draw({"y": Uniform(0.0, 1.0)}, 5, key=jr.key(7))
    c = draw({"x": Normal(0.0, 1.0), "y": Uniform(0.0, 1.0)}, 5, key=jr.key(8))
    np.testing.assert_array_equal(a["y"], b["y"])  # adding x does not change y
    assert not np.allclose(a["x"], a["y"]) and not np.allclose(a["x"], c["x"])
    with pytest.raises(TypeError):
        draw({"x": Fixed(1.0)}, 5, jr.key(0))  # key is keyword-only


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"dist": "gamma"}, r"p\.dist must be one of"),
        ({"low": 1.0}, r"p\.dist must be one of"),
        ({"dist": "uniform", "low": 1.0}, r"p\.high is missing"),
        ({"dist": "uniform", "low": 1.0, "high": 0.5}, r"p\.low must be < p\.high"),
        ({"dist": "normal", "mean": 0.0, "std": -1.0}, r"p\.std must be > 0"),
        ({"dist": "normal", "mean": "a", "std": 1.0}, r"p\.mean must be a finite number"),
        ({"dist": "lognormal", "mu": 0.0, "sigma": 0.0}, r"p\.sigma must be > 0"),
        ({"dist": "fixed", "value": 1.0, "std": 2.0}, r"p: unknown field\(s\) \['std'\]"),
        ([1, 2], "p must be a table"),
    ],
)
def test_distribution_from_dict_errors_name_the_key(spec, match):
    with pytest.raises(ValueError, match=match):
        distribution_from_dict(spec, where="p")


def test_distribution_from_dict_builds():
    d = distribution_from_dict(
        {"dist": "truncated_normal", "mean": 1, "std": 2, "low": 0, "high": 3}
    )
    assert isinstance(d, TruncatedNormal) and float(d.high) == 3.0
