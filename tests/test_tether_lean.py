"""The chain's hot path (slices instead of gathers/scatters) against a dense reference.

The reference assembles the constraint mechanics of (24)-(26) generically, in NumPy: the
accelerations are affine in the tensions, ``a = a_ext + B T``, with ``B`` built from the
segment list (head, tail, unit vector) of the masked chain; each kinematic segment's
constraint ``e.(a_head - a_tail) = -(|dv|^2 - target + stab)/l`` (or ``T_1 = T0`` under
tension control) is one row of a dense linear system. Random states, every kind of
configuration (deployed, reel beads, two bodies, tension control, Baumgarte): tensions and
constraint accelerations agree to 1e-12 relative.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax  # noqa: F401  (float64)
from tether_jax.environment import ExponentialAtmosphere, J2Gravity
from tether_jax.tether import (
    ChainConfig,
    ChainState,
    OrbitParams,
    default_environment,
    paper_deployed,
    paper_deployment,
)

N = 8
_tensions = eqx.filter_jit(lambda model, t, y, cfg: model.tensions_and_accelerations(t, y, cfg))


def _env():
    return default_environment(
        OrbitParams(),
        gravity=J2Gravity(),
        atmosphere=ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3),
    )


def _dense_reference(model, t, y, cfg):
    n = model.num_points
    first = int(cfg.first)
    P, V = np.asarray(y.position), np.asarray(y.velocity)
    m = np.asarray(model.masses(cfg))
    a_ext = np.asarray(
        model.environment.accelerations(t, y.position, y.velocity, model.ballistic(t, y, cfg))
    )
    chain = [0] + list(range(first, n))
    segs = [(chain[i + 1], chain[i]) for i in range(len(chain) - 1)]  # (head slot, tail)
    l1, l1d, l1dd = (float(x) for x in model.first_target(t, cfg))
    a = float(model.system.segment_length)
    k = float(model.baumgarte_rate)
    ns = len(segs)
    B = np.zeros((n, 3, ns))
    E = []
    for s, (h, tl) in enumerate(segs):
        d = P[h] - P[tl]
        e = d / np.linalg.norm(d)
        E.append(e)
        B[h, :, s] -= e / m[h]
        B[tl, :, s] += e / m[tl]
    Amat = np.zeros((ns, ns))
    rhs = np.zeros(ns)
    for s, (h, tl) in enumerate(segs):
        e = E[s]
        if s == 0 and bool(cfg.tension_control):
            Amat[s, s] = 1.0
            rhs[s] = float(model.law.stage1_tension())
            continue
        dr, dv = P[h] - P[tl], V[h] - V[tl]
        L = np.linalg.norm(dr)
        lt, ltd, target = (l1, l1d, l1 * l1dd + l1d**2) if s == 0 else (a, 0.0, 0.0)
        g, gd = 0.5 * (L**2 - lt**2), dr @ dv - lt * ltd
        Amat[s] = e @ (B[h] - B[tl])
        rhs[s] = -e @ (a_ext[h] - a_ext[tl]) - (dv @ dv - target + 2 * k * gd + k * k * g) / L
    T = np.linalg.solve(Amat, rhs)
    acc = a_ext + B @ T
    acc[1:first] = acc[0]  # reel beads ride on the satellite
    tension = np.zeros(n - 1)
    for s, (h, _) in enumerate(segs):
        tension[h - 1] = T[s]
    return tension, acc - a_ext, a_ext


def _random_state(y, rng, first):
    pos = np.asarray(y.position).copy()
    vel = np.asarray(y.velocity).copy()
    pos[first:] += rng.normal(size=pos[first:].shape) * 30.0
    vel[first:] += rng.normal(size=vel[first:].shape) * 0.05
    pos[1:first] = pos[0]
    vel[1:first] = vel[0]
    return ChainState(jnp.asarray(pos), jnp.asarray(vel))


def _check(model, t, y, cfg):
    T, acc = _tensions(model, t, y, cfg)
    T_ref, dacc_ref, a_ext = _dense_reference(model, t, y, cfg)
    assert np.max(np.abs(np.asarray(T) - T_ref)) <= 1e-12 * np.max(np.abs(T_ref))
    dacc = np.asarray(acc) - a_ext
    assert np.max(np.abs(dacc - dacc_ref)) <= 1e-12 * np.max(np.abs(dacc_ref))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_deployed_chain_vs_dense_reference(seed):
    model, y = paper_deployed(N, environment=_env())
    _check(model, 10.0 * seed, _random_state(y, np.random.default_rng(seed), 1),
           model.initial_config())


@pytest.mark.parametrize("first", [1, 3, N - 2, N - 1])
@pytest.mark.parametrize("scenario", ["1", "2"])
def test_deployment_configs_vs_dense_reference(first, scenario):
    # reel beads (first > 1), the two-body case (first = N-1), scenario 2's tension control
    model, y = paper_deployment(scenario, n_max=N, environment=_env(), baumgarte_rate=0.05)
    cfg0 = model.initial_config()
    sat = model.system.satellite_mass - (N - 1 - first) * model.system.bead_mass
    cfg = ChainConfig(jnp.asarray(first), sat, cfg0.tension_control, cfg0.phase)
    rng = np.random.default_rng(first)
    y = _random_state(y, rng, first)
    # segment lengths near the law's and a's, so the chain is a plausible state
    _check(model, 100.0, y, cfg)


def test_vmapped_field_equals_single():
    model, y = paper_deployed(N, environment=_env())
    cfg = model.initial_config()
    rng = np.random.default_rng(5)
    ys = [_random_state(y, rng, 1) for _ in range(3)]
    yb = jax.tree.map(lambda *x: jnp.stack(x), *ys)
    f = eqx.filter_jit(lambda yy: model.vector_field(0.0, yy, cfg))
    fb = eqx.filter_jit(jax.vmap(lambda yy: model.vector_field(0.0, yy, cfg)))(yb)
    for i, yy in enumerate(ys):
        np.testing.assert_allclose(fb.velocity[i], f(yy).velocity, rtol=1e-14, atol=0)


def test_unrolled_dopri8_step_equals_diffrax():
    # same tableau: one step's solution, error estimate and dense output agree to rounding
    import diffrax as dfx

    from tether_jax.solve import UnrolledERK

    def vf(t, y, args):
        r = y["r"]
        return {"r": y["v"], "v": -r / jnp.sum(r * r) ** 1.5 + 1e-3 * jnp.sin(t)}

    term = dfx.ODETerm(vf)
    y0 = {"r": jnp.array([1.0, 0.1, 0.0]), "v": jnp.array([0.0, 1.1, 0.2])}

    def one(solver):
        st = solver.init(term, 0.0, 0.3, y0, None)
        y1, err, dense, _, _ = solver.step(term, 0.0, 0.3, y0, None, st, False)
        mid = solver.interpolation_cls(t0=0.0, t1=0.3, **dense).evaluate(0.17)
        return y1, err, mid

    ref, new = jax.jit(lambda: one(dfx.Dopri8()))(), jax.jit(lambda: one(UnrolledERK(dfx.Dopri8())))()
    # states ~1: the error estimate (~1e-10, a difference of O(0.1) terms) to rounding
    for a, b in zip(jax.tree.leaves(ref), jax.tree.leaves(new)):
        np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-15)
    with pytest.raises(ValueError, match="base"):
        UnrolledERK(dfx.Kvaerno5())


def test_unrolled_solver_vmapped_chain_matches_dopri8():
    from tether_jax.tether import simulate_chain

    model, y = paper_deployed(4, environment=_env())
    ts = jnp.array([0.0, 300.0])
    dv = jnp.array([[0.0, 0.0, 0.0], [1e-3, -2e-3, 5e-4]])
    yb = ChainState(jnp.stack([y.position] * 2), y.velocity[None] + dv[:, None, :])

    def final(yy, solver):
        r = simulate_chain(model, yy, ts, rtol=1e-11, atol=1e-11, solver=solver, throw=False)
        return r.states.position[-1], r.success

    pb, ok = eqx.filter_jit(jax.vmap(lambda yy: final(yy, "dopri8_unrolled")))(yb)
    p0, _ = eqx.filter_jit(lambda yy: final(yy, "dopri8"))(jax.tree.map(lambda x: x[1], yb))
    assert bool(jnp.all(ok))
    np.testing.assert_allclose(pb[1], p0, rtol=0, atol=1e-5)  # metres, both to ~1e-6 m
