"""``tether-jax optimise tow | deploy | burn``: argument errors exit 2 with one line, an
option of another target is argparse's own error; ``optimise tow --manoeuvre burn`` is
``optimise burn``; a tiny real run writes the history, the optimum and the figures."""

import json

import pytest

from tether_jax.cli import build_parser, main


@pytest.mark.parametrize("argv, message", [
    (["optimise", "tow", "--steps", "0"], "--steps must be >= 1"),
    (["optimise", "deploy", "--robust", "4"],
     "optimise deploy: error: unrecognized arguments: --robust 4 (--robust is an option of "
     "`optimise tow` and `optimise burn`"),
    (["optimise", "tow", "--robust", "1"], "--robust must be 0"),
    (["optimise", "tow", "--grid-points", "1"], "--grid-points must be >= 2"),
    (["optimise", "deploy", "--verify-n-max", "2"], "--verify-n-max must be 0"),
    (["optimise", "tow", "--min-tension", "-1"], "--min-tension must be in"),
    (["optimise", "tow", "--scenario", "2"],
     "optimise tow: error: unrecognized arguments: --scenario 2 (--scenario is an option of "
     "`optimise deploy`)"),
    (["optimise", "deploy", "--tension-margin", "0.1"],
     "--tension-margin applies to `optimise deploy --model chain` only"),
    (["optimise", "deploy", "--model", "chain", "--tension-margin", "-0.1"],
     "--tension-margin must be"),
    # another target's model: named with the target that takes it
    (["optimise", "tow", "--model", "chain"],
     "optimise tow --model takes spatial only, got chain (--model chain is `optimise deploy"),
    (["optimise", "deploy", "--model", "spatial"],
     "optimise deploy --model takes two-body or chain, got spatial (--model spatial is "
     "`optimise tow --model spatial`)"),
])
def test_bad_arguments_exit_2_with_one_line(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        code = main(argv)
        raise SystemExit(code)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


# an option given to a target it does not belong to: argparse's error, exit 2, one line
# naming the option (and the target it belongs to)
@pytest.mark.parametrize("argv, option", [
    (["optimise", "tow", "--window", "600"], "--window"),
    (["optimise", "tow", "--x0", "x0.json"], "--x0"),
    (["optimise", "tow", "--n-max", "5"], "--n-max"),
    (["optimise", "deploy", "--horizon", "600"], "--horizon"),
    (["optimise", "deploy", "--seed", "1"], "--seed"),
    (["optimise", "deploy", "--manoeuvre", "burn"], "--manoeuvre"),
    (["optimise", "deploy", "--delta-v", "0.1"], "--delta-v"),
    (["optimise", "burn", "--delta-v", "0.1", "--out", "DIR"], "--out"),
    (["optimise", "burn", "--delta-v", "0.1", "--grid-points", "3"], "--grid-points"),
    (["optimise", "tow", "--manoeuvre", "burn", "--delta-v", "0.1", "--horizon", "9"],
     "--horizon"),
])
def test_option_of_another_target_is_argparse_error(argv, option, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1, err
    assert "error: unrecognized arguments: " + option in err
    assert f"{option} is an option of `optimise " in err


@pytest.mark.parametrize("argv, needle", [
    (["optimise", "tow", "--model", "chain3"], "invalid choice: 'chain3'"),
    (["optimise", "deploy", "--model", "spatial3"], "invalid choice: 'spatial3'"),
    (["optimise", "tow", "--manoeuvre", "coast"], "invalid choice: 'coast'"),
    (["optimise", "burn"], "the following arguments are required: --delta-v"),
    (["optimise", "tow", "--manoeuvre", "burn"], "the following arguments are required: --delta-v"),
])
def test_bad_choices_are_argparse_errors(argv, needle, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and needle in err and err.count("\n") == 1, err


_BURN = ["--delta-v", "0.05", "--compare-shapers", "--max-thrust", "8", "--knots", "5",
         "--coast-horizon", "90", "--alpha0", "0.04", "--beta0", "0.01", "--min-distance", "40",
         "--steps", "7", "--json", "--min-tension", "0.4", "--learning-rate", "0.02",
         "--no-check", "--quiet", "--robust", "3", "--seed", "2", "--grid-restarts", "1"]


@pytest.mark.parametrize("extra", [[], _BURN[2:]])
def test_burn_and_tow_manoeuvre_burn_parse_to_the_same_configuration(extra):
    """``optimise burn ...`` = ``optimise tow --manoeuvre burn ...`` (the option anywhere,
    ``=`` form, an unambiguous prefix): the same namespace, parsed only."""
    parser = build_parser()
    ref = vars(parser.parse_args(["optimise", "burn", *_BURN[:2], *extra]))
    for argv in (["optimise", "tow", "--manoeuvre", "burn", *_BURN[:2], *extra],
                 ["optimise", "tow", *_BURN[:2], "--manoeuvre", "burn", *extra],
                 ["optimise", "tow", *_BURN[:2], *extra, "--manoeuvre=burn"],
                 ["optimise", "tow", "--manoe", "burn", *_BURN[:2], *extra]):
        assert vars(parser.parse_args(argv)) == ref, argv
    assert ref["target"] == "burn" and ref["manoeuvre"] == "burn" and ref["delta_v"] == 0.05
    if extra:  # every burn option reached the namespace
        assert (ref["knots"], ref["robust"], ref["grid_restarts"], ref["steps"]) == (5, 3, 1, 7)
        assert ref["compare_shapers"] and ref["no_check"] and ref["json"]


def test_targets_keep_their_options_and_defaults():
    """Each target takes the options that apply to it, with the defaults of the flat
    ``optimise TARGET`` (parse only)."""
    parser = build_parser()
    tow = vars(parser.parse_args(["optimise", "tow"]))
    assert {k: tow[k] for k in ("target", "steps", "min_tension", "learning_rate",
                                "grid_points", "grid_half_width", "horizon", "robust", "seed",
                                "model", "manoeuvre", "out")} == {
        "target": "tow", "steps": None, "min_tension": None, "learning_rate": None,
        "grid_points": 3, "grid_half_width": 0.05, "horizon": 3000.0, "robust": 0, "seed": 0,
        "model": None, "manoeuvre": None, "out": None}
    dep = vars(parser.parse_args(["optimise", "deploy"]))
    assert {k: dep[k] for k in ("target", "window", "scenario", "verify_n_max", "model",
                                "n_max", "bending_weight", "tension_margin",
                                "two_body_steps", "x0", "grid_restarts")} == {
        "target": "deploy", "window": 5400.0, "scenario": None, "verify_n_max": 10,
        "model": None, "n_max": None, "bending_weight": None, "tension_margin": None,
        "two_body_steps": None, "x0": None, "grid_restarts": None}
    assert vars(parser.parse_args(["optimise", "tow", "--model", "spatial"]))["model"] == "spatial"
    chain = vars(parser.parse_args(["optimise", "deploy", "--model", "chain", "--n-max", "4",
                                    "--x0", "x.json", "--scenario", "2"]))
    assert (chain["model"], chain["n_max"], chain["x0"], chain["scenario"]) == (
        "chain", 4, "x.json", "2")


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
