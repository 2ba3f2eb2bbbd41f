"""Atmosphere density models and the drag acceleration.

Every model maps Earth-fixed positions ``r_ecef`` ``(..., 3)`` [m] and times ``t_j2000``
[s since J2000 UTC] to the total mass density [kg/m^3] of shape ``(...)``. Heights are
geodetic, above the WGS-84 ellipsoid (:func:`~tether_jax.environment.geodetic_altitude`).
"""

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ._util import check_nonnegative, check_positive, with_time_shape
from ._vallado_data import VALLADO_TABLE
from ._frames import EARTH_ROTATION_RATE, _omega_cross, _safe_norm, eci_to_ecef, geodetic_altitude


class AbstractAtmosphere(eqx.Module):
    """An upper-atmosphere density model co-rotating with the Earth."""

    @abc.abstractmethod
    def density(self, r_ecef: Float[ArrayLike, "... 3"], t_j2000: Float[ArrayLike, "..."]
                ) -> Float[Array, "..."]:
        """Mass density [kg/m^3] at ECEF positions [m] ``(..., 3)`` and times [s]."""

    def density_eci(self, r_eci: Float[ArrayLike, "... 3"], t_j2000: Float[ArrayLike, "..."]
                    ) -> Float[Array, "..."]:
        """Mass density [kg/m^3] at ECI positions [m] ``(..., 3)`` and times [s]."""
        return self.density(eci_to_ecef(r_eci, t_j2000), t_j2000)


class NoAtmosphere(AbstractAtmosphere):
    """Vacuum: density 0 everywhere."""

    def density(self, r_ecef, t_j2000=0.0):
        r = jnp.asarray(r_ecef, dtype=float)
        return with_time_shape(jnp.zeros(r.shape[:-1]), jnp.asarray(t_j2000, dtype=float))


class ExponentialAtmosphere(AbstractAtmosphere):
    """One exponential layer: ``rho = rho0 exp(-(h - h0) / scale_height)``, h geodetic.

    No clamp: the formula is evaluated at every height (it grows below ``h0``).

    Attributes:
        rho0: density at the reference height [kg/m^3], ``>= 0``.
        h0: reference height above WGS-84 [m].
        scale_height: [m], ``> 0``.

    Example:
        >>> atm = ExponentialAtmosphere(rho0=3.7e-12, h0=400e3, scale_height=58.5e3)
        >>> float(atm.density(jnp.array([6378137.0 + 400e3, 0.0, 0.0]), 0.0))
        3.7e-12
    """

    rho0: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    h0: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    scale_height: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        check_nonnegative("rho0", self.rho0)
        check_positive("scale_height", self.scale_height)

    def density(self, r_ecef, t_j2000=0.0):
        h = geodetic_altitude(r_ecef)
        rho = self.rho0 * jnp.exp(-(h - self.h0) / self.scale_height)
        return with_time_shape(rho, jnp.asarray(t_j2000, dtype=float))


class PiecewiseExponentialAtmosphere(AbstractAtmosphere):
    """Piecewise exponential table; the default is Vallado (2013) Table 8-4, 0-1000 km.

    ``rho = rho0_k exp(-(h - h0_k)/H_k)`` for ``h0_k <= h < h0_{k+1}``, h geodetic.
    Clamp (documented, no error): below the first base height the first layer is
    extrapolated; above the last base height (1000 km for Vallado) the last layer is.

    Attributes:
        base_height: ``h0_k`` [m], increasing, shape ``(layers,)``.
        base_density: ``rho0_k`` [kg/m^3], shape ``(layers,)``.
        scale_height: ``H_k`` [m], shape ``(layers,)``.
    """

    base_height: Float[Array, " layers"] = eqx.field(
        converter=jnp.asarray, default_factory=lambda: np.array([r[0] for r in VALLADO_TABLE]))
    base_density: Float[Array, " layers"] = eqx.field(
        converter=jnp.asarray, default_factory=lambda: np.array([r[1] for r in VALLADO_TABLE]))
    scale_height: Float[Array, " layers"] = eqx.field(
        converter=jnp.asarray, default_factory=lambda: np.array([r[2] for r in VALLADO_TABLE]))

    def __check_init__(self):
        shapes = {self.base_height.shape, self.base_density.shape, self.scale_height.shape}
        if len(shapes) != 1 or self.base_height.ndim != 1:
            raise ValueError(f"`base_height`, `base_density`, `scale_height` must be 1-D of one "
                             f"length, got shapes {sorted(shapes)}.")
        check_nonnegative("base_density", self.base_density)
        check_positive("scale_height", self.scale_height)

    def density_at_height(self, h: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Density [kg/m^3] at geodetic heights [m]."""
        h = jnp.asarray(h, dtype=float)
        k = jnp.clip(jnp.searchsorted(self.base_height, h, side="right") - 1, 0,
                     self.base_height.shape[0] - 1)
        return self.base_density[k] * jnp.exp(-(h - self.base_height[k]) / self.scale_height[k])

    def density(self, r_ecef, t_j2000=0.0):
        rho = self.density_at_height(geodetic_altitude(r_ecef))
        return with_time_shape(rho, jnp.asarray(t_j2000, dtype=float))


def vallado_atmosphere() -> PiecewiseExponentialAtmosphere:
    """Vallado's exponential table (Fundamentals of Astrodynamics, 4th ed., Table 8-4)."""
    return PiecewiseExponentialAtmosphere()


def drag_acceleration(r_eci: Float[ArrayLike, "... 3"], v_eci: Float[ArrayLike, "... 3"],
                      rho: Float[ArrayLike, "..."], ballistic_coefficient: Float[ArrayLike, "..."],
                      omega: Float[ArrayLike, ""] = EARTH_ROTATION_RATE) -> Float[Array, "... 3"]:
    """Drag in an atmosphere co-rotating with the Earth: ``a = -c rho |v_rel| v_rel``.

    ``v_rel = v - omega z_hat x r``. The ballistic coefficient follows the deployment paper:
    ``c = Cd A / (2 m)`` [m^2/kg], so that ``a = -(1/2) Cd (A/m) rho |v_rel| v_rel``; the
    paper's values equal ``A/m`` (Cd = 2): capsule 0.289 m^2/kg = pi (1.25 m)^2 / 17 kg,
    tether ``l D / m'`` = 5.2 m^2/kg.

    Works in any frame whose z axis is the rotation axis: with ECI ``r``/``v`` (inertial
    velocity) the result is in ECI axes. Gradient finite at ``v_rel = 0``.

    Args:
        r_eci: position [m], ``(..., 3)``.
        v_eci: inertial velocity [m/s], ``(..., 3)``.
        rho: density [kg/m^3], ``(...)``.
        ballistic_coefficient: ``c`` [m^2/kg], ``(...)`` or scalar.
        omega: Earth rotation rate [rad/s].

    Returns:
        Acceleration [m/s^2], ``(..., 3)``, same axes as ``r_eci``.

    Example:
        >>> a = drag_acceleration(jnp.array([6.7e6, 0, 0]), jnp.array([0, 7.7e3, 0]), 1e-11, 0.01)
        >>> bool(a[1] < 0)
        True
    """
    r = jnp.asarray(r_eci, dtype=float)
    v = jnp.asarray(v_eci, dtype=float)
    v_rel = v - _omega_cross(r, omega)
    k = jnp.asarray(ballistic_coefficient, dtype=float) * jnp.asarray(rho, dtype=float)
    return -(k * _safe_norm(v_rel))[..., None] * v_rel
