"""Small private helpers shared by the environment modules."""

import numpy as np

from .._misc import concrete


def check_positive(name: str, x) -> None:
    """Raise ``ValueError`` naming ``name`` if a concrete ``x`` is not finite and > 0."""
    v = concrete(x)
    if v is not None and not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ValueError(f"`{name}` must be finite and > 0, got {v.tolist()}.")


def check_nonnegative(name: str, x) -> None:
    """Raise ``ValueError`` naming ``name`` if a concrete ``x`` is not finite and >= 0."""
    v = concrete(x)
    if v is not None and not (np.all(np.isfinite(v)) and np.all(v >= 0)):
        raise ValueError(f"`{name}` must be finite and >= 0, got {v.tolist()}.")


def broadcast_arrays(*xs):
    """``jnp.broadcast_arrays`` made explicit (allowed under rank-promotion 'raise')."""
    import jax.numpy as jnp

    xs = [jnp.asarray(x) for x in xs]
    shape = jnp.broadcast_shapes(*(x.shape for x in xs))
    return [jnp.broadcast_to(x, shape) for x in xs]


def with_time_shape(value, t):
    """Broadcast ``value`` ``(...)`` explicitly against a time array ``t``."""
    return broadcast_arrays(value, t)[0]
