"""Bead-chain model: tension solve, two-body limit, stationary solution, invariants."""

import json
import math
import pathlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax  # noqa: F401  (float64)
from tether_jax.environment import ExponentialAtmosphere, J2Gravity, PointMassGravity
from tether_jax.tether import (
    BeadChain,
    ChainState,
    OrbitParams,
    TetherEnvironment,
    TetherSystem,
    TwoBodyTether,
    default_environment,
    paper_deployed,
    paper_deployment,
    simulate_chain,
    solve_tridiagonal,
)
from tether_jax.tether._tension import tridiagonal_to_dense

REF = pathlib.Path(__file__).resolve().parents[2] / "shared" / "validation" / "deploy_paper.json"
MU = 3.986004418e14


# one compiled tension solve per chain size (op-by-op evaluation of its scans is slow)
_tensions = eqx.filter_jit(lambda model, t, y, cfg: model.tensions_and_accelerations(t, y, cfg))


def ref():
    if not REF.exists():
        pytest.skip("shared validation data absent")
    return json.loads(REF.read_text())


def test_thomas_matches_dense_solve():
    rng = np.random.default_rng(0)
    n = 12
    lo, up = rng.normal(size=n), rng.normal(size=n)
    diag = np.abs(lo) + np.abs(up) + 1.0 + rng.random(n)  # diagonally dominant as (26)
    b = rng.normal(size=n)
    x = solve_tridiagonal(*map(jnp.asarray, (lo, diag, up, b)))
    dense = tridiagonal_to_dense(jnp.asarray(lo), jnp.asarray(diag), jnp.asarray(up))
    # float64, condition number ~10: agreement to ~1e-13
    np.testing.assert_allclose(x, jnp.linalg.solve(dense, b), rtol=1e-12, atol=1e-13)


def _perturbed_chain(n=8, seed=1):
    model, y = paper_deployed(n)
    rng = np.random.default_rng(seed)
    pos = y.position + jnp.asarray(rng.normal(size=y.position.shape)) * 30.0
    vel = y.velocity + jnp.asarray(rng.normal(size=y.velocity.shape)) * 0.05
    return model, ChainState(pos.at[0].set(y.position[0]), vel)


def test_tensions_enforce_constraint_accelerations():
    # second derivative of |r_{i+1} - r_i|^2 must vanish for the solved tensions
    model, y = _perturbed_chain()
    cfg = model.initial_config()
    T, acc = _tensions(model, 0.0, y, cfg)
    dr = y.position[1:] - y.position[:-1]
    dv = y.velocity[1:] - y.velocity[:-1]
    da = acc[1:] - acc[:-1]
    g2 = jnp.sum(dr * da, axis=-1) + jnp.sum(dv * dv, axis=-1)
    # terms are ~|dv|^2 ~ 1e-2 m^2/s^2; float64 cancellation leaves ~1e-12
    assert jnp.max(jnp.abs(g2)) < 1e-9
    assert T.shape == (7,)


def test_tension_solve_vs_dense_lagrange_multipliers():
    # independent: T = (J M^-1 J^T)^-1 (J M^-1 F + |dv|^2/l) with the dense constraint Jacobian
    model, y = _perturbed_chain(8, seed=3)  # same size as above: no new compilation
    cfg = model.initial_config()
    T, _ = _tensions(model, 0.0, y, cfg)
    n = 8
    m = np.asarray(model.masses(cfg))
    a_ext = np.asarray(
        model.environment.accelerations(0.0, y.position, y.velocity, model.ballistic(0.0, y, cfg))
    )
    P, V = np.asarray(y.position), np.asarray(y.velocity)
    J = np.zeros((n - 1, 3 * n))
    for i in range(n - 1):
        e = (P[i + 1] - P[i]) / np.linalg.norm(P[i + 1] - P[i])
        J[i, 3 * i : 3 * i + 3], J[i, 3 * i + 3 : 3 * i + 6] = -e, e
    Minv = np.repeat(1.0 / m, 3)
    K = (J * Minv) @ J.T
    dv = V[1:] - V[:-1]
    L = np.linalg.norm(P[1:] - P[:-1], axis=-1)
    rhs = J @ a_ext.ravel() + np.sum(dv * dv, -1) / L
    np.testing.assert_allclose(T, np.linalg.solve(K, rhs), rtol=1e-9)


