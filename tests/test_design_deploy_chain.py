"""Chain-aware deployment design: the N-mass chain with bead insertion and drag, bending
in the objective (``tether_jax.design.chain_problem``). The gradient through the bead
insertions against central differences, the smoothed capsule inflation, and the report
reproduced by ``tether-jax deploy --params`` (a 2-step run). One problem (4 points, two
insertions, 600 s window, rtol 1e-11) shared by every test, so its programs compile once."""

import contextlib
import io
import json

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from tether_jax import tether as tt
from tether_jax.cli import main
from tether_jax.design import (
    SmoothInflationChain,
    chain_deploy_report,
    chain_metrics,
    chain_problem,
    check_design_gradient,
    paper_deploy_design,
)

# the converged two-body optimum of docs/design.md (scenario 1)
TWO_BODY_X = [1.4412, 0.6678, 0.1450, 0.00514]


@pytest.fixture(scope="module")
def problem():
    return chain_problem(n_max=4, window=600.0, n_deploy=40, n_post=20, rtol=1e-11, atol=1e-10)


@pytest.mark.slow  # ~15 min on 2 loaded cores: the compiled gradient through the insertions
def test_chain_gradient_through_insertions_matches_central_differences(problem):
    # measured (4 points, drag, inflation over 20 m, bending weight 1, h = 1e-4 |x|):
    # objective 3e-4, constraint 4e-7; the sharp inflation gave 2.1e-2 on the objective
    gc = check_design_gradient(problem, jnp.asarray(paper_deploy_design()), rel_step=1e-4)
    assert gc["rel_error"][0] < 2e-3, gc
    assert gc["rel_error"][1] < 1e-5, gc
    assert np.all(np.isfinite(gc["autodiff"])) and np.all(np.abs(gc["autodiff"][0]) > 0)


def test_smoothed_inflation_equals_the_sharp_switch_outside_its_window(problem):
    model, y0 = tt.paper_deployment("1", n_max=4, environment=problem.environment)
    smooth = SmoothInflationChain(model.system, model.environment, model.law,
                                  model.baumgarte_rate, 20.0)
    config = model.initial_config()
    law = model.law
    t2 = float(law.stage_times(law.initial_phase())[1])  # l = 3000 m: the inflation

    @eqx.filter_jit
    def both(m, t):  # capsule's ballistic coefficient and acceleration
        return m.ballistic(t, y0, config)[-1], m.vector_field(t, y0, config).velocity[-1]

    for dt in (-400.0, -10.5, 10.5, 400.0):
        assert float(both(smooth, t2 + dt)[0]) == float(both(model, t2 + dt)[0])
    (c, a_s), (_, a_m) = both(smooth, t2), both(model, t2)
    s = model.system
    assert float(s.c_capsule_initial) < float(c) < float(s.c_capsule)
    # the override reaches the equations of motion
    assert float(jnp.max(jnp.abs(a_s - a_m))) > 0.0


@pytest.mark.slow  # ~7 min on 2 loaded cores: a 2-step design and three CLI re-runs
def test_chain_report_is_reproduced_by_the_deploy_cli(problem, tmp_path):
    rep = chain_deploy_report(problem=problem, steps=2, two_body_x=TWO_BODY_X, check=False,
                              grid_points=0, resim_dt=60.0)
    assert rep["problem"]["n_max"] == 4
    for name in ("baseline", "two_body_optimum", "optimum"):
        e = rep[name]
        assert e["success"] and len(e["insertion_times"]) == 2, name
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(e["params"]))
        argv = [str(path) if a == "PARAMS.json" else a for a in e["deploy_args"]]
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0
        got = chain_metrics(json.loads(buf.getvalue()))
        for k in ("libration_rms", "bending_rms", "d_max", "T_min", "t4"):
            assert got[k] == pytest.approx(e[k], rel=1e-9), (name, k)
        assert e["meets_min_tension"] == (got["T_min"] >= rep["problem"]["min_tension_N"])
        # the re-simulation (sharp law and inflation) is near the design model's run
        dm = e["design_model"]
        assert e["libration_rms"] == pytest.approx(dm["phi_rms_post"], rel=0.05), name
    # the two-body optimum is the start of the chain design
    np.testing.assert_allclose(rep["start"]["x"], TWO_BODY_X)
    assert rep["history"]["objective"].shape == (2,)


def test_chain_report_refuses_a_negative_tension_margin():
    with pytest.raises(ValueError, match="tension_margin"):
        chain_deploy_report(tension_margin=-0.01)
