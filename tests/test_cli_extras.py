"""``tether-jax --version``, size arguments checked before allocation, progress only on a
terminal, and ``sweep`` across 2 processes from the command line."""

import json
import os
import socket
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import tether_jax
from tether_jax.cli import main
from tether_jax.studies import load_sweep

from helpers import communicate_all

ROOT = Path(__file__).resolve().parents[1]


def _run(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    out, err = capsys.readouterr()
    return e.value.code, out, err


def test_version(capsys):
    code, out, _ = _run(["--version"], capsys)
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert code == 0 and out.strip() == f"tether-jax {version}" == f"tether-jax {tether_jax.__version__}"


@pytest.mark.parametrize(
    "argv, name",
    [
        (["tow", "simulate", "--n-out", "100000000"], "--n-out"),
        (["deploy", "--n-max", "40", "--n-out", "100000000"], "--n-out"),
        (["deploy", "--n-max", "10000000000"], "--n-max"),
        (["deployed", "--n", "10000000000"], "--n"),
        (["optimise", "tow", "--grid-points", "40"], "--grid-points"),
        (["optimise", "tow", "--robust", "100000000"], "--robust"),
        (["optimise", "deploy", "--verify-n-max", "100000000000"], "--verify-n-max"),
        (["optimise", "tow", "--steps", "100000000000"], "--steps"),
    ],
)
def test_size_arguments_checked_before_allocation(argv, name, capsys):
    # exit 2 at once (nothing compiled or allocated), one line naming the argument and the
    # largest value that fits, and that value passes the same check
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"tether-jax: error: {name} = ") and "does not fit in memory" in err
    largest = int(err.rsplit("the largest value that fits is ", 1)[1])
    assert largest >= (3 if name == "--verify-n-max" else 2)


def _toml(path: Path, body: str) -> str:
    path.write_text(body)
    return str(path)


@pytest.mark.parametrize(
    "body, word",
    [
        ('[sweep]\nmodel = "oscillator"\nsamples = 40000000\n'
         '[dispersions]\nomega = {dist = "uniform", low = 0.5, high = 2.0}\n', "sweep.samples"),
        ('[sweep]\nmodel = "oscillator"\nchunk_size = 1000000000000\n'
         '[grid]\nomega = [0.5, 1.0]\n', "sweep.chunk_size"),
    ],
)
def test_sweep_sizes_checked(body, word, tmp_path, capsys):
    cfg = _toml(tmp_path / "big.toml", body)
    assert main(["sweep", cfg, "--out", str(tmp_path / "o")]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and word in err and "the largest value that fits is" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--distributed", "--num-processes", "2"], "do not combine"),
        (["--coordinator", "127.0.0.1:1234"], "go together"),
        (["--coordinator", "nohost", "--num-processes", "2", "--process-id", "0"], "HOST:PORT"),
        (["--coordinator", "h:1", "--num-processes", "2", "--process-id", "2"], "--process-id"),
        (["--coordinator", "h:1", "--num-processes", "0", "--process-id", "0"],
         "--num-processes"),
    ],
)
def test_sweep_distributed_bad_flags(argv, word, capsys):
    cfg = str(ROOT / "experiments" / "configs" / "sweep_oscillator.toml")
    assert main(["sweep", cfg, *argv]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and word in err


class _Ran(Exception):
    pass


@pytest.mark.parametrize(
    "argv, entry",
    [
        (["deploy", "--n-max", "2"], ("tether_jax.tether", "deploy")),
        (["deployed", "--n", "3"], ("tether_jax.tether", "simulate_chain")),
        (["sweep", str(ROOT / "experiments" / "configs" / "sweep_oscillator.toml")],
         ("tether_jax.studies", "run_config")),
        (["optimise", "tow", "--steps", "1"], ("tether_jax.design", "tow_report")),
        (["optimise", "deploy", "--steps", "1"], ("tether_jax.design", "deploy_report")),
        (["optimise", "deploy", "--model", "chain", "--steps", "1"],
         ("tether_jax.design", "chain_deploy_report")),
    ],
)
def test_bad_out_exits_2_before_the_run(argv, entry, tmp_path, capsys, monkeypatch):
    """Every command with ``--out``: a path that cannot be a folder (under a regular file)
    exits 2 with one line naming --out before the run (its entry point is never called)."""
    import importlib

    def ran(*a, **k):
        raise _Ran

    monkeypatch.setattr(importlib.import_module(entry[0]), entry[1], ran)
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    out = blocker / "sub"
    assert main([*argv, "--out", str(out)]) == 2
    stdout, err = capsys.readouterr()
    assert stdout == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"tether-jax: error: --out: cannot create {str(out)!r}"), err


