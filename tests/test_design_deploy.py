"""Deployment design, scenario 1 (kinematic law): the law parametrisation (consistent with
(23) by construction) and the gradient of the objective and constraint against central
differences. Scenario 2: tests/test_design_deploy_tension.py (a file of its own, so that
the two gradient checks run on different xdist workers)."""

import jax.numpy as jnp
import numpy as np
import pytest

from tether_jax.design import (
    DeployDesignProblem,
    check_design_gradient,
    default_deploy_box,
    design_from_law,
    law_from_design,
    paper_deploy_design,
)
from tether_jax.tether import KinematicLaw, check_kinematic_consistency


def test_paper_law_round_trip():
    x = paper_deploy_design()
    law = law_from_design(jnp.asarray(x))
    ref = KinematicLaw()
    for k in ("l0", "v0", "w0", "v1", "w1", "l2", "l4"):
        assert float(getattr(law, k)) == pytest.approx(float(getattr(ref, k)), rel=1e-12), k
    np.testing.assert_allclose(design_from_law(law), x, rtol=1e-12)
    t = law.stage_times(law.initial_phase())
    np.testing.assert_allclose(t, ref.stage_times(ref.initial_phase()), rtol=1e-12)


def test_every_design_in_the_box_satisfies_23():
    box = default_deploy_box()
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(4, -1).T
    for x in np.concatenate([corners, lo + (hi - lo) * rng.random((200, 4))]):
        law = law_from_design(jnp.asarray(x))  # KinematicLaw validates (23) on construction
        check_kinematic_consistency(*(getattr(law, k) for k in
                                      ("l0", "v0", "w0", "v1", "w1", "l2", "l4")))
        t = np.asarray(law.stage_times(law.initial_phase()))
        assert np.all(np.diff(t) > 0) and t[0] > 0


def test_deploy_gradient_matches_central_differences():
    # short post-deployment window and coarse grid: the same program as the design.
    # rtol 1e-11 so that the central differences converge: with adaptive steps the
    # objective is smooth only to ~5e-6 relative at rtol 1e-9 (step-size jitter), which at
    # h = 1e-5 |x| gave the 4.5-29 % "error" of the first version (docs/design.md).
    # Measured at rtol 1e-11, h = 1e-4 |x|: objective 7.0e-5, constraint 4.2e-7.
    prob = DeployDesignProblem(window=600.0, n_deploy=40, n_post=20, rtol=1e-11, atol=1e-10)
    gc = check_design_gradient(prob, jnp.asarray(paper_deploy_design()), rel_step=1e-4)
    # the paper's sharp-switch law gave 1.1 (113 %) on the objective
    assert gc["rel_error"][1] < 1e-5, gc
    assert gc["rel_error"][0] < 1e-3, gc
    assert gc["conclusive"], gc["fd_disagreement"]
    assert np.all(np.isfinite(gc["autodiff"])) and np.all(np.abs(gc["autodiff"][0]) > 0)


def test_problem_validates_its_settings():
    with pytest.raises(ValueError, match="min_tension"):
        DeployDesignProblem(min_tension=-1.0)
    with pytest.raises(ValueError, match="n_post"):
        DeployDesignProblem(n_post=1)
