"""The generated lean spatial-tow equations (tether_jax/tow/_spatial_lean.py) against
their definition (SpatialTow.accelerations: autodiff at every call).

- at random out-of-plane states (with rates, off the rigid tether's length for the elastic
  one, taut and slack, damped) the lean accelerations and multipliers (the rigid
  tether's last one its tension) equal the
  reference to 1e-12 relative, for both tethers, both gravities and both thrust directions
  (every parameter traced: one compile per variant);
- exact central gravity at Table 1's geometry (30 m tether, orbit radius 7e6 m) loses
  digits to cancellation in both evaluations (the tidal force is a difference of forces
  1e5 times larger): there the bound is 1e-11 (measured 6e-13); elsewhere 1e-12;
- derivatives with respect to the parameters agree (design differentiates through it);
- the bead tether has no lean equations (a clear error);
- regenerated from the model, the file is unchanged (slow: SymPy, ~2 min).
"""

import functools
import zlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax  # noqa: F401  (float64)
from tether_jax.tow import TowParams
from tether_jax.tow.spatial import _lean as _spatial_lean
from tether_jax.tow.spatial import SpatialTow, TetherLine

TABLE1 = TowParams(l1=30.0, F=2.0)
# a 20 km tether and a 300 m pendulum: R / r ~ 3e-3, the reference keeps ~13 digits with
# exact gravity, so the comparison is sharp
LARGE = TowParams(l1=2.0e4, x1=50.0, x3=-30.0, l3=300.0, m3=900.0, Jx=4.0e5, Jy=2.0e6,
                  Jz=2.5e6, F=40.0, orbit_radius=6.9e6)
# (tether, gravity, thrust along the tether): each variant once, each thrust direction twice
VARIANTS = [("rigid", "paper", False), ("rigid", "exact", True),
            ("elastic", "paper", True), ("elastic", "exact", False)]


def _states(model, key, n=6):
    """Out-of-plane states with rates; elastic: stretched or slack by up to 1e-3 l1."""
    ka, kr, ks, kv = jax.random.split(key, 4)
    ang = jax.random.uniform(ka, (n, 5), minval=-1.2, maxval=1.2)
    rat = jax.random.uniform(kr, (n, 4), minval=-0.02, maxval=0.02)
    if model.tether == "rigid":
        x, xd = jax.vmap(model.place, (0, 0, None))(ang, rat, model.params.l1)
    else:
        chord = model.params.l1 * (1.0 + jax.random.uniform(ks, (n,), minval=-1e-3, maxval=1e-3))
        x, xd = jax.vmap(model.place)(ang, rat, chord)
    # generic rates too (the fuel and the tug off their placed motion)
    return x, xd + 1e-3 * jax.random.normal(kv, xd.shape)


@functools.cache
def _evaluator(tether, gravity, along):
    """Lean and reference ``(x'', lambda)`` at a batch of states, jitted once
    per variant (the parameters, the line and the mode are traced)."""

    @jax.jit
    def run(params, line, mode, x, xd):
        m = SpatialTow(params, line, tether, gravity, along)

        def one(x, xd):
            return m.lean_accelerations(0.0, x, xd, mode), m.accelerations(0.0, x, xd, mode)

        return jax.vmap(one)(x, xd)

    return run


def _rel(x, ref):
    """Error relative to the largest component of each state's vector."""
    x, ref = np.asarray(x), np.asarray(ref)
    scale = np.max(np.abs(ref), axis=-1, keepdims=True) if ref.ndim > 1 else np.abs(ref)
    return float(np.max(np.abs(x - ref) / scale))


CASES = [(v, geo, slack) for v in VARIANTS for geo in ("table1", "large")
         for slack in ((False, True) if v[0] == "elastic" else (False,))]


@pytest.mark.parametrize(("variant", "geometry", "slack"), CASES)
def test_lean_equals_autodiff_reference(variant, geometry, slack):
    tether, gravity, along = variant
    params = TABLE1 if geometry == "table1" else LARGE
    line = TetherLine(EA=1e5 if geometry == "table1" else 1e7, tether_damping=300.0)
    m = SpatialTow(params, line, tether, gravity, along)
    x, xd = _states(m, jax.random.key(zlib.crc32(f"{variant}{geometry}".encode())))
    mode = jnp.full(m.n_segments, 0.0 if slack else 1.0)
    (a, lam), (a_ref, lam_ref) = _evaluator(*variant)(params, line, mode, x, xd)
    tol = 1e-11 if (gravity, geometry) == ("exact", "table1") else 1e-12
    assert _rel(a, a_ref) < tol
    # slack: the internal constraint forces (|q| = 1, |e| = l3) are small against their
    # terms, both evaluations lose digits (measured up to 1.3e-12, 1.8e-11 exact/table1)
    assert _rel(lam, lam_ref) < (100 * tol if slack else tol)
    if tether == "rigid":  # the multiplier of |d| = l1: the tension
        assert np.all(np.abs(lam_ref[:, -1]) > 0)
        assert _rel(lam[:, -1], lam_ref[:, -1]) < tol


def test_lean_parameter_derivatives_match_reference():
    """Directional derivative w.r.t. (l1, F, m3, EA) of the accelerations and the
    tension (forward mode: the same derivative the design's reverse mode takes); the
    elastic tether, whose generated force has every one of them."""
    tether = "elastic"
    m0 = SpatialTow(LARGE, TetherLine(EA=1e7, tether_damping=300.0), tether, "paper")
    x, xd = _states(m0, jax.random.key(3), n=1)
    x, xd = x[0], xd[0]

    def out(z, ref):
        m = SpatialTow(LARGE.replace(l1=z[0], F=z[1], m3=z[2]),
                       TetherLine(EA=z[3], tether_damping=300.0), tether, "paper")
        acc = m.accelerations if ref else m.lean_accelerations
        return jnp.concatenate([*acc(0.0, x, xd), m.tension(0.0, x, xd)[None]])

    z = jnp.array([LARGE.l1, LARGE.F, LARGE.m3, 1e7])
    dz = jnp.array([3.0, 0.5, 20.0, 1e5])
    d = jax.jit(lambda z, ref: jax.jvp(lambda z: out(z, ref), (z,), (dz,))[1], static_argnums=1)
    lean, ref = np.asarray(d(z, False)), np.asarray(d(z, True))
    np.testing.assert_allclose(lean, ref, rtol=1e-10, atol=1e-12 * np.max(np.abs(ref)))


def test_beads_have_no_lean_equations():
    m = SpatialTow(TABLE1, TetherLine(beads=2), "beads")
    with pytest.raises(ValueError, match="tether must be 'rigid' or 'elastic'"):
        m.lean_accelerations(0.0, jnp.ones(16), jnp.zeros(16))


@pytest.mark.slow
def test_generated_file_is_current():
    pytest.importorskip("sympy")
    from tether_jax.tow.spatial import _generate as _spatial_generate

    assert _spatial_generate.source() == open(_spatial_lean.__file__).read(), (
        "tether_jax/tow/spatial/_lean.py is stale: run `python -m tether_jax.tow.spatial._generate`"
    )
