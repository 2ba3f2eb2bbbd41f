"""tether_jax.set_cpu_threads: the CPU runtime started with fewer threads, the process's
CPU affinity restored, a late or out-of-range call refused with the parameter named."""

import os
import subprocess
import sys

import pytest

import tether_jax as tj

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="Linux only")

_SNIPPET = """
import os
import tether_jax as tj
before = sorted(os.sched_getaffinity(0))
tj.set_cpu_threads(1)
import jax.numpy as jnp
print(float(jnp.sum(jnp.arange(4.0))), sorted(os.sched_getaffinity(0)) == before)
try:
    tj.set_cpu_threads(1)
except RuntimeError as e:
    print("refused:", e)
"""


def test_runtime_starts_with_one_thread_and_affinity_is_restored():
    r = subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == "6.0 True"
    assert lines[1].startswith("refused:") and "before JAX's first computation" in lines[1]


@pytest.mark.parametrize("threads", [0, 10_000, 1.5])
def test_out_of_range_threads_are_refused(threads):
    with pytest.raises(ValueError, match="`threads` must be an int in"):
        tj.set_cpu_threads(threads)


def test_cli_flag_starts_the_runtime_before_the_command():
    """``tether-jax --cpu-threads N``: applied before the command modules start JAX (a late
    call would be refused, exit 2), out-of-range values refused with the parameter named."""
    cmd = [sys.executable, "-m", "tether_jax", "--cpu-threads", "1", "tow", "frequencies",
           "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert '"model": "paper"' in r.stdout
    cmd[4] = "0"
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "--cpu-threads: `threads` must be an int in [1," in r.stderr
