"""Deployment design, scenario 2 (stage-1 tension T0 and brake fraction): the law and
its smoothing (both scenarios), the box, bad input, and the gradient against central
differences."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from tether_jax.design import (
    DeployDesignProblem,
    SmoothKinematicLaw,
    SmoothTensionLaw,
    check_design_gradient,
    default_tension_box,
    evaluate_design,
    law_from_design,
    paper_deploy_design,
    paper_tension_design,
    tension_design_from_law,
    tension_law_from_design,
)
from tether_jax.tether import KinematicLaw, LawPhase, TensionLaw

# ---- scenario 2: stage-1 tension T0 and brake fraction ----


@pytest.fixture(scope="module")
def tension_problem():
    # the gradient-check configuration of scenario 1 (short window, coarse grid, rtol
    # 1e-11); every scenario-2 test below shares its two compiled programs
    return DeployDesignProblem(scenario="2", window=600.0, n_deploy=40, n_post=20,
                               rtol=1e-11, atol=1e-10)


def test_tension_design_round_trip():
    x = paper_tension_design()
    law = tension_law_from_design(jnp.asarray(x))
    ref = TensionLaw()
    for k in ("tension", "l0", "v0", "v1", "w1", "l2", "l4"):
        assert float(getattr(law, k)) == pytest.approx(float(getattr(ref, k)), rel=1e-12), k
    np.testing.assert_allclose(tension_design_from_law(law), x, rtol=1e-12)
    assert np.all(np.isfinite(np.asarray(default_tension_box().to_unconstrained(x))))


@pytest.mark.parametrize("scenario", ["1", "2"])
def test_smoothed_laws_differ_from_the_paper_laws_by_eps2_over_56(scenario):
    # each smoothed jump of l'' shifts l by w eps^2/56 from the window's end on (the
    # quintic step's double integral); l' and l'' equal the paper law's outside the windows
    eps = 20.0
    if scenario == "1":
        law = KinematicLaw()
        smooth, phase = SmoothKinematicLaw(law, eps), law.initial_phase()
        t1, _, t3, t4 = np.asarray(smooth.switch_times())
        switches, start = (t1, t3, t4), 0.0
        # offsets: +|w0| after t1, +(|w0| - |w1|) after t3, +|w0| again after t4
        shift = abs(float(law.w0)) * eps**2 / 56.0
        max_dev, l_end = shift, float(law.l4) + shift
    else:
        # a stage-1 end like the paper's (two-body, J2): t1 = 2192 s, l1 = 944 m
        law = tension_law_from_design(jnp.asarray([0.025, 0.05]))
        phase = LawPhase(2191.9, 944.0)
        smooth = SmoothTensionLaw(law, eps)
        _, _, t3, t4 = np.asarray(smooth.switch_times(phase))
        switches, start = (t3, t4), 2191.9
        # -|w1| eps^2/56 between t3 and t4, cancelled by the stop: l = l4 exactly
        max_dev, l_end = abs(float(law.w1)) * eps**2 / 56.0, float(law.l4)
    t = np.concatenate([np.linspace(start, t4 + 2000.0, 20001),
                        *[s + np.linspace(-eps, eps, 401) for s in switches]])
    sharp = [np.asarray(v) for v in law.profile(jnp.asarray(t), phase)]
    smoothed = [np.asarray(v) for v in smooth.profile(jnp.asarray(t), phase)]
    dl = np.abs(smoothed[0] - sharp[0])
    outside = np.all([np.abs(t - s) > 0.5 * eps for s in switches], axis=0)
    assert np.max(dl) == pytest.approx(max_dev, rel=1e-6)
    np.testing.assert_allclose(smoothed[1][outside], sharp[1][outside], rtol=0, atol=1e-12)
    np.testing.assert_allclose(smoothed[2][outside], sharp[2][outside], rtol=0, atol=1e-15)
    done = t > t4 + 0.5 * eps
    np.testing.assert_allclose(smoothed[0][done], l_end, rtol=0, atol=1e-8)
    assert np.all(np.abs(smoothed[1][done]) < 1e-12)


def test_scenario2_gradient_matches_central_differences(tension_problem):
    # rtol 1e-11, h = 1e-4 |x| as for scenario 1. Measured: objective 3.3e-4 on T0,
    # 8.7e-4 on the brake fraction (its derivative is small at this 600 s window, so the
    # FD noise shows; relative to the row's largest FD component), constraint 1e-13
    # (exactly -1/T_min on T0: the stage-1 tension is T0 itself). The sharp TensionLaw
    # gave 2.6e-3 on T0 at the same settings.
    gc = check_design_gradient(tension_problem, jnp.asarray(paper_tension_design()),
                               rel_step=1e-4)
    ad, fd = gc["autodiff"], gc["finite_difference"]
    assert abs(ad[0, 0] - fd[0, 0]) < 1e-3 * abs(fd[0, 0]), gc
    assert gc["rel_error"][0] < 2e-3, gc
    assert ad[1, 0] == pytest.approx(-1.0 / 0.02, rel=1e-9) and abs(ad[1, 1]) < 1e-12, gc
    assert np.all(np.isfinite(ad)) and np.all(np.abs(ad[0]) > 0)


def test_tension_box_keeps_stage1_finite(tension_problem):
    # every corner of the box ends stage 1 inside the 4000 s horizon; above T0 = 0.0296 N
    # the reel-out rate never returns to v1 and the run is flagged as a failure
    box = default_tension_box()
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    for x in ([lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]):
        ev = evaluate_design(tension_problem, jnp.asarray(x))
        assert bool(ev.success) and np.isfinite(float(ev.objective)), x
    ev = evaluate_design(tension_problem, jnp.asarray([0.030, 0.05]))
    assert not bool(ev.success) and float(ev.objective) == np.inf
    assert np.all(np.isfinite(np.asarray(ev.constraints)))
    # the paper's T0 ends stage 1 at t1 = 2192 s: a 2000 s first solve misses it, and the
    # run fails even though the second solve (on the placeholder grid) would find t1
    short = eqx.tree_at(lambda p: p.stage1_horizon, tension_problem, jnp.asarray(2000.0))
    ev = evaluate_design(short, jnp.asarray(paper_tension_design()))
    assert not bool(ev.success) and float(ev.objective) == np.inf


def test_tension_problem_rejects_bad_input(tension_problem):
    with pytest.raises(ValueError, match="scenario"):
        DeployDesignProblem(scenario="3")
    with pytest.raises(ValueError, match="stage1_horizon"):
        DeployDesignProblem(scenario="2", stage1_horizon=0.0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        tension_problem.law(jnp.asarray(paper_deploy_design()))
    with pytest.raises(ValueError, match="T0 must be > 0"):
        tension_law_from_design(jnp.asarray([-0.01, 0.05]))
    with pytest.raises(ValueError, match="stage1_horizon"):
        DeployDesignProblem(scenario="2", stage1_horizon=float("inf"))
    with pytest.raises(ValueError, match="smoothing"):
        DeployDesignProblem(scenario="2", smoothing=0.0)
    for fb in (0.0, 1.0):  # no braking length / no cruise: named, not a NaN or a w1 error
        with pytest.raises(ValueError, match=r"brake_fraction. must lie in \(0, 1\)"):
            tension_law_from_design(jnp.asarray([0.025, fb]))
    x = paper_deploy_design()
    x[1] = 1.2
    with pytest.raises(ValueError, match=r"cruise_ratio. must lie in \(0, 1\)"):
        law_from_design(jnp.asarray(x))
