"""Exponential and Vallado atmospheres, the drag helper."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax.environment as env

A = env.WGS84_A
B = A * (1 - env.WGS84_F)


def test_exponential_atmosphere():
    atm = env.ExponentialAtmosphere(rho0=3.7e-12, h0=400e3, scale_height=58.5e3)
    pts = jnp.array([[A + 400e3, 0.0, 0.0], [0.0, 0.0, B + 400e3 + 58.5e3]])
    np.testing.assert_allclose(atm.density(pts, 0.0), [3.7e-12, 3.7e-12 / np.e], rtol=1e-12)
    assert atm.density(pts, jnp.zeros(2)).shape == (2,)
    with pytest.raises(ValueError, match="scale_height"):
        env.ExponentialAtmosphere(rho0=1.0, h0=0.0, scale_height=-1.0)
    with pytest.raises(ValueError, match="rho0"):
        env.ExponentialAtmosphere(rho0=-1.0, h0=0.0, scale_height=1.0)


def test_no_atmosphere():
    assert env.NoAtmosphere().density(jnp.ones((4, 2, 3)) * 7e6, 0.0).shape == (4, 2)


def test_vallado_table_nodes_and_continuity_clamps():
    atm = env.vallado_atmosphere()
    np.testing.assert_allclose(atm.density_at_height(jnp.array([400e3, 1000e3])),
                               [3.725e-12, 3.019e-15], rtol=1e-12)
    # clamps: last layer extrapolated above 1000 km, first below 0
    assert float(atm.density_at_height(1500e3)) == pytest.approx(
        3.019e-15 * np.exp(-500 / 268.0), rel=1e-12)
    assert float(atm.density_at_height(-1e3)) == pytest.approx(1.225 * np.exp(1 / 7.249))
    # the table is continuous to within ~10% at its nodes (Vallado's rounding)
    h = atm.base_height[1:]
    left = atm.density_at_height(h - 1e-3)
    right = atm.density_at_height(h)
    assert float(jnp.max(jnp.abs(left / right - 1))) < 0.15


def test_density_gradients_finite():
    r = jnp.array([[A + 300e3, 1.0, 2.0], [0.0, 0.0, B + 250e3], [0.0, 0.0, -(B + 700e3)]])
    for atm in (env.vallado_atmosphere(),
                env.ExponentialAtmosphere(rho0=1e-11, h0=300e3, scale_height=50e3)):
        g = jax.jit(jax.vmap(jax.grad(lambda x, atm=atm: atm.density(x, 0.0))))(r)
        assert bool(jnp.all(jnp.isfinite(g)))
        assert bool(jnp.all(jnp.sum(g * r, axis=-1) < 0))  # density falls outward


def test_drag_direction_and_magnitude():
    r = jnp.array([A + 300e3, 0.0, 0.0])
    v = jnp.array([0.0, 7.7e3, 0.0])
    rho, c = 2e-11, 0.289
    a = env.drag_acceleration(r, v, rho, c)
    v_rel = v - jnp.array([0.0, env.EARTH_ROTATION_RATE * r[0], 0.0])
    np.testing.assert_allclose(a, -c * rho * jnp.linalg.norm(v_rel) * v_rel, rtol=1e-14)
    assert float(jnp.dot(a, v_rel)) < 0
    np.testing.assert_allclose(jnp.cross(a, v_rel), 0.0, atol=1e-20)
    # a co-rotating body feels no drag and the gradient there is finite
    v0 = jnp.array([0.0, env.EARTH_ROTATION_RATE * r[0], 0.0])
    np.testing.assert_allclose(env.drag_acceleration(r, v0, rho, c), 0.0, atol=1e-30)
    jac = jax.jacfwd(env.drag_acceleration, argnums=1)(r, v0, rho, c)
    assert bool(jnp.all(jnp.isfinite(jac)))


def test_drag_batched_and_jit():
    r = jnp.tile(jnp.array([A + 300e3, 0.0, 0.0]), (5, 1))
    v = jnp.tile(jnp.array([0.0, 7.7e3, 0.0]), (5, 1))
    rho = jnp.linspace(1e-12, 1e-11, 5)
    c = jnp.full(5, 0.01)
    a = jax.jit(env.drag_acceleration)(r, v, rho, c)
    assert a.shape == (5, 3)
    np.testing.assert_allclose(a[:, 1] / rho, a[0, 1] / rho[0], rtol=1e-13)
    assert env.drag_acceleration(r, v, rho, 0.01).shape == (5, 3)


def test_atmosphere_no_recompile():
    f = eqx.filter_jit(eqx.debug.assert_max_traces(lambda m, x: m.density(x, 0.0), max_traces=1))
    x = jnp.array([A + 300e3, 0.0, 0.0])
    f(env.ExponentialAtmosphere(1e-11, 300e3, 50e3), x)
    f(env.ExponentialAtmosphere(2e-11, 310e3, 55e3), x)
    y = env.ExponentialAtmosphere(1e-11, 300e3, 50e3).density_eci(x, 1e5)
    assert float(y) == pytest.approx(1e-11)


def test_orbital_environment_sums_gravity_and_drag():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    atm = env.GOSTAtmosphere()
    e = env.OrbitalEnvironment(g, atm)
    r, v = env.kepler_to_rv(jnp.array([262e3, 300e3]), jnp.array([304e3, 300e3]), 1.096, -2.665,
                            1.868, jnp.array([-1.868, 0.3]))
    t = jnp.asarray(env.utc_to_j2000_seconds("1999-09-10T04:15:01.43+03:00"))
    c = jnp.array([0.0016, 0.289])
    a = eqx.filter_jit(lambda m, *x: m.acceleration_eci(*x))(e, t, r, v, c)
    rho = atm.density(env.eci_to_ecef(r, t), t)
    want = g.acceleration_eci(r, t) + env.drag_acceleration(r, v, rho, c)
    np.testing.assert_allclose(a, want, rtol=1e-13, atol=1e-15)  # jit vs eager round-off
    jac = jax.jacfwd(lambda x: e.acceleration_eci(t, x, v[1], 0.289))(r[1])
    assert bool(jnp.all(jnp.isfinite(jac)))
    assert env.OrbitalEnvironment().acceleration_eci(0.0, r, v, 0.0).shape == (2, 3)
