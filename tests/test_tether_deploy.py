"""Deployment: laws (23), insertion (27)-(31), insertion times, jit/vmap/grad."""

import json
import pathlib

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax  # noqa: F401  (float64)
from tether_jax.tether import (
    ChainState,
    FamilyLaw,
    KinematicLaw,
    TetherSystem,
    chain_diagnostics,
    deploy,
    insert_bead,
    paper_deployment,
)

REF = pathlib.Path(__file__).resolve().parents[2] / "shared" / "validation" / "deploy_paper.json"


def ref():
    if not REF.exists():
        pytest.skip("shared validation data absent")
    return json.loads(REF.read_text())


def test_scenario1_stage_times_vs_reference():
    law = KinematicLaw()
    r = ref()
    np.testing.assert_allclose(
        law.stage_times(law.initial_phase()), r["scenario1_stage_times_s"], rtol=1e-12
    )
    l1 = law.profile(law.stage_times(law.initial_phase())[0], law.initial_phase())[0]
    np.testing.assert_allclose(l1, r["scenario1_l1_l3_m"][0], rtol=1e-12)
    t3 = law.stage_times(law.initial_phase())[2]
    np.testing.assert_allclose(
        law.profile(t3, law.initial_phase())[0], r["scenario1_l1_l3_m"][1], rtol=1e-12
    )


def test_law_is_continuous_and_smooth():
    law = KinematicLaw()
    ph = law.initial_phase()
    for tk in law.stage_times(ph):
        lm, vm, _ = law.profile(tk - 1e-7, ph)
        lp, vp, _ = law.profile(tk + 1e-7, ph)
        assert abs(float(lp - lm)) < 1e-6 and abs(float(vp - vm)) < 1e-6
    assert float(law.profile(1e6, ph)[0]) == pytest.approx(31000.0)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"w0": 0.0013}, "t1"),
        ({"l2": 100.0}, "l2"),
        ({"l4": 3200.0}, "l3"),
        ({"w1": 0.001}, "w1"),
        ({"v1": -1.0}, "v1"),
        ({"l0": -1.0}, "l0"),
    ],
)
def test_inconsistent_law_rejected(kw, name):
    with pytest.raises(ValueError, match=name):
        KinematicLaw(**kw)


def test_family_x0_and_closed_form_insertion_times():
    r = ref()
    law = FamilyLaw(-1.0, r["omega0_rad_s"])
    np.testing.assert_allclose(law.x0, r["x0_for_v0_minus1_m"], rtol=1e-12)
    sysm = TetherSystem(num_points=40)
    tau = law.insertion_times(sysm.segment_length, sysm.insertion_offset, 5)
    np.testing.assert_allclose(tau, r["tau_N_s_Nmax40_lambda2_first5"], rtol=1e-12)
    with pytest.raises(ValueError, match="family_v0"):
        FamilyLaw(0.0, 1e-3)


TS = jnp.linspace(0.0, 2400.0, 25)


@pytest.fixture(scope="module")
def family40():
    # throw=False and this ts shape: the same compiled program serves _loss below
    model, y0 = paper_deployment("family", n_max=40)
    return model, deploy(model, y0, TS, throw=False)


def test_insertion_times_by_events_vs_reference(family40):
    model, res = family40
    assert bool(res.success)
    tau = ref()["tau_N_s_Nmax40_lambda2_first5"][:3]
    # event location on the simulated |r1 - r2| vs the closed form on the law: they differ
    # by the 0.05 mm length jumps of (27); measured 7e-6 .. 8e-5 s
    np.testing.assert_allclose(res.insertion_times[:3], tau, atol=2e-3)
    assert bool(jnp.all(jnp.isinf(res.insertion_times[3:])))
    assert res.max_length_error < 1e-3  # paper: tenths of a mm
    assert not bool(res.slack)
    d = chain_diagnostics(model, res)
    assert int(d.num_points[0]) == 2 and int(d.num_points[-1]) == 5
    np.testing.assert_allclose(d.length, d.length_law, atol=1e-3)
    # the family (14): capsule stays near x = x0 while z = v0 t (v0 = -1 m/s)
    assert abs(float(d.x[0]) - 574.07) < 0.1
    np.testing.assert_allclose(d.z[-1], -2400.0, rtol=0.1)


def _two_body_state(n=40):
    model, y0 = paper_deployment("family", n_max=n)
    cfg = model.initial_config()
    a, lam = model.system.segment_length, model.system.insertion_offset
    R1, V1 = y0.position[0], y0.velocity[0]
    e = jnp.array([0.3, -0.5, 0.8]) / jnp.linalg.norm(jnp.array([0.3, -0.5, 0.8]))
    R2 = R1 + (a + lam) * e
    V2 = V1 + 0.9 * e + jnp.array([0.01, 0.02, 0.005])
    pos = y0.position.at[-1].set(R2)
    vel = y0.velocity.at[-1].set(V2)
    return model, ChainState(pos, vel), cfg


