"""Gravity: point mass, J2 closed form vs autodiff, spherical harmonics vs references."""

import os
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax.environment as env

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "geopotential_deg8"
if not SHARED.exists():
    SHARED = Path("/work/shared/data/geopotential_deg8")

# The three reference points and EGM96 accelerations of shared/data/geopotential_deg8/README
REF_POINTS = np.array([[2935019.113, 5083602.225, 3389068.150], [6778136.3, 0.0, 0.0],
                       [-1154981.34, -420378.829, -6970603.505]])
REF_EGM96 = np.array([[-3.755324841994, -6.504683955379, -4.348810862247],
                      [-8.688497453042, -3.783238319518e-05, 2.411528829925e-05],
                      [1.291727480864, 0.4701173478967, 7.815960317348]])


def _points(n=200, seed=0):
    """Random points 150-2000 km up, including both poles and the equator."""
    k1, k2 = jax.random.split(jax.random.key(seed))
    d = jax.random.normal(k1, (n, 3))
    d = d / jnp.linalg.norm(d, axis=-1, keepdims=True)
    rad = 6378137.0 + jax.random.uniform(k2, (n, 1), minval=150e3, maxval=2000e3)
    pts = d * rad
    extra = jnp.array([[0.0, 0.0, 6.8e6], [0.0, 0.0, -6.8e6], [6.8e6, 0.0, 0.0]])
    return jnp.concatenate([pts, extra])


def test_point_mass():
    g = env.PointMassGravity()
    r = _points(10)
    a = g.acceleration(r)
    rn = jnp.linalg.norm(r, axis=-1)
    np.testing.assert_allclose(jnp.linalg.norm(a, axis=-1), env.MU_EARTH / rn**2, rtol=1e-14)
    np.testing.assert_allclose(jnp.sum(a * r, axis=-1), -jnp.linalg.norm(a, axis=-1) * rn,
                               rtol=1e-14)


def test_j2_closed_form_matches_autodiff_of_potential():
    g = env.J2Gravity()

    def potential(r):
        rn = jnp.linalg.norm(r)
        s = r[2] / rn
        return g.mu / rn * (1.0 - g.j2 * (g.radius / rn) ** 2 * (3 * s * s - 1) / 2)

    r = _points()
    np.testing.assert_allclose(g.acceleration(r), jax.jit(jax.vmap(jax.grad(potential)))(r),
                               rtol=1e-13, atol=1e-15)


def test_j2_equals_spherical_harmonics_zonal_degree2():
    field = env.egm96()
    sh = env.SphericalHarmonicGravity.from_field(field, degree=2, order=0)
    j2 = env.J2Gravity(mu=field.mu, radius=field.radius, j2=-np.sqrt(5.0) * field.c[2, 0])
    r = _points()
    np.testing.assert_allclose(sh.acceleration(r), j2.acceleration(r), rtol=1e-13, atol=1e-15)


def test_spherical_harmonics_match_reference_accelerations():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    a = g.acceleration(REF_POINTS)
    # positions are quoted to 1 mm: 2 mu/r^3 * 1e-3 m ~ 3e-9 m/s^2 is the resolution
    np.testing.assert_allclose(a, REF_EGM96, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["egm96", "egm2008", "jgm3"])
def test_shared_coefficient_files_and_references(name, tmp_path):
    path = SHARED / f"{name}_n8.csv"
    if not path.exists():
        pytest.skip(f"shared data absent: {path}")
    lines = path.read_text().splitlines()
    head = dict(kv.split("=") for kv in lines[0].lstrip("# ").split() if "=" in kv)
    rows = [ln.split(",") for ln in lines[2:] if ln.strip()]
    # write an ICGEM file to exercise the loader as well
    gfc = tmp_path / f"{name}.gfc"
    with open(gfc, "w") as fh:
        fh.write(f"modelname {name}\nearth_gravity_constant {head['GM']}\nradius {head['R']}\n"
                 f"max_degree 8\nnorm fully_normalized\ntide_system {head['tide_system']}\n"
                 "end_of_head\n")
        for n, m, c, s in rows:
            fh.write(f"gfc {n} {m} {c.replace('e', 'D')} {s} 0 0\n")
    field = env.load_gfc(gfc)
    assert field.max_degree == 8 and field.tide_system == head["tide_system"]
    if name == "egm96":
        builtin = env.egm96()
        np.testing.assert_array_equal(field.c, builtin.c)
        np.testing.assert_array_equal(field.s, builtin.s)
        assert float(field.mu) == float(builtin.mu) and float(field.radius) == float(builtin.radius)
    refs = {"egm2008": [-3.755324746436, -6.504683909287, -4.348810865201],
            "jgm3": [-3.755324710089, -6.504683847315, -4.348810961303],
            "egm96": REF_EGM96[0]}
    a = env.SphericalHarmonicGravity.from_field(field).acceleration(REF_POINTS[0])
    np.testing.assert_allclose(a, refs[name], rtol=0, atol=1e-9)