SWEEP = """
[sweep]
model = "oscillator"
chunk_size = 4
[model]
t_end = 30.0
n_out = 31
rtol = 1e-10
atol = 1e-12
[grid]
omega = [0.5, 0.9, 1.3, 1.7, 2.1]
zeta = [0.0, 0.3]
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict[str, str]:
    env = dict(os.environ, JAX_PLATFORMS="cpu", PYTHONUNBUFFERED="1")
    env.pop("XLA_FLAGS", None)  # one CPU device per process
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _cli(*args):
    return subprocess.Popen(
        [sys.executable, "-m", "tether_jax", "sweep", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
        cwd=ROOT,
    )


def test_sweep_cli_two_processes_equal_one(tmp_path):
    cfg = _toml(tmp_path / "osc.toml", SWEEP)
    port = _free_port()
    two = [
        _cli(cfg, "--out", str(tmp_path / "two"), "--coordinator", f"127.0.0.1:{port}",
             "--num-processes", "2", "--process-id", str(i), "--progress")
        for i in range(2)
    ]
    one = _cli(cfg, "--out", str(tmp_path / "one"))  # captured output: no progress bar
    procs = [*two, one]
    outputs = communicate_all(procs, timeout=300)
    for p, (_, err) in zip(procs, outputs, strict=True):
        assert p.returncode == 0, err
    infos = [json.loads(o.strip().splitlines()[-1]) for o, _ in outputs]
    assert [i["n_processes"] for i in infos] == [2, 2, 1]
    assert [i["n_devices"] for i in infos] == [2, 2, 1]
    assert all(i["n_members"] == 10 and i["n_failed"] == 0 for i in infos)
    # the bar: process 0's alone with --progress; none when the output is captured
    assert "sweep:" in outputs[0][1] and "sweep:" not in outputs[1][1]
    assert "sweep:" not in outputs[2][1]

    a, b = load_sweep(tmp_path / "two"), load_sweep(tmp_path / "one")
    assert a.attrs == b.attrs
    xr.testing.assert_identical(a.coords.to_dataset(), b.coords.to_dataset())
    assert sorted(a.data_vars) == sorted(b.data_vars)
    for k in a.data_vars:
        if a[k].dtype.kind == "f":
            # 2 members per device against a vectorised batch of 4: rounding only
            np.testing.assert_allclose(a[k].values, b[k].values, rtol=1e-11, atol=1e-14)
        else:
            np.testing.assert_array_equal(a[k].values, b[k].values)


def test_progress_only_on_a_terminal_or_forced(capsys):
    from argparse import Namespace

    from tether_jax.cli._common import progress_callback, show_progress

    assert not show_progress(Namespace())  # captured by pytest: no terminal
    assert not show_progress(Namespace(quiet=True, progress=True))
    callback, close = progress_callback(Namespace(quiet=False), 3, "optimise tow")
    assert callback is None
    close()
    callback, close = progress_callback(Namespace(progress=True), 3, "optimise tow")
    for k in range(3):
        callback(k, {"objective": np.asarray(0.25)})
    close()
    err = capsys.readouterr().err
    assert "optimise tow" in err and "3/3" in err and "objective=0.25" in err


def test_deployed_progress_bar_on_request(capsys):
    # the solver's tqdm meter on stderr (forced: pytest captures the output), JSON intact
    assert main(["deployed", "--n", "3", "--t-end", "20", "--n-out", "2", "--json",
                 "--gravity", "point", "--atmosphere", "none", "--progress"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["success"] is True
    assert "100.00%" in err
