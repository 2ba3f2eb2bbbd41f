"""Bounds on the design variables and a smooth minimum for the constraints.

- :class:`Box`: bounds on the physical design variables, enforced by reparametrisation
  (``x = lo + (hi - lo) sigmoid(z)``, or the same on ``log x`` for variables that span
  decades), so the optimiser works on an unconstrained ``z``.
- :func:`soft_min`: a smooth lower bound of ``min(x)`` for the tension constraints.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float


class Box(eqx.Module):
    """Bounds ``lower <= x <= upper`` on named design variables, by reparametrisation.

    Attributes:
        names: variable names (static).
        lower, upper: bounds in physical units, shape ``(vars,)``.
        log: per variable, whether the sigmoid acts on ``log x`` (static; needs
            ``lower > 0``).

    Example:
        >>> box = Box(("l1", "F"), [10.0, 0.1], [200.0, 3.0], (False, True))
        >>> x = box.to_physical(box.to_unconstrained(jnp.array([30.0, 2.0])))
        >>> [round(float(v), 6) for v in x]
        [30.0, 2.0]
    """

    names: tuple[str, ...] = eqx.field(static=True)
    lower: Float[Array, " vars"] = eqx.field(converter=lambda x: jnp.asarray(x, float))
    upper: Float[Array, " vars"] = eqx.field(converter=lambda x: jnp.asarray(x, float))
    log: tuple[bool, ...] = eqx.field(static=True)

    def __check_init__(self):
        n = len(self.names)
        if self.lower.shape != (n,) or self.upper.shape != (n,) or len(self.log) != n:
            raise ValueError(f"`lower`, `upper` and `log` need one entry per name {self.names}.")
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        if not np.all(lo < hi):
            raise ValueError(f"every lower bound must be < its upper bound, got {lo} and {hi}.")
        if any(lg and lv <= 0 for lg, lv in zip(self.log, lo, strict=True)):
            raise ValueError("log-scaled variables need a positive lower bound.")

    def _ends(self):
        lg = jnp.asarray(self.log)
        return (jnp.where(lg, jnp.log(jnp.where(lg, self.lower, 1.0)), self.lower),
                jnp.where(lg, jnp.log(jnp.where(lg, self.upper, 1.0)), self.upper), lg)

    def to_physical(self, z: Float[Array, " vars"]) -> Float[Array, " vars"]:
        """Physical design ``x`` (inside the bounds) from unconstrained ``z``."""
        a, b, lg = self._ends()
        s = a + (b - a) * jax.nn.sigmoid(z)
        return jnp.clip(jnp.where(lg, jnp.exp(s), s), self.lower, self.upper)

    def to_unconstrained(self, x: Float[Array, " vars"]) -> Float[Array, " vars"]:
        """Inverse of :meth:`to_physical`; ``x`` must lie strictly inside the bounds."""
        a, b, lg = self._ends()
        x = jnp.asarray(x, float)
        s = jnp.where(lg, jnp.log(jnp.where(lg, x, 1.0)), x)
        u = (s - a) / (b - a)
        return jnp.log(u) - jnp.log1p(-u)

    def clip(self, x: Float[Array, "... vars"]) -> Float[Array, "... vars"]:
        """``x`` clipped into the bounds."""
        return jnp.clip(x, self.lower, self.upper)

    def as_dict(self, x) -> dict[str, float]:
        """``{name: value}`` of a concrete design."""
        return {k: float(v) for k, v in zip(self.names, np.asarray(x), strict=True)}


def soft_min(x: Float[Array, " n"], scale: float | Float[Array, ""]) -> Float[Array, ""]:
    """Smooth lower bound of ``min(x)``: ``-scale * log(sum(exp(-x / scale)))``.

    It never exceeds ``min(x)`` and is within ``scale * log(n)`` of it, so a constraint
    ``soft_min(T) >= T_min`` is conservative.
    """
    x = jnp.ravel(x)
    return -scale * jax.nn.logsumexp(-x / scale)
