"""The ``tether-jax tow`` command line: contracts and every bad-input path."""

import json
import subprocess
import sys

import numpy as np
import pytest

from tether_jax.cli import main


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_frequencies_json(capsys):
    rc, out, err = _run(capsys, "tow", "frequencies", "--l1", "30", "--F", "2", "--json")
    assert rc == 0
    d = json.loads(out)
    assert np.asarray(d["A"]).shape == (3, 3) and np.asarray(d["B"]).shape == (3, 3)
    w2 = d["omega_squared"]
    assert w2 == sorted(w2) and np.allclose(
        np.sqrt(w2), [0.0161528, 0.0249680, 0.0350765], rtol=1e-5
    )


def test_equilibria_json_from_params_file(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"l1": 900.0, "F": 0.3}))
    rc, out, _ = _run(capsys, "tow", "equilibria", "--params", str(f), "--json")
    assert rc == 0
    d = json.loads(out)
    assert np.isclose(d["critical_length"], 401.502, rtol=1e-5)
    alphas = [e["alpha"] for e in d["equilibria"]]
    assert len(alphas) == 3 and np.isclose(alphas[2], 1.10462, atol=1e-4)
    for e in d["equilibria"]:
        assert -np.pi / 2 < e["alpha"] <= np.pi / 2 and abs(e["theta"]) < np.pi / 2
        assert isinstance(e["stable"], bool)


def test_override_beats_params_file(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"l1": 900.0}))
    rc, out, _ = _run(capsys, "tow", "equilibria", "--params", str(f), "--l1", "100", "--json")
    assert rc == 0 and len(json.loads(out)["equilibria"]) == 1


def test_simulate_json_and_files(tmp_path, capsys):
    rc, out, _ = _run(
        capsys,
        "tow",
        "simulate",
        "--l1",
        "30",
        "--F",
        "2",
        "--theta0",
        "0.1",
        "--alpha0",
        "0.3",
        "--t-end",
        "300",
        "--n-out",
        "3",
        "--json",
        "--out",
        str(tmp_path),
    )
    assert rc == 0
    d = json.loads(out)
    assert d["t"] == [0.0, 150.0, 300.0]
    for k in ("theta", "alpha", "phi", "tension"):
        assert len(d[k]) == 3
    assert d["theta"][0] == 0.1 and d["alpha"][0] == 0.3
    assert (tmp_path / "tow_paper.csv").exists() and (tmp_path / "tow_paper.png").exists()


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["tow", "equilibria", "--m1", "-5"], "m1"),
        (["tow", "equilibria", "--l1", "0"], "l1"),
        (["tow", "equilibria", "--l1", "nan"], "--l1"),
        (["tow", "frequencies", "--F", "inf"], "--F"),
        (["tow", "frequencies", "--orbit-radius", "1000"], "orbit_radius"),
        (["tow", "simulate", "--t-end", "-1"], "--t-end"),
        (["tow", "simulate", "--n-out", "1"], "--n-out"),
        (["tow", "simulate", "--rtol", "0"], "--rtol"),
        (["tow", "simulate", "--theta0", "abc"], "--theta0"),
        (["tow", "simulate", "--model", "quantum"], "--model"),
        (["tow", "frobnicate"], "frobnicate"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse errors
        rc = e.code
    out = capsys.readouterr()
    assert rc == 2
    assert out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.err


class _Ran(Exception):
    pass


@pytest.mark.parametrize("model", ["paper", "spatial"])
@pytest.mark.parametrize("where", ["under_file", "file"])
def test_simulate_bad_out_exits_2_before_the_run(tmp_path, capsys, monkeypatch, model, where):
    """``--out`` that cannot be a folder (a path under a regular file, or the file itself):
    exit 2, one line naming --out, before anything is solved (no NotADirectoryError
    traceback after the run)."""
    import tether_jax.tow.planar as planar
    import tether_jax.tow.spatial as spatial

    def ran(*a, **k):
        raise _Ran

    monkeypatch.setattr(planar, "simulate", ran)
    monkeypatch.setattr(spatial, "simulate_spatial", ran)
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    out = blocker / "sub" if where == "under_file" else blocker
    rc, stdout, err = _run(capsys, "tow", "simulate", "--model", model, "--t-end", "10",
                           "--n-out", "3", "--out", str(out))
    assert rc == 2 and stdout == "" and "Traceback" not in err
    assert err.startswith("tether-jax: error: --out: ") and err.count("\n") == 1, err
    assert str(out) in err and blocker.read_text() == "x"


def test_simulate_out_folder_is_created_with_parents(tmp_path, capsys, monkeypatch):
    import tether_jax.tow.planar as planar

    def ran(*a, **k):
        raise _Ran

    monkeypatch.setattr(planar, "simulate", ran)
    out = tmp_path / "new" / "nested"
    with pytest.raises(_Ran):  # the folder exists when the run starts
        main(["tow", "simulate", "--out", str(out)])
    assert out.is_dir()


@pytest.mark.parametrize(
    "content,needle",
    [
        ('{"l9": 1}', "l9"),
        ('{"m2": "heavy"}', "m2"),
        ('{"m3": -1}', "m3"),
        ("[1, 2]", "object"),
        ("{not json", "JSON"),
        (None, "cannot read"),
    ],
)
def test_bad_params_file(tmp_path, capsys, content, needle):
    f = tmp_path / "p.json"
    if content is not None:
        f.write_text(content)
    rc, out, err = _run(capsys, "tow", "equilibria", "--params", str(f), "--json")
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_console_script_prints_only_json():
    r = subprocess.run(
        [sys.executable, "-m", "tether_jax", "tow", "frequencies", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    json.loads(r.stdout)  # exactly one JSON object, nothing else on stdout


def test_spatial_beads_beyond_memory_exit_2(capsys):
    """--beads is checked against what fits (the dense KKT system), before any solve."""
    assert main(["tow", "simulate", "--model", "spatial", "--tether", "beads",
                 "--beads", "100000", "--t-end", "1", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tether-jax: error: --beads = 100000 does not fit in memory")
    assert "the largest value that fits is" in err and err.count("\n") == 1
