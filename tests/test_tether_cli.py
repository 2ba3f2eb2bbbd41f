"""``tether-jax deploy`` / ``deployed``: bad-input paths (exit 2, one line) and JSON output."""

import json

import numpy as np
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


@pytest.mark.parametrize(
    "obj, word",
    [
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
    ],
)
def test_deploy_bad_params_exit_2(obj, word, tmp_path, capsys):
    scen = "2" if "T0" in str(obj) else "1"
    code, out, err = _run(
        ["deploy", "--scenario", scen, "--params", _params(tmp_path, obj)], capsys
    )
    assert code == 2
    assert word in err and err.count("\n") == 1 and "Traceback" not in err
    assert out == ""


def test_missing_params_file(capsys):
    code, _, err = _run(["deploy", "--params", "/nonexistent/x.json"], capsys)
    assert code == 2 and "cannot read" in err


@pytest.mark.parametrize(
    "argv, word",
    [
        (["deploy", "--n-max", "1"], "--n-max"),
        (["deploy", "--n-max", "40", "--n-out", "1"], "--n-out"),
        (["deployed", "--n", "1"], "--n"),
        (["deploy", "--gravity", "egm96", "--mu", "4e14"], "egm96"),
        (["deploy", "--scenario", "family", "--n-max", "80"], "n_max"),
    ],
)
def test_bad_flags_exit_2(argv, word, capsys):
    code, _, err = _run(argv, capsys)
    assert code == 2 and word in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["deploy", "--scenario", "3"],
        ["deploy", "--t-end", "-5"],
        ["deployed", "--orbits", "nan"],
        ["deploy", "--rho0", "x"],
        ["deploy", "--atmosphere", "gost", "--kp", "9.5"],
        ["deployed", "--atmosphere", "gost", "--f81", "0"],
        ["deploy", "--atmosphere", "gost", "--f107", "-1"],
    ],
)
def test_argparse_errors_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_deployed_params_rejects_law_key(tmp_path, capsys):
    code, _, err = _run(["deployed", "--params", _params(tmp_path, {"v0": 1.0})], capsys)
    assert code == 2 and "v0" in err


KEYS = (
    "t",
    "length",
    "length_rate",
    "x",
    "y",
    "z",
    "phi",
    "d",
    "density_ratio",
    "tension_min",
    "tension_max",
    "tension_satellite",
    "tension_capsule",
    "stage_times",
    "insertion_times",
    "slack",
    "max_length_error",
)


@pytest.mark.parametrize(
    "obj, word", [({"perigee_height": 140e3}, "120 km"), ({"apogee_height": 1600e3}, "1500 km")]
)
def test_gost_height_range_exit_2(obj, word, tmp_path, capsys):
    code, _, err = _run(
        ["deployed", "--atmosphere", "gost", "--params", _params(tmp_path, obj)], capsys
    )
    assert code == 2 and word in err and err.count("\n") == 1


def test_deployed_json_and_out_gost(tmp_path, capsys):
    from tether_jax.environment import GOSTAtmosphere, eci_to_ecef
    from tether_jax.tether import paper_deployed

    code, out, _ = _run(
        [
            "deployed",
            "--n",
            "4",
            "--t-end",
            "60",
            "--n-out",
            "4",
            "--json",
            "--gravity",
            "point",
            "--atmosphere",
            "gost",
            "--f107",
            "210",
            "--f81",
            "180",
            "--kp",
            "4",
            "--out",
            str(tmp_path / "o"),
        ],
        capsys,
    )
    assert code == 0
    d = json.loads(out)
    assert all(k in d for k in KEYS)
    assert len(d["t"]) == 4 and d["t"][-1] == 60.0
    assert d["slack"] is False and d["tension_satellite"][0] > d["tension_capsule"][0] > 0
    assert abs(d["length"][0] - 31000.0) < 1e-6
    # the capsule's density at t = 0 is GOST's with the given flux and Kp (not the defaults)
    model, y0 = paper_deployed(4)
    tj = model.environment.epoch_j2000
    r = eci_to_ecef(y0.position[-1], tj)
    rho = float(GOSTAtmosphere(f107=210.0, f81=180.0, kp=4.0).density(r, tj))
    assert d["density"][0] == pytest.approx(rho, rel=1e-12)
    rho_default = float(GOSTAtmosphere(f107=150.0, f81=150.0, kp=8 / 3).density(r, tj))
    assert abs(rho / rho_default - 1.0) > 0.1
    assert (tmp_path / "o" / "diagnostics.png").stat().st_size > 1000
    assert (tmp_path / "o" / "result.json").exists()


def test_deploy_json_scenario2_tension_stage(capsys):
    # Sec. 3, scenario 2 on the two-mass model (point gravity, no air), stage 1 and after
    code, out, _ = _run(
        [
            "deploy",
            "--scenario",
            "2",
            "--gravity",
            "point",
            "--atmosphere",
            "none",
            "--t-end",
            "2500",
            "--n-out",
            "251",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    d = json.loads(out)
    assert all(k in d for k in KEYS) and d["insertion_times"] == []
    t = np.asarray(d["t"])
    t1 = d["stage_times"][0]
    # stage 1 ends when l' returns to v1 = 1 m/s; the paper: > 4x scenario 1's 384.6 s
    assert 4 * 384.6 < t1 < 2500.0, t1
    stage1 = t < t1
    np.testing.assert_allclose(np.asarray(d["tension_satellite"])[stage1], 0.025, rtol=1e-9)
    vmin = float(np.min(np.asarray(d["length_rate"])[stage1]))
    assert 0.1 < vmin < 0.4, vmin  # paper: the rate first drops well below v1
    after = t > t1 + 1.0
    np.testing.assert_allclose(np.asarray(d["length_rate"])[after], 1.0, atol=1e-6)
    # the law restarts from the event-located (t1, l1): measured 4.3e-6 m
    assert d["max_length_error"] < 2e-5 and d["slack"] is False


def test_deployed_n40_tensions_follow_the_paper_mass_convention(capsys):
    # Sec. 4: satellite point m_1 = 6300 kg with the beads on top; the command's defaults
    # (J2, exponential atmosphere) are the reference's model: 1.1e-12 relative measured
    import pathlib

    ref = pathlib.Path(__file__).resolve().parents[2] / "shared" / "validation"
    if not (ref / "deploy_paper.json").exists():
        pytest.skip("shared validation data absent")
    r = json.loads((ref / "deploy_paper.json").read_text())["N40_radial_ic_tension_t0_N"]
    code, out, _ = _run(["deployed", "--n", "40", "--t-end", "1", "--n-out", "2", "--json"],
                        capsys)
    assert code == 0
    d = json.loads(out)
    np.testing.assert_allclose(d["tension_satellite"][0], r["satellite_end"], rtol=1e-9)
    np.testing.assert_allclose(d["tension_capsule"][0], r["capsule_end"], rtol=1e-9)
