"""``tether-jax sweep``: kill -9 mid-way, rerun, identical dataset; one-line errors."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from tether_jax.cli import main
from tether_jax.studies import load_config, load_sweep, run_config

# 6 chunks of 4 members, each chunk about half a second on one CPU core: long enough to
# kill the process between the first finished chunk and the last.
SLOW = """
[sweep]
model = "oscillator"
chunk_size = 4
[model]
t_end = 1000.0
n_out = 11
rtol = 1e-12
atol = 1e-12
max_steps = 200000
[grid]
omega = {start = 0.8, stop = 1.2, num = 6}
zeta = [0.0, 0.001, 0.002, 0.004]
"""


def _cli(*args):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "tether_jax", "sweep", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
    )


def test_sigkill_then_rerun_resumes_to_identical_dataset(tmp_path):
    cfg = tmp_path / "slow.toml"
    cfg.write_text(SLOW)
    out = tmp_path / "out"
    chunks = out / "chunks"
    proc = _cli(str(cfg), "--out", str(out), "--quiet")
    deadline = time.monotonic() + 240
    while not list(chunks.glob("chunk_*.nc")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no chunk finished in time"
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    done = sorted(p.name for p in chunks.glob("chunk_*.nc"))
    assert 1 <= len(done) < 6, done
    assert not (out / "sweep.nc").exists()

    rerun = _cli(str(cfg), "--out", str(out), "--quiet")
    stdout, stderr = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, stderr
    report = json.loads(stdout)
    assert report["n_resumed_chunks"] == len(done) and report["n_chunks"] == 6
    assert report["n_failed"] == 0 and report["n_members"] == 24

    reference = run_config(load_config(cfg), progress=False).dataset  # uninterrupted, in memory
    xr.testing.assert_identical(load_sweep(out), reference)
    assert not list(chunks.glob(".*tmp*"))


def test_changed_config_on_same_folder_is_refused(tmp_path, capsys):
    cfg = tmp_path / "a.toml"
    cfg.write_text(
        '[sweep]\nmodel = "oscillator"\n[model]\nn_out = 3\n[grid]\nomega = [1.0, 2.0]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "--quiet", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)  # --json: the same one object
    assert report["n_members"] == 2 and Path(report["dataset"]).exists()
    cfg.write_text(
        '[sweep]\nmodel = "oscillator"\n[model]\nn_out = 3\n[grid]\nomega = [1.0, 3.0]\n'
    )
    assert main(["sweep", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tether-jax: error: output folder") and "different sweep" in err
    assert err.count("\n") == 1


def test_format_zarr(tmp_path, capsys):
    cfg = tmp_path / "a.toml"
    cfg.write_text(
        '[sweep]\nmodel = "oscillator"\n[model]\nn_out = 3\n[grid]\nomega = [1.0, 2.0]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "--quiet", "--format", "zarr"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["dataset"] == str(out / "sweep.zarr") and not (out / "sweep.nc").exists()
    reference = run_config(load_config(cfg), progress=False).dataset
    xr.testing.assert_identical(load_sweep(out), reference)
    with pytest.raises(SystemExit) as e:  # argparse's one-line error
        main(["sweep", str(cfg), "--out", str(out), "--quiet", "--format", "hdf5"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "argument --format: invalid choice: 'hdf5'" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('[sweep]\nmodel = "oscillator"\n[grid]\nomega = [1.0, "a"]\n', "grid.omega[1] must be"),
        ('[sweep]\nmodel = "oscillator"\n[grid]\nomega = [-1.0]\n', "`omega` must be > 0"),
        ("[sweep\n", "invalid TOML"),
    ],
)
def test_bad_config_is_one_line_exit_2(tmp_path, capsys, text, match):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tether-jax: error: ") and match in err and err.count("\n") == 1
    assert str(cfg) in err


def test_member_batch_flag(tmp_path, capsys):
    """``--member-batch 1`` (members one by one): the same dataset as the vmapped default
    to rounding; a negative value is a one-line exit 2 naming the flag."""
    cfg = tmp_path / "a.toml"
    cfg.write_text(
        '[sweep]\nmodel = "oscillator"\n[model]\nn_out = 3\n[grid]\nomega = [1.0, 2.0, 3.0]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "--quiet", "--member-batch", "1"]) == 0
    capsys.readouterr()
    reference = run_config(load_config(cfg), progress=False).dataset
    xr.testing.assert_allclose(load_sweep(out), reference, rtol=1e-12, atol=1e-12)
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "o2"), "--quiet",
                 "--member-batch", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--member-batch must be >= 0" in err and err.count("\n") == 1
