"""Gravity terms shared by the planar and spatial tows."""

import jax.numpy as jnp


def tidal_f(R, r):
    """``1/|r e_y + R| - 1/r + y/r^2``, evaluated without cancellation [1/m]."""
    u = R / r
    s = 2.0 * u[..., 1] + jnp.sum(u * u, axis=-1)
    return (jnp.expm1(-0.5 * jnp.log1p(s)) + u[..., 1]) / r
