"""Low-precision solar ephemeris (Astronomical Almanac), in the package's ECI frame."""

import math

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._frames import _rotate_z

AU = 149597870700.0
"""Astronomical unit [m]."""

_DEG = math.pi / 180.0
_ARCSEC = _DEG / 3600.0


def sun_direction_mod(t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "... 3"]:
    """Unit vector to the Sun in mean-equator, mean-equinox-of-date axes.

    The Astronomical Almanac's low-precision formulae (section C, "Sun"): mean longitude
    ``L = 280.460 + 0.9856474 n`` deg, mean anomaly ``g = 357.528 + 0.9856003 n`` deg,
    ecliptic longitude ``L + 1.915 sin g + 0.020 sin 2g``, latitude 0, obliquity
    ``23.439 - 4e-7 n`` deg, with ``n`` days from J2000 (UTC used for TT, 64 s off).
    Stated accuracy 0.01 deg from 1950 to 2050.

    Args:
        t_j2000: seconds since J2000 [s], any shape.

    Returns:
        ``(..., 3)`` unit vectors.
    """
    n = jnp.asarray(t_j2000, dtype=float) / 86400.0
    L = (280.460 + 0.9856474 * n) * _DEG
    g = (357.528 + 0.9856003 * n) * _DEG
    lam = L + (1.915 * jnp.sin(g) + 0.020 * jnp.sin(2.0 * g)) * _DEG
    eps = (23.439 - 4.0e-7 * n) * _DEG
    return jnp.stack([jnp.cos(lam), jnp.cos(eps) * jnp.sin(lam), jnp.sin(eps) * jnp.sin(lam)],
                     axis=-1)


def sun_distance(t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Earth-Sun distance [m] (Astronomical Almanac low-precision formula, ~1e-4 relative)."""
    n = jnp.asarray(t_j2000, dtype=float) / 86400.0
    g = (357.528 + 0.9856003 * n) * _DEG
    return AU * (1.00014 - 0.01671 * jnp.cos(g) - 0.00014 * jnp.cos(2.0 * g))


def sun_direction_eci(t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "... 3"]:
    """Unit vector to the Sun in the package's ECI axes (x to the CIO, z the rotation axis).

    :func:`sun_direction_mod` turned from the equinox to the CIO by the accumulated
    precession in right ascension (GMST - ERA = 0.014506" + 4612.156534" T, T in Julian
    centuries), so that :func:`~tether_jax.environment.eci_to_ecef` of the result gives the
    Sun's direction in Earth-fixed axes (the one the GOST bulge needs). Accuracy ~0.01 deg
    (1950-2050) plus the neglected nutation (< 0.005 deg).

    Args:
        t_j2000: seconds since J2000 [s], any shape.

    Returns:
        ``(..., 3)`` unit vectors.

    Example:
        >>> from tether_jax.environment import utc_to_j2000_seconds
        >>> s = sun_direction_eci(utc_to_j2000_seconds("2000-06-21T01:48:00Z"))
        >>> round(float(jnp.degrees(jnp.arcsin(s[2]))), 2)   # solstice: declination = obliquity
        23.44
    """
    t = jnp.asarray(t_j2000, dtype=float)
    big_t = t / (86400.0 * 36525.0)
    eo = (0.014506 + 4612.156534 * big_t + 1.3915817 * big_t**2) * _ARCSEC
    return _rotate_z(sun_direction_mod(t), eo)
