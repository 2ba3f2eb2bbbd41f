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
    Box,
    Evaluation,
    SmoothInflationChain,
    chain_deploy_report,
    chain_metrics,
    chain_problem,
    check_design_gradient,
    design_from_params,
    law_params,
    optimise_with_restarts,
    paper_deploy_design,
    paper_tension_design,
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


# --- `optimise deploy --x0 FILE` and the grid restarts (cheap: no deployment is solved)


@pytest.mark.parametrize("scenario, x", [("1", [1.4439, 0.6659, 0.1400, 0.0145]),
                                         ("2", [0.0240, 0.30])])
def test_x0_params_round_trip_to_the_design(scenario, x):
    params = law_params(scenario, np.asarray(x))
    np.testing.assert_allclose(design_from_params(scenario, params), x, rtol=1e-14)
    # keys left out take the paper's law
    paper = paper_deploy_design() if scenario == "1" else paper_tension_design()
    np.testing.assert_allclose(design_from_params(scenario, {}), paper, rtol=1e-14)


@pytest.mark.parametrize("scenario, params, message", [
    ("1", {"v0": 5.0}, "design variable v0 = 5 must lie strictly inside (0.5, 3)"),
    ("1", {"v1": 1.6}, "design variable cruise_ratio = v1/v0 = 1.06667 must lie"),
    ("1", {"w1": -1e-5}, "design variable brake_fraction"),
    ("1", {"w0": 0.0}, "w0 must be < 0"),
    ("1", {"l2": 2000.0}, "l2 must be 3000 (the design fixes it)"),
    ("1", {"T0": 0.02}, "unknown key 'T0' for a scenario-1 law"),
    ("1", {"v0": "fast"}, "v0 must be a finite number"),
    ("2", {"T0": 0.03}, "design variable T0 = 0.03 must lie strictly inside (0.005, 0.0255)"),
    ("2", {"v1": 1.2}, "v1 must be 1 (the design fixes it)"),
])
def test_bad_x0_file_exits_2_naming_the_key(scenario, params, message, tmp_path, capsys):
    path = tmp_path / "x0.json"
    path.write_text(json.dumps(params))
    for model in ("two-body", "chain"):
        code = main(["optimise", "deploy", "--scenario", scenario, "--model", model,
                     "--x0", str(path)])
        err = capsys.readouterr().err
        assert code == 2 and f"--x0: {message}" in err and err.count("\n") == 1, err


