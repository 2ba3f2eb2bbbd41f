"""Orbital environment: gravity, Earth rotation and frames, atmospheres, Sun, drag.

Conventions: SI units; absolute time ``t_j2000`` is seconds since J2000
(2000-01-01T12:00:00 UTC, leap seconds and UT1 - UTC ignored); gravity and density are
evaluated at Earth-fixed (ECEF) positions of shape ``(..., 3)``; heights are geodetic
(WGS-84) for the atmospheres and above a sphere for Kepler elements. See
``docs/environment.md``.
"""

from ._atmosphere import (
    AbstractAtmosphere as AbstractAtmosphere,
    drag_acceleration as drag_acceleration,
    ExponentialAtmosphere as ExponentialAtmosphere,
    NoAtmosphere as NoAtmosphere,
    PiecewiseExponentialAtmosphere as PiecewiseExponentialAtmosphere,
    vallado_atmosphere as vallado_atmosphere,
)
from ._combined import OrbitalEnvironment as OrbitalEnvironment
from ._frames import (
    day_of_year as day_of_year,
    EARTH_ROTATION_RATE as EARTH_ROTATION_RATE,
    earth_rotation_angle as earth_rotation_angle,
    ecef_to_eci as ecef_to_eci,
    ecef_velocity_from_eci as ecef_velocity_from_eci,
    eci_to_ecef as eci_to_ecef,
    geodetic_altitude as geodetic_altitude,
    geodetic_coordinates as geodetic_coordinates,
    kepler_to_rv as kepler_to_rv,
    KeplerElements as KeplerElements,
    MU_EARTH as MU_EARTH,
    orbital_frame as orbital_frame,
    rv_to_kepler as rv_to_kepler,
    utc_to_j2000_seconds as utc_to_j2000_seconds,
    WGS84_A as WGS84_A,
    WGS84_F as WGS84_F,
)
from ._gost import (
    ap_to_kp as ap_to_kp,
    GOST_MAX_HEIGHT as GOST_MAX_HEIGHT,
    GOST_MIN_HEIGHT as GOST_MIN_HEIGHT,
    GOSTAtmosphere as GOSTAtmosphere,
    kp_to_ap as kp_to_ap,
)
from ._gravity import (
    AbstractGravity as AbstractGravity,
    J2Gravity as J2Gravity,
    PointMassGravity as PointMassGravity,
    SphericalHarmonicGravity as SphericalHarmonicGravity,
)
from ._gravity_field import egm96 as egm96, GravityField as GravityField, load_gfc as load_gfc
from ._sun import (
    AU as AU,
    sun_direction_eci as sun_direction_eci,
    sun_direction_mod as sun_direction_mod,
    sun_distance as sun_distance,
)
