"""Thrust profiles of the tug: ``F(t)`` [N] for ``t`` [s] from the start of the run.

:class:`ThrustProfile` is piecewise linear: knots ``t`` [s] (strictly increasing, from
``t[0] >= 0``) and thrusts ``F`` [N] (``>= 0``); ``F(t)`` is linear between knots, the first
value before ``t[0]`` and the last value held after ``t[-1]``. Both knot arrays are traced
fields, so a profile is differentiable with respect to its thrusts *and* its times (the
design variables of a manoeuvre), and ``jit``/``vmap`` see new values without
recompiling. :meth:`ThrustProfile.smooth_ramp` expresses the C2 ramp of the tow design
(:class:`tether_jax.design.ThrustRamp`) as one; :meth:`ThrustProfile.from_json` reads
the ``{"t": [...], "F": [...]}`` object of ``tether-jax tow simulate --thrust-profile``.

Example:
    >>> p = ThrustProfile([0.0, 100.0, 300.0], [0.0, 2.0, 1.0])
    >>> [round(float(p(t)), 3) for t in (50.0, 200.0, 1e4)]
    [1.0, 1.5, 1.0]
    >>> round(float(p.impulse(400.0)), 3)  # [N s]
    500.0
"""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._misc import concrete




def _array(x) -> Array:
    return jnp.asarray(x, dtype=float)


