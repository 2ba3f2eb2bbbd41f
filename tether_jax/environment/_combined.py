"""Gravity + co-rotating atmosphere drag for point masses integrated in ECI."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._atmosphere import AbstractAtmosphere, drag_acceleration, NoAtmosphere
from ._frames import EARTH_ROTATION_RATE
from ._gravity import AbstractGravity, PointMassGravity


class OrbitalEnvironment(eqx.Module):
    """The external accelerations of the deployment paper's eq. (15), in ECI.

    ``w = g(r, t) - c rho(r, t) |v_rel| v_rel`` with ``v_rel = v - omega_E z x r``: gravity
    is evaluated in Earth-fixed axes and rotated back, the density at the Earth-fixed
    position at time ``t``.

    Attributes:
        gravity: any :class:`AbstractGravity` (default point mass).
        atmosphere: any :class:`AbstractAtmosphere` (default vacuum).
        omega: Earth rotation rate for the co-rotating atmosphere [rad/s].

    Example:
        >>> import tether_jax.environment as env
        >>> e = env.OrbitalEnvironment(env.J2Gravity(), env.GOSTAtmosphere())
        >>> r, v = env.kepler_to_rv(300e3, 300e3, 1.0, 0.0, 0.0, 0.0)
        >>> e.acceleration_eci(0.0, r, v, 0.01).shape
        (3,)
    """

    gravity: AbstractGravity = PointMassGravity()
    atmosphere: AbstractAtmosphere = NoAtmosphere()
    omega: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=EARTH_ROTATION_RATE)

    def acceleration_eci(self, t_j2000: Float[ArrayLike, ""], r_eci: Float[ArrayLike, "... 3"],
                         v_eci: Float[ArrayLike, "... 3"],
                         ballistic_coefficient: Float[ArrayLike, "..."]) -> Float[Array, "... 3"]:
        """Gravity plus drag [m/s^2], ECI axes.

        Args:
            t_j2000: time [s since J2000 UTC].
            r_eci: positions [m], ``(..., 3)``.
            v_eci: inertial velocities [m/s], ``(..., 3)``.
            ballistic_coefficient: ``c = Cd A / (2 m)`` [m^2/kg], ``(...)`` or scalar.
        """
        r = jnp.asarray(r_eci, dtype=float)
        rho = self.atmosphere.density_eci(r, t_j2000)
        drag = drag_acceleration(r, v_eci, rho, ballistic_coefficient, self.omega)
        return self.gravity.acceleration_eci(r, t_j2000) + drag
