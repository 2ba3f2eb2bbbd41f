"""Time, Earth rotation, frames and Kepler elements.

Conventions (stated once, used everywhere in :mod:`tether_jax.environment`):

- **Time.** Absolute time ``t_j2000`` is in seconds since J2000, 2000-01-01T12:00:00 UTC.
  Leap seconds and UT1 - UTC (< 0.9 s) are ignored: UTC is used as if it were UT1 and as a
  uniform time scale. The resulting Earth-orientation error is at most ~0.9 s of rotation
  (~0.4 km at the equator) and is far below the accuracy of the atmosphere models.
- **ECI** is an Earth-centred inertial frame whose z axis is the Earth's rotation axis and
  whose x axis points to the Celestial Intermediate Origin; precession, nutation and polar
  motion are neglected (J2000 and the frame of date differ by ~15 arcsec in 1999).
- **ECEF** (Earth-fixed, "Greenwich") is ECI rotated about z by the Earth rotation angle
  (IERS 2003 ERA, :func:`earth_rotation_angle`).
- Positions and vectors have shape ``(..., 3)``; every function broadcasts over the leading
  axes and is jit/vmap/grad compatible.
"""

import datetime as _dt
import math
from typing import NamedTuple

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._util import broadcast_arrays

EARTH_ROTATION_RATE = 7.292115e-5
"""Earth rotation rate omega_E [rad/s] used for the co-rotating atmosphere (GOST/IERS value)."""

MU_EARTH = 3.986004418e14
"""Earth's gravitational parameter GM [m^3/s^2] (IERS 2010 / WGS-84 with atmosphere)."""

WGS84_A = 6378137.0
"""WGS-84 semi-major axis [m]."""

WGS84_F = 1.0 / 298.257223563
"""WGS-84 flattening [-]."""

_J2000 = _dt.datetime(2000, 1, 1, 12, 0, 0, tzinfo=_dt.UTC)
_ERA0 = 0.7790572732640  # IERS 2003 ERA at J2000 [rev]
_ERA_RATE = 1.00273781191135448  # [rev per UT1 day]


def utc_to_j2000_seconds(iso: str) -> float:
    """Seconds since J2000 (2000-01-01T12:00:00 UTC) of an ISO 8601 date-time.

    A string without a UTC offset is read as UTC; ``Z`` and offsets such as ``+03:00``
    (e.g. Moscow decree time) are honoured. Leap seconds are ignored.

    Args:
        iso: e.g. ``"1999-09-10T04:15:01.43+03:00"`` or ``"2000-03-20T12:00:00Z"``.

    Returns:
        Seconds since J2000 [s] as a Python float.

    Raises:
        ValueError: if ``iso`` is not an ISO 8601 date-time.

    Example:
        >>> utc_to_j2000_seconds("2000-01-02T12:00:00Z")
        86400.0
    """
    text = iso.strip()
    if text.endswith(("Z", "z")):
        text = text[:-1] + "+00:00"
    try:
        when = _dt.datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(f"`iso` must be an ISO 8601 date-time, got {iso!r}") from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=_dt.UTC)
    return (when - _J2000).total_seconds()


