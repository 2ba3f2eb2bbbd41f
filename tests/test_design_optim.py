"""The design machinery on analytic problems (no ODE solves: fast)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jaxtyping import Array

from tether_jax.design import (
    Box,
    Evaluation,
    check_design_gradient,
    check_gradient,
    evaluate_with_jacobian,
    grid_search,
    optimise,
    soft_min,
)


class Quadratic(eqx.Module):
    """min (x0 - 2)^2 + (x1 - 1)^2 s.t. x0 + x1 <= 1: KKT point (1, 0), multiplier 2."""

    target: Array

    def __call__(self, x):
        obj = jnp.sum((x - self.target) ** 2)
        return Evaluation(obj, jnp.atleast_1d(x[0] + x[1] - 1.0), jnp.asarray(True))


def test_box_round_trip_and_bounds():
    box = Box(("a", "b"), [-1.0, 0.1], [2.0, 10.0], (False, True))
    x = jnp.array([0.3, 3.0])
    np.testing.assert_allclose(box.to_physical(box.to_unconstrained(x)), x, rtol=1e-12)
    far = box.to_physical(jnp.array([-40.0, 40.0]))
    assert -1.0 <= float(far[0]) < -0.999 and 9.99 < float(far[1]) <= 10.0
    with pytest.raises(ValueError, match="lower bound"):
        Box(("a",), [1.0], [1.0], (False,))
    with pytest.raises(ValueError, match="positive lower"):
        Box(("a",), [0.0], [1.0], (True,))


def test_soft_min_is_a_close_lower_bound():
    x = jnp.array([3.0, 1.0, 1.5, 2.0])
    s = 0.01
    sm = float(soft_min(x, s))
    assert sm <= 1.0 and sm > 1.0 - s * np.log(x.size)


def test_check_gradient_detects_right_and_wrong_gradients():
    fn = lambda x: jnp.stack([jnp.sin(x[0]) * x[1], x[0] ** 3])
    gc = check_gradient(fn, jnp.array([0.7, 1.3]))
    assert gc["max_rel_error"] < 1e-7
    np.testing.assert_allclose(gc["autodiff"][1], [3 * 0.7**2, 0.0], atol=1e-12)
    # a function whose autodiff gradient is wrong (stop_gradient) is caught
    bad = lambda x: x[0] ** 2 + jax.lax.stop_gradient(x[1] ** 2)
    assert check_gradient(bad, jnp.array([0.5, 2.0]))["max_rel_error"] > 0.5


def test_design_gradient_uses_the_optimiser_jacobian():
    prob = Quadratic(jnp.array([2.0, 1.0]))
    x = jnp.array([0.3, -0.4])
    ev, jac = evaluate_with_jacobian(prob, x)
    # d/dx of (sum (x - t)^2, x0 + x1 - 1)
    np.testing.assert_allclose(jac, [[2 * (0.3 - 2.0), 2 * (-0.4 - 1.0)], [1.0, 1.0]],
                               rtol=1e-12)
    assert float(ev.objective) == pytest.approx((0.3 - 2.0) ** 2 + (-0.4 - 1.0) ** 2)
    gc = check_design_gradient(prob, x)
    assert gc["max_rel_error"] < 1e-8 and gc["autodiff"].shape == (2, 2)


def test_augmented_lagrangian_finds_the_kkt_point():
    prob = Quadratic(jnp.array([2.0, 1.0]))
    box = Box(("a", "b"), [-3.0, -3.0], [3.0, 3.0], (False, False))
    res = optimise(prob, box, [0.0, 0.5], steps=400, learning_rate=0.05, penalty=5.0,
                   update_every=20, feasibility_tol=1e-3, objective_scale=1.0)
    np.testing.assert_allclose(res.history["x"][-1], [1.0, 0.0], atol=2e-2)
    assert res.feasible
    np.testing.assert_allclose(res.history["multipliers"][-1, 0], 2.0, atol=0.2)
    # unconstrained minimum (2, 1) is infeasible: the constraint is active at the end
    assert abs(res.history["constraints"][-1, 0]) < 2e-2


def test_grid_search_confirms_a_minimum_and_rejects_a_non_minimum():
    prob = Quadratic(jnp.array([0.2, 0.3]))  # interior minimum, feasible
    box = Box(("a", "b"), [-1.0, -1.0], [1.0, 1.0], (False, False))
    good = grid_search(prob, box, [0.2, 0.3], half_width=0.1, points=5)
    assert good["confirmed"] and good["x"].shape == (25, 2)
    bad = grid_search(prob, box, [0.0, 0.0], half_width=0.1, points=5)
    assert not bad["confirmed"] and bad["best_objective"] < bad["centre_objective"]


class _Noisy(eqx.Module):
    """``|x|^2`` plus a rapid ripple of amplitude ``noise`` the autodiff gradient does not
    see (as a solver's step-size jitter): the central differences are noise."""

    noise: float

    def __call__(self, x):
        ripple = jax.lax.stop_gradient(self.noise * jnp.sin(1e7 * x[0]))
        return Evaluation(jnp.sum(x * x) + ripple, jnp.atleast_1d(x[0] - 5.0),
                          jnp.asarray(True))


@pytest.mark.parametrize("noise, conclusive", [(0.0, True), (1e-3, False)])
def test_gradient_check_says_when_noise_dominates(noise, conclusive):
    """The two finite-difference steps (h, 4h) agree on a smooth problem (conclusive, error
    ~1e-9) and disagree where a ripple of 1e-3 dominates differences over h = 1e-4."""
    gc = check_design_gradient(_Noisy(noise), jnp.array([1.0, 2.0]), rel_step=1e-4)
    assert gc["conclusive"] is conclusive, gc["fd_disagreement"]
    if conclusive:
        assert gc["max_rel_error"] < 1e-6
    else:
        assert np.max(gc["fd_disagreement"]) > 0.1
