"""Tow design: the thrust ramp, the ramped model against the constant-thrust one, the
gradient of the objective and constraint against central differences (short horizon).

Compile budget: every test shares the compiled programs of one short-horizon problem
(``evaluate_design``, ``evaluate_with_jacobian``, the batched run) plus the
constant-thrust reference and a two-member robust evaluation."""

import jax
import jax.numpy as jnp
import jax.random as jr
import numpy as np
import pytest

from tether_jax.design import (
    ThrustRamp,
    TowDesignProblem,
    check_design_gradient,
    default_tow_box,
    evaluate_design,
    fuel_sample,
    oscillation_measure,
    paper_tow_design,
    smooth_step,
    tow_start_design,
)
from tether_jax.design.tow._problem import _batch_runs
from tether_jax.tow import TowParams, simulate

SHORT = dict(horizon=300.0, n_out=31)  # a few theta/phi periods: cheap, still nonlinear


def test_smooth_step_is_c2_and_the_ramp_hits_its_ends():
    u = jnp.array([0.0, 0.5, 1.0])
    np.testing.assert_allclose(smooth_step(u), [0.0, 0.5, 1.0], atol=1e-15)
    d1 = jax.vmap(jax.grad(smooth_step))(u)
    d2 = jax.vmap(jax.grad(jax.grad(smooth_step)))(jnp.array([1e-9, 1.0 - 1e-9]))
    np.testing.assert_allclose(np.asarray(d1)[[0, 2]], 0.0, atol=1e-14)
    np.testing.assert_allclose(d2, 0.0, atol=1e-6)
    ramp = ThrustRamp(2.0, 100.0, 0.3)
    assert float(ramp(0.0)) == pytest.approx(0.6) and float(ramp(250.0)) == pytest.approx(2.0)


@pytest.fixture(scope="module")
def short_problem():
    return TowDesignProblem(min_tension=0.5, **SHORT)


def _run(problem, x):
    """The trajectory of design ``x`` (first fuel member) through the compiled batch run."""
    return jax.tree.map(lambda a: a[0], _batch_runs(problem, jnp.asarray(x, float)))


def test_step_ramp_equals_the_constant_thrust_model(short_problem):
    # start fraction 1: F(t) = F from t = 0, whatever the ramp time
    run = _run(short_problem, [30.0, 2.0, 50.0, 1.0])
    ref = simulate(TowParams(l1=30.0, F=2.0), [0.1, 0.3, 0.0], t_end=300.0, n_out=31,
                   rtol=1e-9, atol=1e-10)
    # same equations, both at rtol 1e-9: agreement to the integration tolerance
    np.testing.assert_allclose(run.q, ref.q, atol=1e-7)
    np.testing.assert_allclose(run.tension, ref.tension, rtol=1e-6)
    np.testing.assert_allclose(run.thrust, 2.0, rtol=1e-15)


def test_ramp_as_a_thrust_profile_replays_the_design_run(short_problem):
    # what `optimise tow` prints as "thrust_profile": `tow simulate --thrust-profile` of it
    # flies the design's ramp (129 knots: interpolation within 4.4e-5 of the ramp)
    x = [30.0, 2.0, 120.0, 0.2]
    run = _run(short_problem, x)
    prof = ThrustRamp(*x[1:]).profile()
    assert prof.num_knots == 129
    ref = simulate(TowParams(l1=30.0), [0.1, 0.3, 0.0], t_end=300.0, n_out=31, rtol=1e-9,
                   atol=1e-10, thrust_profile=prof)
    np.testing.assert_allclose(ref.tension, run.tension, rtol=2e-4)
    np.testing.assert_allclose(ref.q, run.q, atol=2e-5)


def test_ramp_lowers_the_early_tension(short_problem):
    run = _run(short_problem, [30.0, 2.0, 200.0, 0.25])
    np.testing.assert_allclose(run.thrust[0], 0.5, rtol=1e-12)
    # tension follows the thrust (about F (m2 + m3)/M) while the thrust ramps up
    assert float(run.tension[0]) < 0.6 < 1.5 < float(run.tension[-1])


def test_objective_is_the_time_mean_and_constraint_tracks_min_tension(short_problem):
    x = jnp.asarray(tow_start_design())
    run = _run(short_problem, x)
    ev = evaluate_design(short_problem, x)
    s = np.sum(np.asarray(run.q) ** 2, axis=1)
    np.testing.assert_allclose(ev.objective, np.trapezoid(s, np.asarray(run.ts)) / 300.0,
                               rtol=1e-12)
    tmin = float(jnp.min(run.tension))
    # soft-min <= min: g >= (T_min - min T)/T_min, within softness * log(n) / T_min
    g = float(ev.constraints[0])
    assert (0.5 - tmin) / 0.5 <= g <= (0.5 - tmin) / 0.5 + 0.02 * np.log(31)


def test_tow_gradient_matches_central_differences(short_problem):
    gc = check_design_gradient(short_problem, jnp.asarray(tow_start_design()), rel_step=1e-4)
    # adaptive steps at rtol 1e-9: FD noise ~ 1e-9 / 1e-4 relative
    assert gc["max_rel_error"] < 1e-4, gc
    assert np.all(np.abs(gc["autodiff"][0]) > 0)


def test_robust_objective_is_the_mean_over_fuel_members(short_problem):
    fuel = fuel_sample(2, key=jr.key(3))
    assert np.all((np.asarray(fuel) >= 10.0) & (np.asarray(fuel) <= 1000.0))
    x = jnp.asarray(tow_start_design())
    both = evaluate_design(TowDesignProblem(fuel_masses=fuel, **SHORT), x)
    # one-member problems share the compiled program of `short_problem`
    each = [evaluate_design(TowDesignProblem(fuel_masses=[m], **SHORT), x)
            for m in np.asarray(fuel)]
    np.testing.assert_allclose(both.objective, np.mean([e.objective for e in each]), rtol=1e-9)
    # the robust constraint is at least as strict as each member's
    assert float(both.constraints[0]) >= max(float(e.constraints[0]) for e in each) - 1e-12
    # and the members differ (the fuel mass matters), so the mean is not trivially equal
    assert abs(float(each[0].objective) - float(each[1].objective)) > 1e-6


def test_designs_inside_the_box():
    box = default_tow_box()
    for x in (tow_start_design(), paper_tow_design()):
        assert np.all(x >= np.asarray(box.lower)) and np.all(x <= np.asarray(box.upper))
    with pytest.raises(ValueError, match="fuel_masses"):
        TowDesignProblem(fuel_masses=[0.0])
    with pytest.raises(ValueError, match="min_tension"):
        TowDesignProblem(min_tension=0.0)


def test_oscillation_measure_of_a_constant():
    ts = jnp.linspace(0.0, 10.0, 11)
    q = jnp.broadcast_to(jnp.array([0.1, 0.2, 0.3]), (11, 3))
    np.testing.assert_allclose(oscillation_measure(ts, q), 0.14, rtol=1e-12)