def test_insertion_remap_27_31():
    model, y, cfg = _two_body_state()
    y2, c2 = insert_bead(model, y, cfg)
    m, M1, M2 = model.system.bead_mass, cfg.satellite_mass, model.system.capsule_mass
    assert int(c2.first) == int(cfg.first) - 1
    np.testing.assert_allclose(c2.satellite_mass, M1 - m, rtol=1e-15)
    s = int(c2.first)
    # centre of mass and momentum of {m1, m2} equal those of M1 (27), (30)
    com = ((M1 - m) * y2.position[0] + m * y2.position[s]) / M1
    np.testing.assert_allclose(com, y.position[0], atol=1e-8)
    p12 = (M1 - m) * y2.velocity[0] + m * y2.velocity[s]
    np.testing.assert_allclose(p12, M1 * y.velocity[0], rtol=1e-13, atol=1e-9)
    # the new fixed segment has length a and zero stretching rate (31)
    d = y2.position[-1] - y2.position[s]
    np.testing.assert_allclose(jnp.linalg.norm(d), model.system.segment_length, rtol=1e-12)
    assert abs(float(jnp.dot(d, y2.velocity[-1] - y2.velocity[s]))) < 1e-8
    # reel-out rate continuous; length jump lambda m/(M1 - m) (0.05 mm for this system)
    e = d / jnp.linalg.norm(d)
    u_old = jnp.dot(e, y.velocity[-1] - y.velocity[0])
    u_new = jnp.dot(e, y2.velocity[s] - y2.velocity[0])
    np.testing.assert_allclose(u_new, u_old, rtol=1e-10)  # differences of 7.7 km/s velocities
    l_new = jnp.linalg.norm(y2.position[s] - y2.position[0])
    # positions ~6.6e6 m carry ~1e-9 m of float64 rounding
    np.testing.assert_allclose(l_new - 2.0, 2.0 * m / (M1 - m), atol=2e-9)
    # total momentum changes only by the capsule's jump M2 * (-m u / M1) e (paper: 3.2e-5 m/s)
    w = model.point_weights(c2)
    P_new = jnp.sum(w[:, None] * y2.velocity, axis=0)
    P_old = jnp.sum(model.point_weights(cfg)[:, None] * y.velocity, axis=0)
    # totals ~5e7 kg m/s: float64 rounding ~1e-8
    np.testing.assert_allclose(P_new - P_old, -M2 * m * u_old / M1 * e, atol=5e-8)
    # reel slots stay on the satellite
    np.testing.assert_allclose(y2.position[1], y2.position[0], rtol=0, atol=0)


TS_LOSS = jnp.linspace(0.0, 600.0, 25)  # one insertion (552.7 s for v0 = -1 m/s)


def _loss(v0, adjoint=None):
    mm = paper_deployment("family", n_max=40)[0].law.mean_motion
    model, y0 = paper_deployment("family", n_max=40, law=FamilyLaw(v0, mm))
    # with the default adjoint: the program compiled for the family40 fixture
    res = deploy(model, y0, TS_LOSS, throw=False, adjoint=adjoint)
    d = res.states.position[-1, -1] - res.states.position[-1, 0]
    return jnp.linalg.norm(d), res


def test_vmap_and_derivative_over_two_laws(family40):
    # forward mode (ForwardMode adjoint) under vmap: the derivative through the insertion
    # event for both laws in one compiled program (reverse mode: the slow test below)
    v0s = jnp.array([-1.0, -1.05])
    fwd = dfx.ForwardMode()
    jvp = lambda v: jax.jvp(lambda u: _loss(u, fwd)[0], (v,), (jnp.ones(()),))
    vals, derivs = eqx.filter_jit(jax.vmap(jvp))(v0s)
    singles = [_loss(v) for v in v0s]
    # batched event root-finding/step control differ at the integration tolerance
    np.testing.assert_allclose(vals, [float(x[0]) for x in singles], rtol=1e-7)
    for _, res in singles:  # each crossed exactly one insertion
        assert bool(res.success) and int(jnp.sum(jnp.isfinite(res.insertion_times))) == 1
    h = 1e-4
    fd = (_loss(jnp.asarray(-1.0 + h))[0] - _loss(jnp.asarray(-1.0 - h))[0]) / (2 * h)
    # through an insertion event; adaptive steps make the discrete map slightly rough
    np.testing.assert_allclose(derivs[0], fd, rtol=1e-4)


@pytest.mark.slow
def test_reverse_mode_grad_matches_forward_mode():
    # jax.grad through the deployment (RecursiveCheckpointAdjoint, event times by the
    # implicit function theorem); its compilation alone takes 1-2 min on 2 cores
    v0 = jnp.asarray(-1.0)
    g = eqx.filter_jit(jax.grad(lambda v: _loss(v)[0]))(v0)
    fwd = dfx.ForwardMode()
    _, d = eqx.filter_jit(lambda v: jax.jvp(lambda u: _loss(u, fwd)[0], (v,), (jnp.ones(()),)))(v0)
    np.testing.assert_allclose(g, d, rtol=1e-8)  # two AD modes of the same discrete map


def test_scenario1_two_body_law_switch():
    # Sec. 3, scenario 1 on the two-mass model up to just after t1 (point gravity, no air)
    model, y0 = paper_deployment("1", n_max=2)
    law = model.law
    t1 = float(law.stage_times(law.initial_phase())[0])
    ts = jnp.array([0.0, 0.5 * t1, t1, 450.0])
    res = deploy(model, y0, ts)
    assert bool(res.success) and not bool(res.slack)
    d = chain_diagnostics(model, res)
    np.testing.assert_allclose(
        d.length, [law.profile(t, law.initial_phase())[0] for t in ts], atol=1e-6
    )  # the constraint holds to the tolerance
    np.testing.assert_allclose(np.asarray(d.length_rate)[[0, 3]], [1.5, 1.0], atol=1e-6)
    assert res.max_length_error < 1e-6
    # tension jump at t1 from (16): Delta T = -m Delta l'' with the reduced mass m
    y, cfg = jax.tree.map(lambda x: x[2], res.states), res.config_at(2)
    tension = eqx.filter_jit(lambda t: model.tensions_and_accelerations(t, y, cfg)[0][0])
    T = [float(tension(t1 + dt)) for dt in (-1e-6, 1e-6)]
    m = 6300.0 * 17.0 / 6317.0
    np.testing.assert_allclose(T[1] - T[0], -m * (0.0 - law.w0), rtol=1e-6)
    assert T[1] > 0 and res.min_tension > 0
