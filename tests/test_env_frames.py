"""Time, Earth rotation, geodetic altitude, Kepler elements and the orbital frame."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax.environment as env

RTOL = 1e-12  # float64 round-off on O(1) quantities


def test_utc_to_j2000_seconds():
    assert env.utc_to_j2000_seconds("2000-01-01T12:00:00Z") == 0.0
    assert env.utc_to_j2000_seconds("2000-01-01T12:00:00") == 0.0  # naive = UTC
    assert env.utc_to_j2000_seconds("2000-01-01T15:00:00+03:00") == 0.0
    assert env.utc_to_j2000_seconds("2000-01-02T12:00:00Z") == 86400.0
    with pytest.raises(ValueError, match="iso"):
        env.utc_to_j2000_seconds("yesterday")


def test_utc_paper_epoch():
    # 1999-09-10 01:15:01.43 UTC: 113 days + 10 h 44 m 58.57 s before J2000
    t = env.utc_to_j2000_seconds("1999-09-10T04:15:01.43+03:00")
    assert t == pytest.approx(-(113 * 86400 + 10 * 3600 + 44 * 60 + 58.57), abs=1e-6)


def test_earth_rotation_angle_values():
    assert float(env.earth_rotation_angle(0.0)) == pytest.approx(2 * math.pi * 0.7790572732640)
    # one sidereal day later the angle is back to its value
    sidereal_day = 86400.0 / 1.00273781191135448
    a0, a1 = env.earth_rotation_angle(jnp.array([1e7, 1e7 + sidereal_day]))
    assert abs(float(a1 - a0)) < 1e-9
    # its rate is the IERS 7.2921151467e-5 rad/s (omega_E = 7.292115e-5 rounds it)
    rate = jax.grad(env.earth_rotation_angle)(1234.5)
    assert float(rate) == pytest.approx(7.2921151467064e-5, rel=1e-12)
    assert float(rate) == pytest.approx(env.EARTH_ROTATION_RATE, rel=1e-7)


def test_rotation_round_trip_and_batching():
    x = jax.random.normal(jax.random.key(0), (5, 4, 3)) * 7e6
    t = jnp.linspace(-1e8, 1e8, 4)
    y = env.eci_to_ecef(x, t)
    assert y.shape == x.shape
    np.testing.assert_allclose(env.ecef_to_eci(y, t), x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(jnp.linalg.norm(y, axis=-1), jnp.linalg.norm(x, axis=-1),
                               rtol=RTOL)
    np.testing.assert_array_equal(y[..., 2], x[..., 2])
    # jit and vmap agree with eager
    f = jax.jit(env.eci_to_ecef)
    np.testing.assert_allclose(f(x, t), y, rtol=RTOL, atol=1e-6)


def test_ecef_velocity_of_a_fixed_point_is_zero():
    t = 5e5
    r_ecef = jnp.array([4e6, 3e6, 4e6])
    r_eci = env.ecef_to_eci(r_ecef, t)
    v_eci = jax.jacfwd(lambda s: env.ecef_to_eci(r_ecef, s))(t)  # inertial velocity
    v_rel = env.ecef_velocity_from_eci(r_eci, v_eci, t)
    assert float(jnp.linalg.norm(v_rel)) < 1e-6 * float(jnp.linalg.norm(v_eci))


def test_geodetic_altitude_pole_equator_and_accuracy():
    a, f = env.WGS84_A, env.WGS84_F
    b = a * (1 - f)
    pts = jnp.array([[a + 400e3, 0.0, 0.0], [0.0, 0.0, b + 400e3], [0.0, 0.0, -(b + 1e3)],
                     [0.0, -(a + 250e3), 0.0]])
    np.testing.assert_allclose(env.geodetic_altitude(pts), [400e3, 400e3, 1e3, 250e3],
                               rtol=0, atol=1e-8)
    # exact construction from geodetic coordinates: N(lat) (cos lat cos lon, ...) etc.
    lat = jnp.linspace(-1.55, 1.55, 23)
    lon = jnp.linspace(-3.0, 3.0, 23)
    h = jnp.linspace(-2e3, 2000e3, 23)
    e2 = f * (2 - f)
    n = a / jnp.sqrt(1 - e2 * jnp.sin(lat) ** 2)
    r = jnp.stack([(n + h) * jnp.cos(lat) * jnp.cos(lon), (n + h) * jnp.cos(lat) * jnp.sin(lon),
                   (n * (1 - e2) + h) * jnp.sin(lat)], axis=-1)
    lat2, lon2, h2 = env.geodetic_coordinates(r)
    np.testing.assert_allclose(h2, h, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lat2, lat, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lon2, lon, rtol=0, atol=1e-12)


def test_geodetic_altitude_gradient_finite_at_poles():
    b = env.WGS84_A * (1 - env.WGS84_F)
    for p in ([0.0, 0.0, b + 300e3], [0.0, 0.0, -(b + 300e3)], [7e6, 0.0, 0.0]):
        g = jax.grad(env.geodetic_altitude)(jnp.array(p))
        assert jnp.all(jnp.isfinite(g))
        np.testing.assert_allclose(g, jnp.array(p) / jnp.linalg.norm(jnp.array(p)), atol=1e-12)


def test_kepler_round_trip():
    key = jax.random.key(1)
    k = jax.random.split(key, 6)
    n = 64
    hp = jax.random.uniform(k[0], (n,), minval=200e3, maxval=600e3)
    ha = hp + jax.random.uniform(k[1], (n,), minval=1e3, maxval=3000e3)
    inc = jax.random.uniform(k[2], (n,), minval=0.1, maxval=3.0)
    raan = jax.random.uniform(k[3], (n,), minval=0.0, maxval=6.2)
    argp = jax.random.uniform(k[4], (n,), minval=0.0, maxval=6.2)
    nu = jax.random.uniform(k[5], (n,), minval=0.0, maxval=6.2)
    r, v = jax.jit(env.kepler_to_rv)(hp, ha, inc, raan, argp, nu)
    el = jax.jit(env.rv_to_kepler)(r, v)
    np.testing.assert_allclose(el.perigee_height, hp, rtol=0, atol=1e-5)
    np.testing.assert_allclose(el.apogee_height, ha, rtol=0, atol=1e-5)
    for got, want in ((el.inclination, inc), (el.raan, raan), (el.arg_perigee, argp),
                      (el.true_anomaly, nu)):
        d = jnp.mod(got - want + math.pi, 2 * math.pi) - math.pi
        np.testing.assert_allclose(d, 0.0, atol=1e-9)


def test_kepler_paper_orbit():
    # MODELS.md sec. 2: 262 x 304 km, i = 62.8 deg, start at the ascending node
    deg = math.pi / 180
    r, v = env.kepler_to_rv(262e3, 304e3, 62.8 * deg, -152.7 * deg, 107 * deg, -107 * deg)
    assert abs(float(r[2])) < 1e-6  # ascending node: z = 0, vz > 0
    assert float(v[2]) > 0
    rp, ra = env.WGS84_A + 262e3, env.WGS84_A + 304e3
    a = 0.5 * (rp + ra)
    energy = 0.5 * jnp.sum(v * v) - env.MU_EARTH / jnp.linalg.norm(r)
    assert float(energy) == pytest.approx(-env.MU_EARTH / (2 * a), rel=1e-13)


def test_orbital_frame():
    r, v = env.kepler_to_rv(300e3, 300e3, 0.0 + 1e-3, 0.0, 0.0, 0.0)
    fr = env.orbital_frame(r, v)
    np.testing.assert_allclose(fr @ fr.T, jnp.eye(3), atol=1e-14)
    assert float(jnp.linalg.det(fr)) == pytest.approx(1.0)
    np.testing.assert_allclose(fr[2], r / jnp.linalg.norm(r), atol=1e-15)
    # circular orbit: e_x along the velocity
    np.testing.assert_allclose(fr[0], v / jnp.linalg.norm(v), atol=1e-12)
    batch = env.orbital_frame(jnp.stack([r, 2 * r]), jnp.stack([v, v]))
    assert batch.shape == (2, 3, 3)
