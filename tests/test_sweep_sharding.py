"""The batch axis sharded over 4 forced host devices gives the unsharded results."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import xarray as xr

from tether_jax.studies import load_sweep, parse_config, run_config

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


def test_sharded_over_four_devices_equals_unsharded(tmp_path):
    out, out_gspmd = tmp_path / "sharded", tmp_path / "gspmd"
    env = dict(
        os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4", JAX_PLATFORMS="cpu"
    )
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