class ThrustProfile(eqx.Module):
    """Piecewise-linear thrust profile.

    Attributes:
        t: knot times [s], shape ``(knots,)``, strictly increasing, ``t[0] >= 0``.
        F: thrust at the knots [N], shape ``(knots,)``, ``>= 0``.

    Validated at construction when the values are concrete (traced values, e.g. inside a
    ``vmap`` or a gradient, pass): a ``ValueError`` names the field, the knot and the
    allowed range.
    """

    t: Float[Array, " knots"] = eqx.field(converter=_array)
    F: Float[Array, " knots"] = eqx.field(converter=_array)

    def __check_init__(self):
        if self.t.ndim != 1 or self.F.ndim != 1:
            raise ValueError(f"thrust profile: `t` and `F` must be 1-D lists, got shapes "
                             f"{self.t.shape} and {self.F.shape}.")
        if self.t.shape != self.F.shape:
            raise ValueError(f"thrust profile: `t` and `F` must have the same length, got "
                             f"{self.t.shape[0]} and {self.F.shape[0]}.")
        if self.t.shape[0] < 1:
            raise ValueError("thrust profile: at least one knot is needed, got none.")
        t, F = concrete(self.t, float), concrete(self.F, float)
        if t is not None:
            bad = np.flatnonzero(~np.isfinite(t))
            if bad.size:
                raise ValueError(f"thrust profile: t[{bad[0]}] must be finite [s], "
                                 f"got {float(t[bad[0]])!r}.")
            if t[0] < 0:
                raise ValueError(f"thrust profile: t[0] must be >= 0 [s] (seconds from the "
                                 f"start), got {float(t[0])!r}.")
            bad = np.flatnonzero(np.diff(t) <= 0)
            if bad.size:
                i = int(bad[0]) + 1
                raise ValueError(f"thrust profile: `t` must be strictly increasing, got "
                                 f"t[{i}] = {float(t[i])!r} <= t[{i - 1}] = {float(t[i - 1])!r}.")
        if F is not None:
            bad = np.flatnonzero(~(np.isfinite(F) & (F >= 0)))
            if bad.size:
                raise ValueError(f"thrust profile: F[{bad[0]}] must be finite and >= 0 [N], "
                                 f"got {float(F[bad[0]])!r}.")

    @property
    def num_knots(self) -> int:
        return int(self.t.shape[0])

    def _segment(self, time):
        """Index ``i`` of the segment ``[t_i, t_{i+1}]`` holding ``time`` and the
        fraction ``w`` in ``[0, 1]`` along it (clipped outside the knots)."""
        i = jnp.clip(jnp.searchsorted(self.t, time, side="right") - 1, 0, self.num_knots - 2)
        w = jnp.clip((time - self.t[i]) / (self.t[i + 1] - self.t[i]), 0.0, 1.0)
        return i, w

    def __call__(self, time) -> Float[Array, "..."]:
        """``F(time)`` [N] (any shape of ``time`` [s])."""
        time = jnp.asarray(time, dtype=float)
        if self.num_knots == 1:
            return jnp.broadcast_to(self.F[0], time.shape)
        i, w = self._segment(time)
        return self.F[i] + w * (self.F[i + 1] - self.F[i])

    def kinks(self) -> Float[Array, " knots"]:
        """The knot times [s] at which ``F(t)``'s slope changes, ``+inf`` at the others
        (same shape as :attr:`t`; the held values before ``t[0]`` and after ``t[-1]`` have
        zero slope). A solver that ends its steps there (diffrax's ``step_ts``) sees a
        smooth field within each step, so that derivatives with respect to the knots are
        accurate to the solver's tolerance (a kink inside a step is not error-controlled:
        1 % off in a test ODE at rtol 1e-8)."""
        if self.num_knots == 1:
            return jnp.full(1, jnp.inf)
        slope = jnp.diff(self.F) / jnp.diff(self.t)
        zero = jnp.zeros(1)
        left, right = jnp.concatenate([zero, slope]), jnp.concatenate([slope, zero])
        return jnp.where(left != right, self.t, jnp.inf)

    def crossings(self, level) -> Float[Array, " pieces"]:
        """The times [s] at which ``F(t)`` crosses ``level`` [N] strictly inside a linear
        piece ``(t_k, t_{k+1})``, ``+inf`` for the pieces that do not (shape ``(knots -
        1,)``; one ``+inf`` for a constant profile). With :meth:`kinks`, the times a solver
        ends its steps at so that each step is wholly above or below ``level``."""
        if self.num_knots == 1:
            return jnp.full(1, jnp.inf)
        a, b = self.F[:-1] - level, self.F[1:] - level
        cross = a * b < 0
        w = jnp.where(cross, a / jnp.where(cross, a - b, 1.0), 0.0)
        return jnp.where(cross, self.t[:-1] + w * jnp.diff(self.t), jnp.inf)

    def impulse(self, time) -> Float[Array, "..."]:
        """``int_0^time F dt`` [N s] (exact: trapezoids between knots, the held values
        outside them)."""
        time = jnp.asarray(time, dtype=float)
        if self.num_knots == 1:
            return self.F[0] * jnp.maximum(time, 0.0)
        seg = 0.5 * (self.F[1:] + self.F[:-1]) * jnp.diff(self.t)
        cum = jnp.concatenate([jnp.zeros(1), jnp.cumsum(seg)])  # impulse from t[0] to t_k
        i, w = self._segment(time)
        dt = jnp.clip(time, self.t[0], self.t[-1]) - self.t[i]
        inside = cum[i] + dt * (self.F[i] + 0.5 * w * (self.F[i + 1] - self.F[i]))
        before = self.F[0] * jnp.clip(time, 0.0, self.t[0])
        after = self.F[-1] * jnp.maximum(time - self.t[-1], 0.0)
        return before + jnp.where(time > self.t[0], inside, 0.0) + after

    def as_dict(self) -> dict[str, list[float]]:
        """``{"t": [...], "F": [...]}`` (the JSON of ``--thrust-profile``)."""
        return {"t": [float(v) for v in np.asarray(self.t)],
                "F": [float(v) for v in np.asarray(self.F)]}

    @classmethod
    def constant(cls, F) -> "ThrustProfile":
        """A constant thrust ``F`` [N] from ``t = 0`` (the models' ``TowParams.F``)."""
        return cls(jnp.zeros(1), jnp.reshape(jnp.asarray(F, dtype=float), (1,)))

    @classmethod
    def smooth_ramp(cls, level, ramp_time, start_fraction, knots: int = 33) -> "ThrustProfile":
        """The C2 ramp of the tow design, ``F(t) = level (rho + (1 - rho) S(t/tau))``,
        ``S(u) = 6u^5 - 15u^4 + 10u^3`` (:class:`tether_jax.design.ThrustRamp`), sampled
        at ``knots`` equally spaced times on ``[0, tau]`` (exact there; the level held
        after ``tau``). Between knots the linear interpolation is off by at most
        ``max|F''| h^2 / 8 = 5.77 (1 - rho) level / (8 (knots - 1)^2)``, i.e. 0.56 % of
        ``(1 - rho) level`` at the default 33 knots. Differentiable in all three
        arguments.

        Args:
            level: final thrust [N] (>= 0). ramp_time: ``tau`` [s] (> 0).
            start_fraction: ``rho = F(0)/level`` in ``[0, 1]``. knots: >= 2.
        """
        if not isinstance(knots, int) or knots < 2:
            raise ValueError(f"`knots` must be an int >= 2, got {knots!r}.")
        for name, v, ok, rng in (("ramp_time", ramp_time, lambda x: x > 0, "> 0 [s]"),
                                 ("level", level, lambda x: x >= 0, ">= 0 [N]"),
                                 ("start_fraction", start_fraction,
                                  lambda x: 0 <= x <= 1, "in [0, 1]")):
            c = concrete(v, float)
            if c is not None and not (math.isfinite(float(c)) and ok(float(c))):
                raise ValueError(f"`{name}` must be finite and {rng}, got {float(c)!r}.")
        u = jnp.linspace(0.0, 1.0, knots)
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        rho = jnp.asarray(start_fraction, dtype=float)
        return cls(u * ramp_time, level * (rho + (1.0 - rho) * s))

    @classmethod
    def from_json(cls, obj, *, name: str = "thrust profile") -> "ThrustProfile":
        """A profile from ``{"t": [...], "F": [...]}`` (numbers, seconds and newtons).

        Raises:
            ValueError: a missing or unknown key, a value that is not a list of finite
                numbers, or a profile :meth:`__check_init__` refuses; the message names
                ``name``, the key and the knot.
        """
        if not isinstance(obj, dict):
            raise ValueError(f"{name}: must be a JSON object {{\"t\": [...], \"F\": [...]}}, "
                             f"got {type(obj).__name__}.")
        unknown = sorted(set(obj) - {"t", "F"})
        if unknown:
            raise ValueError(f"{name}: unknown key {unknown[0]!r} (allowed: t, F).")
        for key in ("t", "F"):
            if key not in obj:
                raise ValueError(f"{name}: missing key {key!r} (a list of "
                                 f"{'times [s]' if key == 't' else 'thrusts [N]'}).")
            v = obj[key]
            if not isinstance(v, list) or not v:
                raise ValueError(f"{name}: {key!r} must be a non-empty list of numbers, "
                                 f"got {v!r}.")
            for i, x in enumerate(v):
                if isinstance(x, bool) or not isinstance(x, int | float):
                    raise ValueError(f"{name}: {key}[{i}] must be a number, got {x!r}.")
        try:
            return cls(obj["t"], obj["F"])
        except ValueError as e:
            raise ValueError(str(e).replace("thrust profile", name, 1)) from None


