"""XLA's CPU loops compiled as one kernel: the backend option added to ``XLA_FLAGS`` at
import (merged with the user's flags, never overriding them), in effect in compiled code,
kept off by the opt-out, and a late import warned about."""

import os
import subprocess
import sys

import pytest

from tether_jax import _config

_OPTION = f"{_config._LOOP_OPTION}={_config._LOOP_BYTES}"

# a loop whose body moves 8 kB a turn: above XLA's default threshold, so hoisted into one
# kernel (a call tagged ``xla_cpu_small_call`` in the compiled HLO) only with the option
_SNIPPET = """
import os, warnings
warnings.simplefilter("error")
if os.environ.get("EARLY_JAX"):
    import jax.numpy as jnp
    jnp.zeros(1).block_until_ready()
import jax, jax.numpy as jnp
try:
    import tether_jax
except RuntimeWarning as w:
    print("warned:", w)
f = lambda x: jax.lax.fori_loop(0, 10, lambda i, x: jnp.sin(x) * 1.5 + x[::-1], x)
print("one kernel:", "xla_cpu_small_call" in jax.jit(f).lower(jnp.ones(1000)).compile().as_text())
print("flags:", os.environ.get("XLA_FLAGS", ""))
"""


def _run(**env):
    base = {k: v for k, v in os.environ.items()
            if k not in ("XLA_FLAGS", "TETHER_JAX_KEEP_XLA_LOOPS")}
    r = subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True,
                       env={**base, **env}, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize(
    "flags, expected",
    [
        ("", f"--xla_backend_extra_options={_OPTION}"),
        ("--xla_force_host_platform_device_count=2",
         f"--xla_force_host_platform_device_count=2 --xla_backend_extra_options={_OPTION}"),
        ("--xla_backend_extra_options=xla_cpu_use_multi_output_fusion",
         f"--xla_backend_extra_options=xla_cpu_use_multi_output_fusion,{_OPTION}"),
        ("--xla_backend_extra_options=", f"--xla_backend_extra_options={_OPTION}"),
        (f"--xla_backend_extra_options={_config._LOOP_OPTION}=0",
         f"--xla_backend_extra_options={_config._LOOP_OPTION}=0"),
    ],
)
def test_flags_are_merged_and_a_user_value_wins(flags, expected):
    assert _config._xla_flags_with_cpu_loops(flags) == expected


def test_import_puts_loops_in_one_kernel():
    out = _run(XLA_FLAGS="--xla_force_host_platform_device_count=2")
    assert "one kernel: True" in out and "warned" not in out
    assert f"--xla_force_host_platform_device_count=2 --xla_backend_extra_options={_OPTION}" in out


def test_opt_out_keeps_xla_default():
    out = _run(TETHER_JAX_KEEP_XLA_LOOPS="1")
    assert "one kernel: False" in out and _config._LOOP_OPTION not in out


def test_import_after_first_computation_warns():
    out = _run(EARLY_JAX="1")
    assert "warned:" in out and "before computing with JAX" in out
    assert "one kernel: False" in out


def test_vectorised_arctangent_is_right_under_our_flags():
    """The XLA flags tether_jax sets keep vectorised elementary functions right. Guard for
    the vector width: ``--xla_cpu_prefer_vector_width=512`` (tried, docs/performance.md)
    miscompiled ``jnp.arctan`` on AVX-512 (jaxlib 0.10.2: off by 1.5 rad on 60 values),
    which zeroed the deploy design's libration samples."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    f = jax.jit(jnp.arctan)
    for n in (9, 12, 60, 64, 129):
        q = np.linspace(-9.0, 30.0, n)
        np.testing.assert_allclose(np.asarray(f(q)), np.arctan(q), rtol=1e-15, atol=1e-16)
