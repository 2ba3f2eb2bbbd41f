"""float64 policy (stated once, here and in README).

tether_jax turns on ``jax_enable_x64`` when it is imported: orbits are 7e6 m and tethers
need millimetres, so float32 is never silently used. A user who really wants to keep
JAX's float32 default sets the environment variable ``TETHER_JAX_NO_X64=1`` before the
import; every public entry point that integrates or solves then raises ``RuntimeError``
through :func:`require_x64` instead of returning a degraded result.
"""

import os

import jax

if os.environ.get("TETHER_JAX_NO_X64", "") != "1":
    jax.config.update("jax_enable_x64", True)


def require_x64() -> None:
    """Raise ``RuntimeError`` unless JAX runs in float64 mode."""
    if not jax.config.jax_enable_x64:
        raise RuntimeError(
            "tether_jax needs float64: unset TETHER_JAX_NO_X64 or call "
            "jax.config.update('jax_enable_x64', True) before using it."
        )
