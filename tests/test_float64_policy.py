"""The float64 policy: x64 is on after import; the opt-out makes entry points refuse."""

import os
import subprocess
import sys

import jax.numpy as jnp

import tether_jax as tj

_SNIPPET = """
import jax, tether_jax as tj
print(jax.config.jax_enable_x64)
try:
    tj.tow.simulate(tj.tow.TowParams(), [0.1, 0.0, 0.0], t_end=10.0, n_out=2, model="linear")
except RuntimeError as e:
    print("refused:", e)
"""


def test_import_enables_x64():
    assert jnp.zeros(()).dtype == jnp.float64
    assert tj.tow.simulate(tj.tow.TowParams(), [0.1, 0.0, 0.0], t_end=10.0, n_out=2,
                           model="linear").q.dtype == jnp.float64


def test_opt_out_makes_entry_points_refuse():
    env = dict(os.environ, TETHER_JAX_NO_X64="1", JAX_ENABLE_X64="0")
    r = subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == "False"
    assert lines[1].startswith("refused:") and "float64" in lines[1]


def test_opt_out_cli_is_one_line_exit_2():
    """The command line reports the refusal as a one-line error (no traceback), exit 2;
    the linearisation entry points refuse too."""
    env = dict(os.environ, TETHER_JAX_NO_X64="1", JAX_ENABLE_X64="0")
    r = subprocess.run([sys.executable, "-m", "tether_jax.cli", "tow", "equilibria",
                        "--l1", "900", "--F", "0.3"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.strip().startswith("tether-jax: error:") and "float64" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
