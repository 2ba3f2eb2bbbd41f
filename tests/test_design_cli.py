"""``tether-jax optimise``: argument errors exit 2 with one line; a tiny real run writes
the history, the optimum and the figures."""

import json

import pytest

from tether_jax.cli import main


@pytest.mark.parametrize("argv, message", [
    (["optimise", "tow", "--steps", "0"], "--steps must be >= 1"),
    (["optimise", "deploy", "--robust", "4"], "--robust applies to `optimise tow` only"),
    (["optimise", "tow", "--robust", "1"], "--robust must be 0"),
    (["optimise", "tow", "--grid-points", "1"], "--grid-points must be >= 2"),
    (["optimise", "deploy", "--verify-n-max", "2"], "--verify-n-max must be 0"),
    (["optimise", "tow", "--min-tension", "-1"], "--min-tension must be in"),
    (["optimise", "tow", "--scenario", "2"], "--scenario applies to `optimise deploy` only"),
    (["optimise", "deploy", "--tension-margin", "0.1"],
     "--tension-margin applies to `optimise deploy --model chain` only"),
    (["optimise", "deploy", "--model", "chain", "--tension-margin", "-0.1"],
     "--tension-margin must be"),
])
def test_bad_arguments_exit_2_with_one_line(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        code = main(argv)
        raise SystemExit(code)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_unknown_target_is_rejected(capsys):
    with pytest.raises(SystemExit) as e:
        main(["optimise", "rocket"])
    assert e.value.code == 2 and "invalid choice" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("scenario, n_vars", [("1", 4), ("2", 2)])
def test_tiny_deploy_run_writes_outputs(scenario, n_vars, tmp_path, capsys):
    out = tmp_path / "opt"
    code = main(["optimise", "deploy", "--scenario", scenario, "--steps", "3", "--no-check",
                 "--grid-points", "2", "--verify-n-max", "0", "--window", "600",
                 "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    # 2 points per axis plus the centre itself: 3 values on each axis
    assert summary["grid"]["members"] == 3**n_vars
    assert summary["gradient_check_max_rel_error"] is None
    assert summary["problem"]["scenario"] == scenario
    hist = json.loads((out / "history.json").read_text())
    runs = len(summary["restarts"])  # the default --grid-restarts 1: one or two runs
    assert runs in (1, 2) and summary["restarts"][-1]["stop"] is not None
    assert len(hist["objective"]) == 3 * runs and len(hist["x"][0]) == n_vars
    assert hist["restart"] == [r for r in range(runs) for _ in range(3)]
    opt = json.loads((out / "optimum.json").read_text())
    # the best iterate is chosen on the optimiser's own evaluations: exact
    assert hist["objective"][opt["optimum"]["step"]] <= hist["objective"][0]
    # re-evaluated through the single-design program (another compiled program: its
    # adaptive step sequence differs; measured 9e-5 relative at rtol 1e-8 after 3 steps)
    assert opt["optimum"]["objective"] <= opt["start"]["objective"] * (1 + 1e-3)
    for name in ("history.png", "grid.png", "deployment.png"):
        assert (out / name).stat().st_size > 0
