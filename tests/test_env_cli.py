"""`tether-jax env gravity|density`: keys, values, exit codes."""

import json

import numpy as np
import pytest

from tether_jax.cli import main


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_gravity_json_matches_reference(capsys):
    rc, out, _ = _run(capsys, "env", "gravity", "--ecef", "2935019.113", "5083602.225",
                      "3389068.150", "--model", "egm96", "--degree", "8", "--json")
    assert rc == 0
    acc = json.loads(out)["acceleration"]
    np.testing.assert_allclose(acc, [-3.755324841994, -6.504683955379, -4.348810862247],
                               atol=1e-9)


@pytest.mark.parametrize("model,want", [("point", -3.986004418e14 / 6778137.0**2),
                                        ("j2", None)])
def test_gravity_point_and_j2(capsys, model, want):
    rc, out, _ = _run(capsys, "env", "gravity", "--ecef", "6778137", "0", "0", "--model", model,
                      "--json")
    acc = json.loads(out)["acceleration"]
    assert rc == 0 and len(acc) == 3
    if want is not None:
        assert acc[0] == pytest.approx(want, rel=1e-14)
    else:  # J2 on the equator strengthens gravity by 1.5 J2 (R/r)^2
        pm = -3.986004418e14 / 6778137.0**2
        assert acc[0] == pytest.approx(pm * (1 + 1.5 * 1.08262668e-3 * (6378137 / 6778137) ** 2))


def test_density_json(capsys):
    rc, out, _ = _run(capsys, "env", "density", "--ecef", "6778137", "0", "0", "--utc",
                      "2000-03-20T12:00:00Z", "--model", "gost", "--f107", "150", "--f81", "150",
                      "--kp", "2.6666667", "--json")
    assert rc == 0
    obj = json.loads(out)
    assert set(obj) == {"density", "altitude"}
    assert obj["altitude"] == pytest.approx(400e3, abs=1e-6)
    assert 3e-12 < obj["density"] < 7e-12  # between GOST night and bulge values at 400 km
    rc, out, _ = _run(capsys, "env", "density", "--ecef", "6778137", "0", "0", "--utc",
                      "2000-03-20T12:00:00Z", "--model", "exponential", "--rho0", "3.725e-12",
                      "--h0", "400000", "--scale-height", "58515", "--json")
    assert rc == 0 and json.loads(out)["density"] == pytest.approx(3.725e-12)
    rc, out, _ = _run(capsys, "env", "density", "--ecef", "6778137", "0", "0", "--utc",
                      "2000-03-20T12:00:00Z", "--model", "vallado", "--json")
    assert rc == 0 and json.loads(out)["density"] == pytest.approx(3.725e-12)


@pytest.mark.parametrize("argv,word", [
    (["env", "gravity", "--ecef", "1000", "0", "0"], "--ecef"),
    (["env", "gravity", "--ecef", "7e6", "0", "0", "--model", "moon"], "--model"),
    (["env", "gravity", "--ecef", "7e6", "0", "nan"], "--ecef"),
    (["env", "gravity", "--ecef", "7e6", "0", "0", "--degree", "12"], "--degree"),
    (["env", "density", "--ecef", "6478137", "0", "0", "--utc", "2000-01-01T00:00:00Z"],
     "--ecef"),
    (["env", "density", "--ecef", "6778137", "0", "0", "--utc", "2000-01-01",
      "--model", "exponential"], "--rho0"),
    (["env", "density", "--ecef", "6778137", "0", "0", "--utc", "2000-01-01", "--kp", "11"],
     "--kp"),
    (["env", "density", "--ecef", "6778137", "0", "0", "--utc", "2000-01-01", "--f81", "-5"],
     "--f81"),
    (["env", "density", "--ecef", "6778137", "0", "0", "--utc", "noon"], "--utc"),
    (["env", "density", "--ecef", "6778137", "0", "0", "--model", "exponential", "--rho0",
      "1e-12", "--h0", "4e5", "--scale-height", "0"], "--scale-height"),
])
def test_bad_input_exit_2_one_line(capsys, argv, word):
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse errors
        rc = e.code
    _, err = capsys.readouterr()
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and word in lines[0], err
