"""The batch axis sharded over 4 forced host devices, in one process or two, gives the
unsharded results."""

import json
import os
import socket
import subprocess
import sys
import textwrap

import numpy as np
import xarray as xr

from tether_jax.studies import load_sweep, parse_config, run_config

from helpers import communicate_all

# 14 members in chunks of 6: 3 chunks, each padded to 8 = 2 members per device.
CONFIG = {
    "sweep": {"model": "oscillator", "chunk_size": 6},
    "model": {"t_end": 30.0, "n_out": 31, "rtol": 1e-10, "atol": 1e-12},
    "grid": {"omega": [0.5, 0.9, 1.3, 1.7, 2.1, 2.5, 40.0], "zeta": [0.0, 0.3]},
}

SCRIPT = """
import json, sys
import jax
from tether_jax.studies import parse_config, run_config
cfg = parse_config(json.loads(sys.argv[1]))
auto = run_config(cfg, out_dir=sys.argv[2], progress=False)
gspmd = run_config(cfg, out_dir=sys.argv[3], progress=False, partition="gspmd")
print(json.dumps({"n_devices": auto.n_devices, "jax_devices": jax.device_count(),
                  "partitions": [auto.partition, gspmd.partition], "n_failed": auto.n_failed}))
"""


def _env(n_devices: int) -> dict[str, str]:
    """Environment of a child process with ``n_devices`` forced CPU devices."""
    return dict(
        os.environ,
        XLA_FLAGS=f"--xla_force_host_platform_device_count={n_devices}",
        JAX_PLATFORMS="cpu",
        PYTHONUNBUFFERED="1",
    )


def test_sharded_over_four_devices_equals_unsharded(tmp_path):
    out, out_gspmd = tmp_path / "sharded", tmp_path / "gspmd"
    env = _env(4)
    cmd = [
        sys.executable,
        "-c",
        textwrap.dedent(SCRIPT),
        json.dumps(CONFIG),
        str(out),
        str(out_gspmd),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    assert info["n_devices"] == 4 and info["jax_devices"] == 4
    assert info["partitions"] == ["shard_map", "gspmd"]

    sharded = load_sweep(out)
    gspmd = load_sweep(out_gspmd)
    cfg = parse_config(CONFIG)
    plain = run_config(cfg, progress=False)
    assert plain.n_devices == 1 and plain.partition == "gspmd"
    assert plain.n_failed == info["n_failed"]
    for ds in (sharded, gspmd):
        assert ds["success"].values.tolist() == plain.dataset["success"].values.tolist()
        for k in ("x_final", "energy_final", "max_abs_x"):
            # same per-member program; only the vectorised batch width differs (2 vs 8)
            np.testing.assert_allclose(
                ds[k].values, plain.dataset[k].values, rtol=1e-12, atol=1e-15
            )
        np.testing.assert_array_equal(ds["num_steps"].values, plain.dataset["num_steps"].values)

    # chunk boundaries do not depend on the device count: 1 device resumes the 4-device run
    resumed = run_config(cfg, out_dir=out, progress=False)
    assert resumed.n_resumed == resumed.n_chunks == 3
    xr.testing.assert_identical(resumed.dataset, sharded)


# The tow, 6 members in chunks of 4 (the second padded from 2), over 2 processes with 2
# CPU devices each: 4 global devices, one member per device and chunk.
TOW = {
    "sweep": {"model": "tow", "chunk_size": 4},
    "model": {"t_end": 300.0, "n_out": 11},
    "grid": {"F": [0.3, 2.0], "l1": [30.0, 300.0, 600.0]},
}

MULTI = """
import json, sys
from pathlib import Path
import jax
from jax.experimental import multihost_utils
pid, port, tmp = int(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
doc = json.loads(sys.argv[4])
jax.distributed.initialize(f"127.0.0.1:{port}", num_processes=2, process_id=pid)
from tether_jax.studies import SweepMismatchError, parse_config, run_config
cfg, out = parse_config(doc), tmp / "out"
first = run_config(cfg, out_dir=out, progress=True)
first.dataset.to_netcdf(tmp / f"proc{pid}.nc", engine="h5netcdf")
multihost_utils.sync_global_devices("dataset saved")
if pid == 0:
    (out / "chunks" / "chunk_00001.nc").unlink()
multihost_utils.sync_global_devices("chunk deleted")
again = run_config(cfg, out_dir=out, progress=False)
errors = []
for other in (  # process 1 runs another sweep, then sees another folder: refused by both
    (parse_config({**doc, "fixed": {"m3": 100.0 + pid}}), None),
    (cfg, out if pid == 0 else tmp / "elsewhere"),
):
    try:
        run_config(other[0], out_dir=other[1], progress=False)
    except SweepMismatchError as e:
        errors.append(str(e))
print(json.dumps({"process_count": jax.process_count(), "devices": jax.device_count(),
                  "n_devices": first.n_devices, "partition": first.partition,
                  "resumed": [first.n_resumed, again.n_resumed], "errors": errors}))
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_processes_after_distributed_initialize_equal_one(tmp_path):
    port = _free_port()
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", textwrap.dedent(MULTI), str(i), str(port), str(tmp_path)]
            + [json.dumps(TOW)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=_env(2),
        )
        for i in range(2)
    ]
    # one process, one device, one member per call: the per-device batch width of the
    # two-process run, hence the same arithmetic (with chunks of 4 on one device, the
    # vectorised width changes the rounding: up to 8e-12 relative in max_abs_phi)
    one = {**TOW, "sweep": {**TOW["sweep"], "chunk_size": 1}}
    try:
        plain = run_config(parse_config(one), progress=False)  # while the two compile
    finally:
        outputs = communicate_all(procs, timeout=400)
    for p, (_, err) in zip(procs, outputs, strict=True):
        assert p.returncode == 0, err
    infos = [json.loads(o.strip().splitlines()[-1]) for o, _ in outputs]
    for info in infos:
        assert info["process_count"] == 2 and info["devices"] == info["n_devices"] == 4
        assert info["partition"] == "shard_map"
        assert info["resumed"] == [0, 1]  # only chunk 1, deleted, was computed again
        assert "process 1 runs a different sweep" in info["errors"][0]
        assert "processes see different finished chunks" in info["errors"][1]
        assert "process 0: [0, 1], process 1: []" in info["errors"][1]
    # the progress bar is process 0's alone
    assert "sweep:" in outputs[0][1] and "sweep:" not in outputs[1][1]

    assert plain.n_devices == 1 and bool(plain.dataset["success"].all())
    written = load_sweep(tmp_path / "out")  # by process 0, chunk 0 resumed
    for i in range(2):  # what each process returned
        ds = xr.load_dataset(tmp_path / f"proc{i}.nc", engine="h5netcdf")
        xr.testing.assert_identical(ds, written)
    reference = plain.dataset.assign_attrs(fingerprint=written.attrs["fingerprint"])
    xr.testing.assert_identical(written, reference)  # bit for bit