def test_n40_radial_tension_vs_reference():
    # the reference: J2 and the CLI's exponential atmosphere, satellite point m_1 = 6300 kg
    # with the beads on top (Sec. 4); measured 2.5074964549 / 2.1330961160 N, 1.1e-12
    # relative (docs/deployment.md); m_1 = 6294 kg would be 3.5e-6 / 3.0e-6 off
    r = ref()["N40_radial_ic_tension_t0_N"]
    atm = ExponentialAtmosphere(rho0=7.248e-11, h0=250e3, scale_height=45.546e3)
    env = default_environment(gravity=J2Gravity(), atmosphere=atm)
    model, y = paper_deployed(40, environment=env)
    cfg = model.initial_config()
    np.testing.assert_array_equal(model.masses(cfg)[0], 6300.0)
    T, _ = _tensions(model, 0.0, y, cfg)
    np.testing.assert_allclose(T[0], r["satellite_end"], rtol=1e-9)
    np.testing.assert_allclose(T[-1], r["capsule_end"], rtol=1e-9)
    assert T[0] > T[-1]  # T_1 > T_{N-1}: the tether's own weight
    assert bool(jnp.all(jnp.diff(T) < 0))


def test_mass_conventions_deployed_vs_deployment():
    # Sec. 4: m_1 = M1, beads on top; Sec. 5: the beads leave M1, m_1 = M1 - k m
    model, _ = paper_deployed(6)
    m = np.asarray(model.masses(model.initial_config()))
    np.testing.assert_allclose(m, [6300.0, 1.5, 1.5, 1.5, 1.5, 17.0], rtol=1e-15)
    dep, _ = paper_deployment("family", n_max=6)
    for first, k in ((5, 0), (3, 2), (1, 4)):
        cfg = dep.initial_config(first=first)
        np.testing.assert_allclose(cfg.satellite_mass, 6300.0 - k * 1.5, rtol=1e-15)


def test_orbit_mean_motion_vs_reference():
    np.testing.assert_allclose(OrbitParams().mean_motion(), ref()["omega0_rad_s"], rtol=1e-12)