def earth_rotation_angle(t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Earth rotation angle (IERS 2003) [rad], in ``[0, 2 pi)``, with UT1 = UTC.

    ``theta = 2 pi (0.7790572732640 + 1.00273781191135448 d)`` with ``d`` the days since
    J2000. It stands in for Greenwich sidereal time: GMST - ERA is the accumulated precession
    in right ascension, 4612 arcsec per century (about -14 arcsec in September 1999).

    Args:
        t_j2000: seconds since J2000 [s], any shape.

    Returns:
        The angle [rad], same shape.
    """
    d = jnp.asarray(t_j2000, dtype=float) / 86400.0
    # split the day count so the fractional revolution keeps full float64 precision
    frac = _ERA0 + (_ERA_RATE - 1.0) * d + jnp.mod(d, 1.0)
    return 2.0 * math.pi * jnp.mod(frac, 1.0)


def _rotate_z(x: Float[ArrayLike, "... 3"], angle: Float[Array, "..."]) -> Float[Array, "... 3"]:
    """Components of ``x`` in a frame turned by ``angle`` about z (passive rotation)."""
    x = jnp.asarray(x, dtype=float)
    angle = jnp.asarray(angle, dtype=float)
    # cos/sin before broadcasting: one pair per time, not per vector
    x0, x1, x2, c, s = broadcast_arrays(
        x[..., 0], x[..., 1], x[..., 2], jnp.cos(angle), jnp.sin(angle)
    )
    return jnp.stack([c * x0 + s * x1, -s * x0 + c * x1, x2], axis=-1)


def eci_to_ecef(x_eci: Float[ArrayLike, "... 3"], t_j2000: Float[ArrayLike, "..."]
                ) -> Float[Array, "... 3"]:
    """Rotate a position or free vector from ECI to ECEF axes at time ``t_j2000``.

    Only the rotation is applied: for a velocity relative to the Earth use
    :func:`ecef_velocity_from_eci`.

    Args:
        x_eci: vectors in ECI axes, shape ``(..., 3)`` [any unit].
        t_j2000: seconds since J2000 [s], broadcastable against ``x_eci[..., 0]``.

    Returns:
        The same vectors in ECEF axes, shape ``(..., 3)``.
    """
    return _rotate_z(x_eci, earth_rotation_angle(t_j2000))


def ecef_to_eci(x_ecef: Float[ArrayLike, "... 3"], t_j2000: Float[ArrayLike, "..."]
                ) -> Float[Array, "... 3"]:
    """Rotate a position or free vector from ECEF to ECI axes (inverse of :func:`eci_to_ecef`).

    Args:
        x_ecef: vectors in ECEF axes, shape ``(..., 3)``.
        t_j2000: seconds since J2000 [s].

    Returns:
        The same vectors in ECI axes, shape ``(..., 3)``.
    """
    return _rotate_z(x_ecef, -earth_rotation_angle(t_j2000))


def _omega_cross(r: Float[Array, "... 3"], omega: Float[ArrayLike, ""]) -> Float[Array, "... 3"]:
    """``omega z_hat x r``."""
    return jnp.stack([-omega * r[..., 1], omega * r[..., 0], jnp.zeros_like(r[..., 2])], axis=-1)


def ecef_velocity_from_eci(r_eci: Float[ArrayLike, "... 3"], v_eci: Float[ArrayLike, "... 3"],
                           t_j2000: Float[ArrayLike, "..."],
                           omega: Float[ArrayLike, ""] = EARTH_ROTATION_RATE
                           ) -> Float[Array, "... 3"]:
    """Velocity relative to the rotating Earth, in ECEF axes: ``R(t) (v - omega z x r)``.

    Args:
        r_eci: position, ECI [m], ``(..., 3)``.
        v_eci: inertial velocity, ECI [m/s], ``(..., 3)``.
        t_j2000: seconds since J2000 [s].
        omega: Earth rotation rate [rad/s].

    Returns:
        Earth-relative velocity in ECEF axes [m/s], ``(..., 3)``.
    """
    r = jnp.asarray(r_eci, dtype=float)
    v = jnp.asarray(v_eci, dtype=float)
    return eci_to_ecef(v - _omega_cross(r, omega), t_j2000)


def _safe_norm(x: Float[Array, "... 3"], axis: int = -1) -> Float[Array, "..."]:
    """Euclidean norm with a zero (not NaN) gradient at the origin."""
    sq = jnp.sum(x * x, axis=axis)
    nonzero = sq > 0.0
    return jnp.where(nonzero, jnp.sqrt(jnp.where(nonzero, sq, 1.0)), 0.0)


def geodetic_coordinates(r_ecef: Float[ArrayLike, "... 3"], *, a: float = WGS84_A,
                         f: float = WGS84_F) -> tuple[Float[Array, "..."], Float[Array, "..."],
                                                      Float[Array, "..."]]:
    """Geodetic latitude, longitude [rad] and height [m] above the WGS-84 ellipsoid.

    Bowring's (1976) formula followed by two fixed-point refinements: the height error is
    below 1e-6 m from the surface to beyond GEO; it is exact at the poles and the equator.
    No Python loop over points; differentiable everywhere except at the Earth's centre
    (the gradient at the poles is finite).

    Args:
        r_ecef: position in ECEF axes [m], ``(..., 3)``.
        a: ellipsoid semi-major axis [m].
        f: flattening [-].

    Returns:
        ``(latitude, longitude, height)`` [rad, rad, m], each of shape ``(...)``.
    """
    r = jnp.asarray(r_ecef, dtype=float)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    b = a * (1.0 - f)
    e2 = f * (2.0 - f)
    ep2 = e2 / (1.0 - e2)
    p = _safe_norm(r[..., :2])
    # Angles are carried as unnormalised (sin, cos) pairs: sin(atan2(u, w)) = u/hypot(u, w),
    # so the iteration needs no trigonometric function (it is in the hot path of drag).
    u, w = z, (1.0 - f) * p  # reduced latitude beta = atan2(u, w)
    for _ in range(3):  # Bowring step, then two refinements (cubic convergence)
        hb = jnp.sqrt(u * u + w * w)
        sb, cb = u / hb, w / hb
        nu, nw = z + ep2 * b * sb**3, p - e2 * a * cb**3  # latitude = atan2(nu, nw)
        hl = jnp.sqrt(nu * nu + nw * nw)
        sl, cl = nu / hl, nw / hl
        u, w = (1.0 - f) * sl, cl
    lat = jnp.arctan2(nu, nw)
    height = p * cl + z * sl - a * jnp.sqrt(1.0 - e2 * sl * sl)
    lon = jnp.arctan2(y, jnp.where(p > 0.0, x, 1.0))
    return lat, lon, height


def geodetic_altitude(r_ecef: Float[ArrayLike, "... 3"]) -> Float[Array, "..."]:
    """Height above the WGS-84 ellipsoid [m] of an Earth-fixed position [m] ``(..., 3)``.

    See :func:`geodetic_coordinates` for the method and accuracy.

    Example:
        >>> round(float(geodetic_altitude(jnp.array([0.0, 0.0, 6356752.314245 + 400e3]))), 3)
        400000.0
    """
    return geodetic_coordinates(r_ecef)[2]


class KeplerElements(NamedTuple):
    """Osculating Kepler elements (heights above a sphere of ``earth_radius``).

    Attributes:
        perigee_height: [m].
        apogee_height: [m].
        inclination: [rad], in ``[0, pi]``.
        raan: right ascension of the ascending node [rad].
        arg_perigee: argument of perigee [rad].
        true_anomaly: [rad].
    """

    perigee_height: Float[Array, "..."]
    apogee_height: Float[Array, "..."]
    inclination: Float[Array, "..."]
    raan: Float[Array, "..."]
    arg_perigee: Float[Array, "..."]
    true_anomaly: Float[Array, "..."]


def _perifocal_to_eci(inclination, raan, arg_perigee):
    """The perifocal unit vectors P, Q, W in ECI, each ``(..., 3)``."""
    ci, si = jnp.cos(inclination), jnp.sin(inclination)
    cO, sO = jnp.cos(raan), jnp.sin(raan)
    cw, sw = jnp.cos(arg_perigee), jnp.sin(arg_perigee)
    p = jnp.stack([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si], axis=-1)
    q = jnp.stack([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si], axis=-1)
    w = jnp.stack([sO * si, -cO * si, ci], axis=-1)
    return p, q, w


def kepler_to_rv(perigee_height: Float[ArrayLike, "..."], apogee_height: Float[ArrayLike, "..."],
                 inclination: Float[ArrayLike, "..."], raan: Float[ArrayLike, "..."],
                 arg_perigee: Float[ArrayLike, "..."], true_anomaly: Float[ArrayLike, "..."], *,
                 mu: Float[ArrayLike, ""] = MU_EARTH, earth_radius: Float[ArrayLike, ""] = WGS84_A
                 ) -> tuple[Float[Array, "... 3"], Float[Array, "... 3"]]:
    """Position and velocity in ECI from osculating Kepler elements of a two-body orbit.

    Heights are above a *sphere* of radius ``earth_radius`` (``r_p = R + h_p``,
    ``r_a = R + h_a``), as orbit specifications usually quote them. To start at a given
    argument of latitude ``u`` pass ``true_anomaly = u - arg_perigee`` (e.g. the ascending
    node: ``true_anomaly = -arg_perigee``).

    Args:
        perigee_height: [m].
        apogee_height: [m], ``>= perigee_height``.
        inclination: [rad].
        raan: right ascension of the ascending node (ECI) [rad].
        arg_perigee: argument of perigee [rad].
        true_anomaly: [rad].
        mu: gravitational parameter [m^3/s^2].
        earth_radius: reference sphere radius [m].

    Returns:
        ``(r, v)``: ECI position [m] and velocity [m/s], each ``(..., 3)``.

    Example:
        >>> r, v = kepler_to_rv(262e3, 304e3, 1.096, -2.665, 1.868, -1.868)
        >>> r.shape, v.shape
        ((3,), (3,))
    """
    hp, ha, inc, node, argp, nu = broadcast_arrays(
        *(jnp.asarray(x, dtype=float) for x in (perigee_height, apogee_height, inclination, raan,
                                                 arg_perigee, true_anomaly)))
    rp = earth_radius + hp
    ra = earth_radius + ha
    e = (ra - rp) / (ra + rp)
    p = 2.0 * ra * rp / (ra + rp)  # semi-latus rectum a (1 - e^2)
    cn, sn = jnp.cos(nu), jnp.sin(nu)
    radius = p / (1.0 + e * cn)
    speed = jnp.sqrt(mu / p)
    pv, qv, _ = _perifocal_to_eci(inc, node, argp)
    r = (radius * cn)[..., None] * pv + (radius * sn)[..., None] * qv
    v = (-speed * sn)[..., None] * pv + (speed * (e + cn))[..., None] * qv
    return r, v


def rv_to_kepler(r_eci: Float[ArrayLike, "... 3"], v_eci: Float[ArrayLike, "... 3"], *,
                 mu: Float[ArrayLike, ""] = MU_EARTH, earth_radius: Float[ArrayLike, ""] = WGS84_A
                 ) -> KeplerElements:
    """Osculating Kepler elements from an ECI state (inverse of :func:`kepler_to_rv`).

    Valid for elliptic, non-circular (``e > ~1e-10``), non-equatorial orbits; the angles are
    ill-defined otherwise. Angles are returned in ``[0, 2 pi)`` (inclination in ``[0, pi]``).

    Args:
        r_eci: position [m], ``(..., 3)``.
        v_eci: velocity [m/s], ``(..., 3)``.
        mu: gravitational parameter [m^3/s^2].
        earth_radius: reference sphere radius [m].

    Returns:
        :class:`KeplerElements`.
    """
    r = jnp.asarray(r_eci, dtype=float)
    v = jnp.asarray(v_eci, dtype=float)
    h = jnp.cross(r, v)
    rn = jnp.linalg.norm(r, axis=-1)
    hn = jnp.linalg.norm(h, axis=-1)
    evec = jnp.cross(v, h) / mu - r / rn[..., None]
    e = jnp.linalg.norm(evec, axis=-1)
    p = hn**2 / mu
    rp, ra = p / (1.0 + e), p / (1.0 - e)
    inc = jnp.arccos(jnp.clip(h[..., 2] / hn, -1.0, 1.0))
    node = jnp.stack([-h[..., 1], h[..., 0], jnp.zeros_like(hn)], axis=-1)
    raan = jnp.arctan2(node[..., 1], node[..., 0])
    nn = jnp.linalg.norm(node, axis=-1)
    # argument of perigee: angle node -> e in the orbit plane (sign from e_z h-component)
    cw = jnp.sum(node * evec, axis=-1) / (nn * e)
    sw = jnp.sum(jnp.cross(node, evec) * h, axis=-1) / (nn * e * hn)
    argp = jnp.arctan2(sw, cw)
    cnu = jnp.sum(evec * r, axis=-1) / (e * rn)
    snu = jnp.sum(jnp.cross(evec, r) * h, axis=-1) / (e * rn * hn)
    nu = jnp.arctan2(snu, cnu)
    two_pi = 2.0 * math.pi
    return KeplerElements(rp - earth_radius, ra - earth_radius, inc, jnp.mod(raan, two_pi),
                          jnp.mod(argp, two_pi), jnp.mod(nu, two_pi))


def orbital_frame(r: Float[ArrayLike, "... 3"], v: Float[ArrayLike, "... 3"]
                  ) -> Float[Array, "... 3 3"]:
    """The orbital frame of the deployment paper, eq. (19), from a position and velocity.

    ``e_z = R/|R|`` (radial, up), ``e_y = R x R'/|R x R'|`` (orbit normal),
    ``e_x = e_y x e_z`` (along-track, in the direction of motion for a circular orbit).
    The frame is expressed in whatever axes ``r`` and ``v`` are given in; built from
    inertial (ECI) velocities it differs from the one built from Earth-relative (ECEF)
    velocities by up to a few degrees.

    Args:
        r: position [m], ``(..., 3)``.
        v: velocity [m/s], ``(..., 3)``.

    Returns:
        ``(..., 3, 3)`` array whose rows are ``e_x, e_y, e_z``; so ``frame @ d`` gives the
        components ``(x, y, z)`` of a vector ``d`` in the orbital frame.
    """
    r = jnp.asarray(r, dtype=float)
    v = jnp.asarray(v, dtype=float)
    ez = r / jnp.linalg.norm(r, axis=-1, keepdims=True)
    h = jnp.cross(r, v)
    ey = h / jnp.linalg.norm(h, axis=-1, keepdims=True)
    ex = jnp.cross(ey, ez)
    return jnp.stack([ex, ey, ez], axis=-2)


def day_of_year(t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Fractional day of the (Gregorian, UTC) year: 1.0 at January 1, 0h UTC.

    E.g. 2000-12-31T12:00Z gives 366.5. Continuous within a year (jumps back to 1 at the
    new year); differentiable in ``t`` with derivative 1/86400.

    Args:
        t_j2000: seconds since J2000 [s], any shape.

    Returns:
        Day of year [days], same shape.
    """
    days = jnp.asarray(t_j2000, dtype=float) / 86400.0 + 0.5  # days since 2000-01-01T00Z
    whole = jnp.floor(days)
    frac = days - whole
    # H. Hinnant's civil_from_days, on float64 integers
    z = whole + 10957.0 + 719468.0
    era = jnp.floor(z / 146097.0)
    doe = z - era * 146097.0
    yoe = jnp.floor((doe - jnp.floor(doe / 1460.0) + jnp.floor(doe / 36524.0)
                     - jnp.floor(doe / 146096.0)) / 365.0)
    doy_mar = doe - (365.0 * yoe + jnp.floor(yoe / 4.0) - jnp.floor(yoe / 100.0))
    mp = jnp.floor((5.0 * doy_mar + 2.0) / 153.0)
    month = jnp.where(mp < 10.0, mp + 3.0, mp - 9.0)
    year = yoe + era * 400.0 + (month <= 2.0)
    # days from 1970-01-01 of January 1 of `year`
    yp = year - 1.0
    era1 = jnp.floor(yp / 400.0)
    yoe1 = yp - era1 * 400.0
    jan1 = era1 * 146097.0 + yoe1 * 365.0 + jnp.floor(yoe1 / 4.0) - jnp.floor(yoe1 / 100.0) \
        + 306.0 - 719468.0
    return (whole + 10957.0 - jan1) + 1.0 + frac