def smooth_step(u: Float[Array, "..."]) -> Float[Array, "..."]:
    """C2 smooth step ``6u^5 - 15u^4 + 10u^3`` of ``clip(u, 0, 1)``."""
    u = jnp.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


class ThrustRamp(eqx.Module):
    """Thrust profile ``F(t) = level * (start_fraction + (1 - start_fraction) S(t/ramp_time))``.

    Attributes:
        level: final thrust [N].
        ramp_time: time to reach it [s] (> 0).
        start_fraction: ``F(0) / level`` in ``[0, 1]`` (1: a step at ``t = 0``, no ramp).

    Example:
        >>> ramp = ThrustRamp(2.0, 100.0, 0.25)
        >>> [round(float(ramp(t)), 3) for t in (0.0, 50.0, 100.0, 500.0)]
        [0.5, 1.25, 2.0, 2.0]
    """

    level: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    ramp_time: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    start_fraction: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def __call__(self, t) -> Float[Array, ""]:
        rho = self.start_fraction
        return self.level * (rho + (1.0 - rho) * smooth_step(t / self.ramp_time))

    def profile(self, knots: int = 129):
        """The ramp as a :class:`ThrustProfile` (``knots`` samples on
        ``[0, ramp_time]``, linear between them: off by at most ``0.72 (1 - rho) level /
        (knots - 1)^2``, 0.0044 % of the ramp at 129 knots), for ``tether-jax tow simulate
        --thrust-profile`` and the sweeps' ``thrust_profile``."""
        return ThrustProfile.smooth_ramp(self.level, self.ramp_time, self.start_fraction,
                                         knots=knots)