def test_chain_n2_equals_two_body_model():
    model, y0 = paper_deployment("1", n_max=2)
    y = ChainState(y0.position.at[1].add(jnp.array([3.0, -2.0, 1.0])), y0.velocity)
    two = TwoBodyTether(6300.0, 17.0, 0.0016, 0.023, model.environment, model.law)
    cfg = model.initial_config()
    T, acc = _tensions(model, 10.0, y, cfg)
    f_two = two.vector_field(10.0, y, cfg.phase)
    np.testing.assert_allclose(acc, f_two.velocity, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(T[0], two.tether_tension(10.0, y, cfg.phase), rtol=1e-12)


def _stationary(l=31000.0, m1=6300.0, m2=17.0, r1=6.7e6):
    w2 = (MU * m1 / r1**2 + MU * m2 / (r1 - l) ** 2) / (m1 * r1 + m2 * (r1 - l))  # (6)
    w = math.sqrt(w2)
    T = m1 * (w2 * r1 - MU / r1**2)  # (7)
    pos = jnp.array([[r1, 0.0, 0.0], [r1 - l, 0.0, 0.0]])
    vel = jnp.array([[0.0, w * r1, 0.0], [0.0, w * (r1 - l), 0.0]])
    return ChainState(pos, vel), w, T


def test_stationary_solution_13_reproduced():
    y0, w, T_exact = _stationary()
    sysm = TetherSystem(tether_mass=0.0, num_points=2)
    model = BeadChain(sysm, TetherEnvironment(PointMassGravity()))
    ts = jnp.linspace(0.0, 2 * math.pi / w, 9)
    res = simulate_chain(model, y0, ts)
    cfg = model.initial_config()
    T = eqx.filter_jit(jax.vmap(lambda y: model.tensions_and_accelerations(0.0, y, cfg)[0][0]))(
        res.states
    )
    # exact relative equilibrium: T stays at (7) to integration accuracy
    np.testing.assert_allclose(T, T_exact, rtol=1e-7)
    m = 6300.0 * 17.0 / 6317.0
    # the linearised (13): T = 3 m w^2 l, good to O(l/r) = 0.5 %
    np.testing.assert_allclose(T_exact, 3 * m * w**2 * 31000.0, rtol=1e-2)
    ang = jnp.arctan2(res.states.position[:, :, 1], res.states.position[:, :, 0])
    np.testing.assert_allclose(ang[:, 0], ang[:, 1], atol=1e-9)  # stays collinear with P0


@pytest.fixture(scope="module")
def fixed_n10():
    orbit = OrbitParams()
    env = TetherEnvironment(PointMassGravity(), None, orbit.epoch_j2000)
    sysm = TetherSystem(tether_length=3444.0 * 9, num_points=10)
    out = {}
    for k in (0.0, 0.05):
        model, y0 = paper_deployed(10, system=sysm, environment=env, baumgarte_rate=k)
        ts = jnp.linspace(0.0, 5410.0, 41)
        out[k] = (model, simulate_chain(model, y0, ts, rtol=1e-8, atol=1e-7))
    return out


def _drift(model, res):
    P = res.states.position
    L = jnp.linalg.norm(P[:, 1:] - P[:, :-1], axis=-1)
    return float(jnp.max(jnp.abs(L - model.system.segment_length)))


def test_energy_conserved_fixed_lengths_no_drag(fixed_n10):
    model, res = fixed_n10[0.0]
    cfg = model.initial_config()
    E = jax.vmap(lambda t, y: model.energy(t, y, cfg))(res.ts, res.states)
    rel = float(jnp.max(jnp.abs(E - E[0]) / jnp.abs(E[0])))
    # rtol 1e-8, dense-output points: the error is at the tolerance's level and moves with
    # the step sequence, which rounding moves: measured 7.1e-9 (99 steps) with XLA's default
    # CPU loops and 1.37e-8 (99 steps) with tether_jax's one-kernel loops (_config); 1.7e-9
    # and 1.9e-9 at rtol 1e-10. The reference quotes 5.4e-12 at *step* points and ~300x
    # worse on dense output.
    assert rel < 3e-8, rel
    assert not bool(res.slack)
    model1, res1 = fixed_n10[0.05]
    E1 = jax.vmap(lambda t, y: model1.energy(t, y, cfg))(res1.ts, res1.states)
    rel1 = float(jnp.max(jnp.abs(E1 - E1[0]) / jnp.abs(E1[0])))
    assert rel1 < 1e-12 and rel1 < rel / 100, rel1  # stabilised: measured 3.6e-14


def test_constraint_drift_bounded_and_stabilised(fixed_n10):
    model0, res0 = fixed_n10[0.0]
    model1, res1 = fixed_n10[0.05]
    d0, d1 = _drift(model0, res0), _drift(model1, res1)
    # rtol 1e-8, one orbit, N = 10, 3.4 km segments; measured 4.0e-4 m and 1.9e-4 m
    assert d0 < 1e-3, d0  # acceleration-level enforcement only
    assert d1 < 0.7 * d0, (d1, d0)  # Baumgarte k = 0.05 1/s


def test_vector_field_jit_vmap_and_no_recompile():
    model, y = _perturbed_chain()  # N = 8 as above: the tension solve is already compiled
    cfg = model.initial_config()
    f = lambda m, y: m.vector_field(0.0, y, cfg)
    run = eqx.filter_jit(eqx.debug.assert_max_traces(f, max_traces=1))
    out = run(model, y)
    run(eqx.tree_at(lambda m: m.system.capsule_mass, model, jnp.asarray(20.0)), y)  # no retrace
    # the vector field is the tension solve's accelerations (compiled separately)
    np.testing.assert_allclose(out.velocity, _tensions(model, 0.0, y, cfg)[1], rtol=1e-12)
    ys = jax.tree.map(lambda x: jnp.stack([x, x * (1 + 1e-7)]), y)
    out2 = eqx.filter_jit(jax.vmap(f, in_axes=(None, 0)))(model, ys)
    np.testing.assert_allclose(out2.velocity[0], out.velocity, rtol=1e-12)
    assert not np.allclose(out2.velocity[1], out.velocity, rtol=1e-12, atol=0)
    assert out.velocity.dtype == jnp.float64


def test_system_validation_names_parameter():
    with pytest.raises(ValueError, match="capsule_mass"):
        TetherSystem(capsule_mass=-1.0)
    with pytest.raises(ValueError, match="num_points"):
        TetherSystem(num_points=1)
    with pytest.raises(ValueError, match="tether_mass"):
        TetherSystem(tether_mass=7000.0, num_points=5)


def test_integrate_t0_needs_saveat():
    from tether_jax.solve import integrate

    with pytest.raises(ValueError, match="saveat"):
        integrate(lambda t, y, a: -y, jnp.ones(2), jnp.linspace(0.0, 1.0, 3), t0=0.5)