def test_unnormalised_gfc_is_converted(tmp_path):
    field = env.egm96(4)
    from math import factorial

    gfc = tmp_path / "u.gfc"
    with open(gfc, "w") as fh:
        fh.write("earth_gravity_constant 3.986004415e14\nradius 6378136.3\nnorm unnormalized\n"
                 "end_of_head\n")
        for n in range(5):
            for m in range(n + 1):
                k = np.sqrt((2 - (m == 0)) * (2 * n + 1) * factorial(n - m) / factorial(n + m))
                fh.write(f"gfc {n} {m} {float(field.c[n, m]) * k:.17e} "
                         f"{float(field.s[n, m]) * k:.17e}\n")
    got = env.load_gfc(gfc)
    np.testing.assert_allclose(got.c, field.c, rtol=1e-14, atol=1e-22)
    np.testing.assert_allclose(got.s, field.s, rtol=1e-14, atol=1e-22)


def test_spherical_harmonics_equal_gradient_of_their_potential():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    r = _points(100)
    np.testing.assert_allclose(g.acceleration(r), jax.jit(jax.vmap(jax.grad(g.potential)))(r),
                               rtol=1e-12, atol=1e-14)


def test_gradients_finite_everywhere_including_poles():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    r = _points(100)
    jac = jax.jit(jax.vmap(jax.jacfwd(g.acceleration)))(r)
    jac_rev = jax.jit(jax.vmap(jax.jacrev(g.acceleration)))(r)
    assert bool(jnp.all(jnp.isfinite(jac))) and bool(jnp.all(jnp.isfinite(jac_rev)))
    np.testing.assert_allclose(jac, jac_rev, rtol=1e-10, atol=1e-18)
    # gravity-gradient tensor: symmetric, trace-free (Laplace) at 8x8
    np.testing.assert_allclose(jac, jnp.swapaxes(jac, -1, -2), rtol=0, atol=1e-16)
    np.testing.assert_allclose(jnp.trace(jac, axis1=-2, axis2=-1), 0.0, atol=1e-16)


def test_jit_vmap_and_no_recompile_on_new_values():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    r = _points(7)
    f = eqx.filter_jit(eqx.debug.assert_max_traces(lambda m, x: m.acceleration(x), max_traces=1))
    a = f(g, r)
    np.testing.assert_allclose(a, g.acceleration(r), rtol=1e-14)
    g2 = eqx.tree_at(lambda m: m.mu, g, g.mu * 1.001)
    np.testing.assert_allclose(f(g2, r), 1.001 * a, rtol=1e-14)
    np.testing.assert_allclose(jax.vmap(g.acceleration)(r), a, rtol=1e-14)
    j = eqx.filter_jit(eqx.debug.assert_max_traces(lambda m, x: m.acceleration(x), max_traces=1))
    j(env.J2Gravity(), r)
    j(env.J2Gravity(j2=2e-3), r)
    # grad with respect to a parameter
    dmu = jax.grad(lambda mu: env.J2Gravity(mu=mu).acceleration(r[0])[0])(3.986e14)
    assert bool(jnp.isfinite(dmu))


def test_acceleration_eci_rotates_consistently():
    g = env.SphericalHarmonicGravity.from_field(env.egm96())
    r_eci = _points(5)
    t = 1.0e6
    a = g.acceleration_eci(r_eci, t)
    np.testing.assert_allclose(env.eci_to_ecef(a, t), g.acceleration(env.eci_to_ecef(r_eci, t)),
                               rtol=1e-13, atol=1e-15)


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="mu"):
        env.PointMassGravity(mu=-1.0)
    with pytest.raises(ValueError, match="radius"):
        env.J2Gravity(radius=0.0)
    with pytest.raises(ValueError, match="degree"):
        env.SphericalHarmonicGravity.from_field(env.egm96(), degree=9)
    with pytest.raises(ValueError, match="max_degree"):
        env.egm96(12)


def test_dtype_float64():
    a = env.SphericalHarmonicGravity.from_field(env.egm96()).acceleration(REF_POINTS)
    assert a.dtype == jnp.float64
    assert os.environ.get("TETHER_JAX_NO_X64", "") != "1"
