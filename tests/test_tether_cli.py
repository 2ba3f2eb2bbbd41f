"""``tether-jax deploy`` / ``deployed``: bad-input paths (exit 2, one line) and JSON output."""

import json

import pytest

import tether_jax  # noqa: F401
from tether_jax.cli import main


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _params(tmp_path, obj, name="p.json"):
    p = tmp_path / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return str(p)


@pytest.mark.parametrize("obj, word", [
    ({"bogus": 1}, "bogus"),
    ({"satellite_mass": -5}, "satellite_mass"),
    ({"capsule_mass": 0}, "capsule_mass"),
    ({"w0": 0.0013}, "t1"),
    ({"l2": 100.0}, "l2"),
    ({"l4": 3100.0}, "l3"),
    ({"v1": "fast"}, "v1"),
    ({"T0": -1.0}, "T0"),
    ({"epoch_utc": "yesterday"}, "yesterday"),
    ({"apogee_height": 100e3}, "apogee_height"),
    ({"lambda": -2.0}, "lambda"),
    ("[1, 2]", "JSON object"),
    ("{not json", "not valid JSON"),
])
def test_deploy_bad_params_exit_2(obj, word, tmp_path, capsys):
    scen = "2" if "T0" in str(obj) else "1"
    code, out, err = _run(["deploy", "--scenario", scen, "--params", _params(tmp_path, obj)],
                          capsys)
    assert code == 2
    assert word in err and err.count("\n") == 1 and "Traceback" not in err
    assert out == ""


def test_missing_params_file(capsys):
    code, _, err = _run(["deploy", "--params", "/nonexistent/x.json"], capsys)
    assert code == 2 and "cannot read" in err


@pytest.mark.parametrize("argv, word", [
    (["deploy", "--n-max", "1"], "--n-max"),
    (["deploy", "--n-max", "40", "--n-out", "1"], "--n-out"),
    (["deployed", "--n", "1"], "--n"),
    (["deploy", "--atmosphere", "gost"], "gost"),
    (["deploy", "--gravity", "egm96", "--mu", "4e14"], "egm96"),
    (["deploy", "--scenario", "family", "--n-max", "80"], "n_max"),
])
def test_bad_flags_exit_2(argv, word, capsys):
    code, _, err = _run(argv, capsys)
    assert code == 2 and word in err and err.count("\n") == 1


@pytest.mark.parametrize("argv", [["deploy", "--scenario", "3"], ["deploy", "--t-end", "-5"],
                                  ["deployed", "--orbits", "nan"], ["deploy", "--rho0", "x"]])
def test_argparse_errors_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_deployed_params_rejects_law_key(tmp_path, capsys):
    code, _, err = _run(["deployed", "--params", _params(tmp_path, {"v0": 1.0})], capsys)
    assert code == 2 and "v0" in err


KEYS = ("t", "length", "length_rate", "x", "y", "z", "phi", "d", "density_ratio",
        "tension_min", "tension_max", "tension_satellite", "tension_capsule", "stage_times",
        "insertion_times", "slack", "max_length_error")


def test_deployed_json_and_out(tmp_path, capsys):
    code, out, _ = _run(["deployed", "--n", "4", "--t-end", "60", "--n-out", "4", "--json",
                         "--gravity", "point", "--atmosphere", "none",
                         "--out", str(tmp_path / "o")], capsys)
    assert code == 0
    d = json.loads(out)
    assert all(k in d for k in KEYS)
    assert len(d["t"]) == 4 and d["t"][-1] == 60.0
    assert d["slack"] is False and d["tension_satellite"][0] > d["tension_capsule"][0] > 0
    assert abs(d["length"][0] - 31000.0) < 1e-6
    assert (tmp_path / "o" / "diagnostics.png").stat().st_size > 1000
    assert (tmp_path / "o" / "result.json").exists()


def test_deploy_json_scenario1_two_body(tmp_path, capsys):
    p = _params(tmp_path, {"l2": 500.0, "c_capsule_switch_length": 500.0})
    code, out, _ = _run(["deploy", "--scenario", "1", "--t-end", "450", "--n-out", "4",
                         "--json", "--params", p], capsys)
    assert code == 0
    d = json.loads(out)
    assert all(k in d for k in KEYS)
    assert d["stage_times"][0] == pytest.approx(384.615384615, rel=1e-9)
    assert d["length"][0] == pytest.approx(1.0, abs=1e-6)
    assert d["max_length_error"] < 1e-3 and d["insertion_times"] == []