@pytest.mark.parametrize("argv, message", [
    (["optimise", "deploy", "--x0", "/nonexistent/x0.json"], "--x0: cannot read"),
    # options of another target: argparse's error, naming the option and its target
    (["optimise", "tow", "--x0", "x0.json"],
     "unrecognized arguments: --x0 x0.json (--x0 is an option of `optimise deploy`)"),
    (["optimise", "tow", "--grid-restarts", "1"],
     "unrecognized arguments: --grid-restarts 1 (--grid-restarts is an option of "
     "`optimise deploy` and `optimise burn` (= `optimise tow --manoeuvre burn`))"),
    (["optimise", "deploy", "--grid-restarts", "-1"], "--grid-restarts must be in [0, 10]"),
])
def test_bad_restart_and_x0_arguments_exit_2(argv, message, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err


class _Forwarded(Exception):
    pass


@pytest.mark.parametrize("model, entry", [("chain", "chain_deploy_report"),
                                          ("two-body", "deploy_report")])
def test_cli_forwards_x0_and_restarts_to_the_report(model, entry, monkeypatch, tmp_path):
    import tether_jax.design as design

    def fake(**kw):
        raise _Forwarded(kw)

    monkeypatch.setattr(design, entry, fake)
    x = [1.4439, 0.6659, 0.1400, 0.0145]
    path = tmp_path / "x0.json"
    path.write_text(json.dumps(law_params("1", np.asarray(x))))
    with pytest.raises(_Forwarded) as e:
        main(["optimise", "deploy", "--model", model, "--x0", str(path), "--grid-restarts",
              "3", "--quiet"])
    np.testing.assert_allclose(e.value.args[0]["x0"], x, rtol=1e-14)
    assert e.value.args[0]["grid_restarts"] == 3
    with pytest.raises(_Forwarded) as e:  # defaults: the report's own start, one restart
        main(["optimise", "deploy", "--model", model, "--quiet"])
    assert e.value.args[0]["x0"] is None and e.value.args[0]["grid_restarts"] == 1


class _Bowl(eqx.Module):
    """``(x - c)^2`` summed, constraint ``x_0 <= cap``: a tiny problem the optimiser stops
    short on with few, small steps."""

    centre: jnp.ndarray
    cap: float = 8.0

    def __call__(self, x):
        return Evaluation(jnp.sum((x - self.centre) ** 2), (x[:1] - self.cap) / self.cap,
                          jnp.asarray(True))


def test_restarts_from_a_lower_grid_point_until_confirmed():
    box = Box(("a", "b"), [0.0, 0.0], [10.0, 10.0], (False, False))
    bowl = _Bowl(jnp.asarray([6.0, 3.0]))
    # 3 Adam steps of 0.02 in z from (1, 1): far from the minimum; the 3-point grid at +-5 %
    # of the range (0.5) finds lower points, so every run restarts until the budget ends
    run = optimise_with_restarts(bowl, box, [1.0, 1.0], steps=3, restarts=2, grid_points=3,
                                 grid_half_width=0.05, learning_rate=0.02)
    recs = run["restarts"]
    assert [r["restart"] for r in recs] == [0, 1, 2]
    assert [r["stop"] for r in recs] == [None, None, "restarts"]
    assert not recs[-1]["confirmed"] and run["grid"]["confirmed"] is False
    for prev, nxt in zip(recs[:-1], recs[1:], strict=True):
        np.testing.assert_allclose(nxt["start_x"], prev["grid_best_x"], atol=1e-5)
        assert nxt["start_objective"] == pytest.approx(prev["grid_best_objective"], rel=1e-4)
        assert nxt["optimum_objective"] < prev["optimum_objective"]
    h = run["history"]
    assert h["objective"].shape == (9,) and list(h["restart"]) == [0] * 3 + [1] * 3 + [2] * 3
    assert run["best_restart"] == 2 and h["restart"][run["best_step"]] == 2
    assert h["objective"][run["best_step"]] == run["objective"] == recs[-1]["optimum_objective"]
    np.testing.assert_allclose(run["x_best"], h["x"][run["best_step"]])
    # 0 restarts: one run, the grid only reports
    one = optimise_with_restarts(bowl, box, [1.0, 1.0], steps=3, restarts=0, grid_points=3,
                                 grid_half_width=0.05, learning_rate=0.02)
    assert len(one["restarts"]) == 1 and one["restarts"][0]["stop"] == "restarts"
    np.testing.assert_allclose(one["x_best"], h["x"][recs[0]["best_step"]])
    assert one["grid"]["best_objective"] == pytest.approx(recs[0]["grid_best_objective"])
    # converged (the constraint active at a = 8 when the centre is beyond it): confirmed
    # at once, no restart
    capped = _Bowl(jnp.asarray([9.0, 3.0]))
    conv = optimise_with_restarts(capped, box, [7.0, 3.2], steps=300, restarts=2,
                                  grid_points=3, grid_half_width=0.05, learning_rate=0.05)
    assert [r["stop"] for r in conv["restarts"]] == ["confirmed"], conv["restarts"]
    assert conv["x_best"][0] <= 8.0 and conv["x_best"][0] == pytest.approx(8.0, abs=0.02)


def test_restarts_must_be_a_non_negative_int():
    box = Box(("a",), [0.0], [1.0], (False,))
    with pytest.raises(ValueError, match="restarts"):
        optimise_with_restarts(_Bowl(jnp.asarray([0.5])), box, [0.5], steps=1, restarts=-1)
