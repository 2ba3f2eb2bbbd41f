"""Invariants of the spatial tow (tether_jax.tow.spatial): planar limit, limits of the
tether models, Jacobi integral through slack and snap, an independent Newton-Euler check.

Compile-once module fixtures; every run uses ``n_out = 11`` and the default ``max_steps``,
so each tether model compiles once (t_end, tolerances, EA, masses are traced); the rigid
configuration of ``rigid_paper`` is shared by the planar-limit, out-of-plane, CLI and
sweep-reference runs, the elastic one of ``slack_run`` by the damping, EA-limit and CLI runs.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax as tj
from tether_jax import mechanics as lg
from tether_jax.tow import SpatialTow, TetherLine, TowParams, simulate_spatial
from tether_jax.tow.spatial import quaternion_matrix
from tether_jax.tow import ThrustProfile

CASE1 = TowParams(l1=30.0, F=2.0)
A0 = [0.1, 0.3, 0.0, 0.0, 0.0]  # the paper's case: theta0 = 0.1, alpha0 = 0.3, in the plane
N_OUT = 11


def _state3d(model):
    """A generic out-of-plane state with rates."""
    x, xd = model.initial_state(
        jnp.array([0.2, 0.3, -0.4, 0.15, 0.1]), jnp.array([0.01, -0.02, 0.03, 0.015])
    )
    if model.n_beads:  # bend the bead chain and give it its own velocity
        x = x.at[10:].add(0.3 * jnp.sin(jnp.arange(3 * model.n_beads)))
        xd = xd.at[10:].add(0.01 * jnp.cos(jnp.arange(3 * model.n_beads)))
    return x, xd


@pytest.fixture(scope="module")
def rigid_paper():
    return simulate_spatial(CASE1, A0, t_end=3000.0, n_out=N_OUT)


@pytest.fixture(scope="module")
def slack_run():
    """Elastic tether started slack (0.5 m short): slack, snap, bounce, repeated."""
    line = TetherLine(EA=1e4)
    kw = dict(line=line, tether="elastic", stretch0=-0.5, t_end=100.0, n_out=N_OUT)
    return simulate_spatial(CASE1, [0.1, 0.3, 0.0, 0.05, 0.0], rtol=1e-12, atol=1e-13, **kw)


# -- instantaneous checks (no integration) ------------------------------------------------


@eqx.filter_jit
def _planar_check(m, pl, q, qd):
    x, xd = m.initial_state(jnp.append(q, jnp.zeros(2)), jnp.append(qd, 0.0))
    xdd, lam = m.accelerations(0.0, x, xd)
    ang = lambda x_: m.angles(x_)[:3]
    rate = lambda x_, xd_: jax.jvp(ang, (x_,), (xd_,))[1]
    qdd = jax.jvp(rate, (x, xd), (xd, xdd))[1]
    return dict(
        angles=m.angles(x), qdd=qdd, ref=pl.accelerations(q, qd), T=lam[-1],
        T_ref=pl.tension(q, qd), h=m.jacobi(0.0, x, xd), h_ref=pl.energy(q, qd),
        R=m.positions(x)[:3, :2], R_ref=pl.body_positions(q), xdd=xdd,
    )


# paper gravity in the default run through the 3000 s planar limit (test_planar_limit_paper)
@pytest.mark.parametrize("gravity", [pytest.param("paper", marks=pytest.mark.slow), "exact"])
def test_planar_state_gives_planar_accelerations_tension_and_jacobi(gravity):
    q, qd = jnp.array([0.1, 0.3, 0.2]), jnp.array([0.01, -0.02, 0.03])
    c = _planar_check(SpatialTow(CASE1, gravity=gravity), tj.tow.make_model(CASE1, gravity), q, qd)
    assert np.allclose(c["angles"][:3], q, atol=1e-15) and np.all(c["angles"][3:] == 0.0)
    assert np.allclose(c["qdd"], c["ref"], rtol=1e-10, atol=1e-15)
    assert np.isclose(c["T"], c["T_ref"], rtol=1e-12)
    assert np.isclose(c["h"], c["h_ref"], rtol=1e-13)
    assert np.allclose(c["R"], c["R_ref"], atol=1e-12)
    assert np.all(np.asarray(c["xdd"])[[2, 4, 5, 9]] == 0.0)  # nothing leaves the plane


# rigid in the default run through the independent Newton-Euler check
@pytest.mark.parametrize("tether", [pytest.param("rigid", marks=pytest.mark.slow),
                                    pytest.param("elastic", marks=pytest.mark.slow), "beads"])
def test_dalembert_equations_match_the_lagrangian(tether):
    """The d'Alembert form used for speed equals Lagrange's equations of L (autodiff)."""
    m = SpatialTow(CASE1, TetherLine(beads=2, tether_damping=30.0), tether, "exact")

    @eqx.filter_jit
    def parts(m):
        x, xd = _state3d(m)
        x = x.at[0:3].multiply(1.001)  # stretched (taut) for the elastic tethers
        mode = jnp.ones(m.n_segments)
        xdd, lam = m.accelerations(0.0, x, xd, mode)
        M = lg.mass_matrix(m.lagrangian, x, xd)
        Q = lambda a, b: m.forces(0.0, a, b, mode)
        f = lg.generalised_force_residual(m.lagrangian, Q, x, xd)
        return xdd, lam, M, f, jax.jacfwd(m.constraints)(x)

    xdd, lam, M, f, C = parts(m)
    # Lagrange's equations hold with some multipliers: M x'' - f = -C^T mu
    res = M @ xdd - f
    mu = jnp.linalg.lstsq(C.T, -res)[0]
    assert np.max(np.abs(res + C.T @ mu)) < 1e-9 * np.max(np.abs(f))
    if tether == "rigid":  # the tether's multiplier (its tension) is the same
        assert np.isclose(mu[-1], lam[-1], rtol=1e-9)


def test_newton_euler_cross_check():
    """Rigid tether, paper gravity, a 3-D state: Newton's and Euler's laws for each body,
    written here from forces and torques (not from the model's energy)."""
    residuals = _newton_euler_residuals(SpatialTow(CASE1))
    scale = float(CASE1.F)
    for name, r in residuals.items():
        assert np.max(np.abs(r)) < 1e-10 * scale * (CASE1.l1 if name == "euler" else 1.0), name


@eqx.filter_jit
def _newton_euler_residuals(m):
    p = m.params
    x, xd = _state3d(m)
    xdd, lam = m.accelerations(0.0, x, xd)
    T = lam[-1]
    w0 = p.orbital_rate
    wv = jnp.array([0.0, 0.0, w0])
    pos = m.positions
    R, Rd = jax.jvp(pos, (x,), (xd,))
    Rdd = jax.jvp(lambda a, b: jax.jvp(pos, (a,), (b,))[1], (x, xd), (xd, xdd))[1]
    acc = Rdd + 2 * jnp.cross(wv, Rd) + jnp.cross(wv, jnp.cross(wv, R))  # inertial
    M = p.total_mass
    ex, ey = jnp.array([1.0, 0.0, 0.0]), jnp.array([0.0, 1.0, 0.0])
    tidal = lambda mi, Ri: mi * w0**2 * (3 * Ri[1] * ey - Ri)
    cm = lambda mi: mi * p.F / M * ex  # the centre of mass is held on its orbit
    d, e = x[0:3], x[7:10]
    n, u = d / jnp.linalg.norm(d), e / jnp.linalg.norm(e)
    r1 = p.m1 * acc[0] - (p.F * ex - T * n + tidal(p.m1, R[0]) - cm(p.m1))
    f3 = tidal(p.m3, R[2]) - cm(p.m3) - p.m3 * acc[2]
    N = jnp.dot(f3, u)  # rod force pulling the bob toward the hinge
    r3 = f3 - N * u
    r2 = p.m2 * acc[1] - (T * n + N * u + tidal(p.m2, R[1]) - cm(p.m2))
    # Euler: J Omega' + Omega x J Omega = torques (body components)
    A_of = lambda x_: quaternion_matrix(x_[3:7])

    def Omega(x_, xd_):
        A, Ad = jax.jvp(A_of, (x_,), (xd_,))
        W = A.T @ Ad
        return jnp.array([W[2, 1], W[0, 2], W[1, 0]]) + A.T @ wv

    Om, Om_d = jax.jvp(Omega, (x, xd), (xd, xdd))
    A = A_of(x)
    J = jnp.array([p.Jx, p.Jy, p.Jz])
    a = A[:, 0]
    tau = jnp.cross(p.x1 * a, T * n) + jnp.cross(p.x3 * a, N * u)
    yb = A.T @ ey
    tau_b = A.T @ tau + 3 * w0**2 * jnp.cross(yb, J * yb)
    res = J * Om_d + jnp.cross(Om, J * Om) - tau_b
    return dict(tug=r1, fuel=r3, debris=r2, euler=res)


def test_bad_input_names_the_parameter():
    for kw, name in [
        (dict(EA=0.0), "EA"),
        (dict(tether_mass=-1.0), "tether_mass"),
        (dict(tether_damping=-1.0), "tether_damping"),
        (dict(collision_radius=np.nan), "collision_radius"),
        (dict(beads=0), "beads"),
    ]:
        with pytest.raises(ValueError, match=f"`{name}`"):
            TetherLine(**kw)
    with pytest.raises(ValueError, match="`tether`"):
        SpatialTow(CASE1, tether="rope")
    with pytest.raises(ValueError, match="`gravity`"):
        SpatialTow(CASE1, gravity="orbit")
    with pytest.raises(ValueError, match="`angles0`"):
        simulate_spatial(CASE1, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="`n_out`"):
        simulate_spatial(CASE1, A0, n_out=1)


# -- trajectories ------------------------------------------------------------------------------


def test_planar_limit_paper(rigid_paper):
    ref = tj.tow.simulate(CASE1, A0[:3], t_end=3000.0, n_out=N_OUT, model="paper")
    r = rigid_paper
    assert bool(r.success)
    err = np.max(np.abs(np.asarray(r.angles[:, :3]) - np.asarray(ref.q)))
    assert err < 1e-9, err
    assert np.all(np.asarray(r.angles[:, 3:]) == 0.0) and np.all(np.asarray(r.x[:, 2]) == 0.0)
    assert np.allclose(r.tension, ref.tension, rtol=1e-8)
    # attitude parametrisation: quaternion norm and constraint drift stay at the tolerance
    assert float(r.constraint_drift) < 1e-8
    # the peak tension located between steps is not below any sampled value
    assert float(r.max_tension) >= float(np.max(r.tension))
    assert not bool(r.slack) and np.isnan(r.slack_time)


@pytest.mark.slow
def test_planar_limit_exact():
    r = simulate_spatial(CASE1, A0, gravity="exact", t_end=3000.0, n_out=N_OUT)
    ref = tj.tow.simulate(CASE1, A0[:3], t_end=3000.0, n_out=N_OUT, model="exact")
    err = np.max(np.abs(np.asarray(r.angles[:, :3]) - np.asarray(ref.q)))
    assert err < 1e-9, err


def test_jacobi_conserved_through_slack_and_snap(slack_run):
    r = slack_run
    assert bool(r.success) and bool(r.slack) and float(r.slack_time) == 0.0
    taut = np.asarray(r.segment_taut)
    n = int(r.num_segments)
    assert n >= 5 and taut[:n].any() and (~taut[:n]).any()  # several slack / taut intervals
    snaps = np.asarray(r.segment_max_tension)[:n][taut[:n]]
    assert np.all(snaps > 10 * 1.89)  # a snap is far above the steady tension
    h = np.asarray(r.jacobi)
    assert np.max(np.abs(h - h[0])) < 1e-9 * np.abs(h[0])
    # switch times are located: the tension is exactly zero in slack segments and the
    # stretch is zero at each switch (from slack to taut without damping)
    assert np.all(np.asarray(r.tension) >= 0.0)
    assert float(r.max_tension) >= float(np.max(r.tension))
    assert float(r.min_distance) <= float(np.min(r.tug_debris_distance))
    assert not bool(r.collision)


def test_throw_raises_when_the_segment_budget_runs_out(slack_run):
    """The ringing slack tether switches about 10 times per 100 s: 64 segments run out
    before 1000 s; success is False, and throw=True raises naming the budget (the same
    compiled program: t_end is traced, throw is checked on the result)."""
    kw = dict(line=TetherLine(EA=1e4), tether="elastic", stretch0=-0.5, t_end=1000.0,
              n_out=N_OUT, rtol=1e-12, atol=1e-13)
    a0 = [0.1, 0.3, 0.0, 0.05, 0.0]
    r = simulate_spatial(CASE1, a0, **kw)
    assert not bool(r.success) and int(r.num_segments) == 64
    # the extremes cover the part reached (the save times past it are NaN)
    assert np.isfinite(float(r.max_tension)) and np.isfinite(float(r.min_distance))
    with pytest.raises(RuntimeError, match="max_segments = 64"):
        simulate_spatial(CASE1, a0, throw=True, **kw)


def test_damping_dissipates(slack_run):
    line = TetherLine(EA=1e4, tether_damping=200.0)
    r = simulate_spatial(
        CASE1, [0.1, 0.3, 0.0, 0.05, 0.0], line=line, tether="elastic", stretch0=-0.5,
        t_end=100.0, n_out=N_OUT, rtol=1e-12, atol=1e-13,
    )
    h = np.asarray(r.jacobi)
    assert bool(r.success)
    assert np.all(np.diff(h) <= 1e-9 * abs(h[0])) and h[-1] < h[0] - 1e-3
    assert float(r.max_tension) < float(slack_run.max_tension)  # a damped snap is softer


def test_brief_contact_inside_one_step_is_located(slack_run):
    """A graze: no thrust, the slack tether, the debris spinning at 0.05 rad/s, the tug
    placed so that the chord's maximum (near t = 75.5 s) exceeds the rest length by about
    1 cm: a contact of 2.2 s, about 0.8 N, inside one of the free flight's ~6 s steps.
    The step-end switching condition alone stepped over it (one slack segment, no
    tension); the graze check stops the slack segment after the chord's maximum, finds
    the stretch positive, and re-runs the segment to locate the contact."""
    p = TowParams(l1=100.0, F=0.0)
    r = simulate_spatial(p, [0.0] * 5, [0.05, 0.0, 0.0, 0.0], line=TetherLine(EA=1e4),
                         tether="elastic", stretch0=-13.898, t_end=2 * np.pi / 0.05,
                         n_out=N_OUT, rtol=1e-9, atol=1e-10)
    n = int(r.num_segments)
    taut = np.asarray(r.segment_taut)[:n]
    start, end = np.asarray(r.segment_start)[:n], np.asarray(r.segment_end)[:n]
    assert bool(r.success) and n == 3 and list(taut) == [False, True, False]
    assert 70.0 < start[1] < 76.0 and 0.5 < end[1] - start[1] < 5.0
    assert 0.1 < float(r.max_tension) < 3.0 and start[1] < float(r.max_tension_time) < end[1]
    assert np.all(np.isfinite(np.asarray(r.segment_start)[n:]) == False)  # noqa: E712
    h = np.asarray(r.jacobi)  # no damping: conserved through the contact
    assert np.max(np.abs(h - h[0])) < 1e-7 * np.abs(h[0])


def test_elastic_converges_to_rigid_as_EA_grows():
    t_end, errs = 60.0, []
    rig = simulate_spatial(CASE1, A0, t_end=t_end, n_out=N_OUT)  # rtol 1e-11: error 2e-10
    for EA in (1e4, 1e5, 1e6):
        r = simulate_spatial(CASE1, A0, line=TetherLine(EA=EA), tether="elastic", t_end=t_end,
                             n_out=N_OUT, rtol=1e-12, atol=1e-13)
        assert bool(r.success) and not bool(r.slack)
        errs.append(np.max(np.abs(np.asarray(r.angles[:, :3] - rig.angles[:, :3]))))
    rate = np.log10(errs[0] / errs[1]), np.log10(errs[1] / errs[2])
    assert all(0.8 < k < 1.2 for k in rate), (errs, rate)  # error ~ 1 / EA


@pytest.mark.slow
def test_beads_converge_to_massless_elastic():
    line = dict(EA=2e3)
    t_end = 20.0
    ref = simulate_spatial(CASE1, A0, line=TetherLine(**line), tether="elastic",
                           t_end=t_end, n_out=N_OUT)
    errs = []
    for mass in (0.4, 0.04):
        r = simulate_spatial(
            CASE1, A0, line=TetherLine(tether_mass=mass, beads=2, **line), tether="beads",
            t_end=t_end, n_out=N_OUT,
        )
        assert bool(r.success)
        errs.append(np.max(np.abs(np.asarray(r.angles[:, :3] - ref.angles[:, :3]))))
    assert errs[1] < 0.2 * errs[0], errs


def test_out_of_plane_start_leaves_the_plane(rigid_paper):
    r = simulate_spatial(CASE1, [0.1, 0.3, 0.0, 0.1, 0.0], t_end=3000.0, n_out=N_OUT)
    assert bool(r.success) and float(r.constraint_drift) < 1e-8
    beta = np.asarray(r.angles[:, 3])
    assert np.max(np.abs(beta)) > 0.05 and np.max(np.abs(beta)) <= 0.1 + 1e-6
    assert float(np.max(np.abs(r.jacobi - r.jacobi[0]))) < 1e-9 * abs(float(r.jacobi[0]))


def test_compiler_options_only_at_the_top_level():
    """The spatial tow's programs compile with XLA's classic CPU emitters
    (``tether_jax._xla``): the model, the burn scenario and problem, and the spatial
    tow design ask for them, the planar design does not; ``options_jit`` uses them at the
    top level only (under a caller's trace JAX refuses compiler options) and computes the
    same either way."""
    from tether_jax import design
    from tether_jax._xla import CLASSIC_EMITTERS, options_jit, top_level
    from tether_jax.design import burn as mn
    from tether_jax.tow.spatial import COMPILER_OPTIONS, SpatialTow

    seen = []
    probe = lambda x: seen.append(top_level()) or x
    probe(1.0)
    jax.jit(probe)(1.0)
    jax.vmap(probe)(jnp.ones(2))
    assert seen == [True, False, False]
    sc = mn.BurnScenario()
    assert COMPILER_OPTIONS == CLASSIC_EMITTERS == {"xla_cpu_use_fusion_emitters": False}
    for owner in (SpatialTow(CASE1), sc, mn.BurnDesignProblem(sc, 3),
                  design.TowDesignProblem(model="spatial")):
        assert owner.compiler_options == CLASSIC_EMITTERS, type(owner).__name__
    assert design.TowDesignProblem().compiler_options is None
    f = options_jit(lambda m, x: m.params.F * jnp.sin(x))
    m, x = SpatialTow(CASE1), jnp.linspace(0.0, 1.0, 5)
    want = float(CASE1.F) * np.sin(np.asarray(x))
    for out in (f(m, x), jax.jit(f)(m, x), jax.vmap(f, in_axes=(None, 0))(m, x)):
        np.testing.assert_allclose(out, want, rtol=1e-15)


def test_knot_time_derivatives_match_central_differences():
    """The steps end at the thrust profile's kinks (ThrustProfile.kinks), so derivatives in
    the knot times are accurate to the tolerance, in both modes (``adjoint``): rigid
    tether, three kinks, against central differences at rtol 1e-12 (measured 1.4e-9
    relative either way; 9e-5 while the steps straddled the kinks)."""
    def run(z, rtol=1e-10, adjoint="reverse"):
        prof = ThrustProfile(jnp.concatenate([jnp.zeros(1), z]), jnp.array([2.0, 3.0, 1.0, 0.0]))
        r = simulate_spatial(CASE1, [0.0, 0.3, 0.0, 0.05, 0.0], thrust_profile=prof,
                             t_end=150.0, n_out=N_OUT, rtol=rtol, atol=0.1 * rtol,
                             adjoint=adjoint)
        return r.angles[-1]

    z = jnp.array([10.0, 30.0, 60.0])
    fd = jnp.stack([(run(z + e, 1e-12) - run(z - e, 1e-12)) / 2e-3 for e in 1e-3 * jnp.eye(3)],
                   axis=1)
    for jac, adjoint in ((jax.jacfwd, "forward"), (jax.jacrev, "reverse")):
        ad = jac(lambda z, a=adjoint: run(z, adjoint=a))(z)
        assert np.max(np.abs(ad - fd)) < 1e-7 * np.max(np.abs(fd)), adjoint
    with pytest.raises(ValueError, match="`adjoint` must be 'reverse' or 'forward'"):
        simulate_spatial(CASE1, adjoint="backward")


@pytest.mark.slow
def test_knot_time_derivatives_through_slack_and_snap():
    """Both modes through the located taut/slack segments (a damped elastic tether that
    goes slack when the burn ends and bounces): the final angles' and the first two
    switch times' derivatives in the knot times against central differences, each output
    relative to its largest (measured at most 1.4e-5 in either mode; 1e-4 for the angles
    and 2.5e-3 for the second switch time while the steps straddled the kinks)."""
    line = TetherLine(EA=1e4, tether_damping=50.0)

    def run(z, rtol=1e-10, adjoint="reverse"):
        prof = ThrustProfile(jnp.concatenate([jnp.zeros(1), z]), jnp.array([2.0, 3.0, 1.0, 0.0]))
        r = simulate_spatial(CASE1, [0.0, 0.3, 0.0, 0.05, 0.0], line=line, tether="elastic",
                             thrust_profile=prof, t_end=150.0, n_out=3, rtol=rtol,
                             atol=0.1 * rtol, adjoint=adjoint)
        return jnp.concatenate([r.angles[-1], r.segment_end[:2]])

    z = jnp.array([10.0, 30.0, 60.0])
    fd = jnp.stack([(run(z + e, 1e-12) - run(z - e, 1e-12)) / 2e-3 for e in 1e-3 * jnp.eye(3)],
                   axis=1)
    for jac, adjoint in ((jax.jacfwd, "forward"), (jax.jacrev, "reverse")):
        ad = jac(lambda z, a=adjoint: run(z, adjoint=a))(z)
        err = np.max(np.abs(ad - fd), axis=1) / np.max(np.abs(fd), axis=1)
        assert np.all(err < 3e-5), (adjoint, err)


@pytest.mark.slow
def test_vector_field_grad_matches_central_difference():
    m = SpatialTow(CASE1, TetherLine(beads=2), "beads")
    y = _state3d(m)
    f = eqx.filter_jit(lambda m, y: m.vector_field(0.0, y, jnp.ones(m.n_segments)))
    g = eqx.filter_jit(jax.grad(lambda EA: f(eqx.tree_at(lambda m: m.line.EA, m, EA), y)[1][0]))
    h = 1e-3 * float(m.line.EA)
    fd = (f(eqx.tree_at(lambda m: m.line.EA, m, m.line.EA + h), y)[1][0]
          - f(eqx.tree_at(lambda m: m.line.EA, m, m.line.EA - h), y)[1][0]) / (2 * h)
    assert np.isclose(g(m.line.EA), fd, rtol=1e-6)


@pytest.mark.slow
def test_simulate_vmaps_elastic_through_slack():
    """vmap through the event-located segments (the slow sweep test vmaps the rigid
    tether); ``throw=True`` traced: an ``error_if`` that passes when every member succeeds."""
    line = TetherLine(EA=1e4)
    run = lambda s, t_end=100.0: simulate_spatial(
        CASE1, [0.1, 0.3, 0.0, 0.05, 0.0], line=line, tether="elastic", stretch0=s,
        t_end=t_end, n_out=N_OUT, rtol=1e-12, atol=1e-13, throw=True)
    stretch0 = jnp.array([jnp.nan, -0.5])  # NaN: the default pre-stretch
    batch = jax.vmap(run)(stretch0)
    one = run(-0.5)
    assert np.allclose(batch.angles[1], one.angles, atol=1e-10)
    assert np.isclose(batch.max_tension[1], one.max_tension, rtol=1e-9)
    assert int(batch.num_segments[1]) == int(one.num_segments) and not bool(batch.slack[0])
    with pytest.raises(Exception, match="did not reach t_end"):  # 64 switches before 1000 s
        jax.block_until_ready(jax.vmap(lambda s: run(s, 1000.0))(stretch0))


def test_frequencies_rigid_in_plane_equal_planar():
    from tether_jax.tow.spatial import spatial_frequencies

    planar = np.asarray(tj.tow.omega_squared(CASE1))
    r = spatial_frequencies(CASE1)
    w2, labels = r["omega_squared"], r["modes"]
    assert len(w2) == 7 and list(w2) == sorted(w2)
    inplane = np.array([w for w, lab in zip(w2, labels, strict=True) if lab == "in-plane"])
    assert np.allclose(inplane, planar, rtol=1e-9)
    assert labels.count("out-of-plane") == 4 and abs(w2[0]) < 1e-12  # neutral roll (Jy = Jz)


@pytest.mark.slow
def test_frequencies_elastic_longitudinal():
    from tether_jax.tow.spatial import spatial_frequencies

    e = spatial_frequencies(CASE1, TetherLine(EA=1e5), "elastic")
    k = 1e5 / 30.0
    mu = 200.0 * 3500.0 / 3700.0  # tug against debris + fuel
    assert e["modes"][-1] == "longitudinal" and np.isclose(e["omega_squared"][-1], k / mu, rtol=1e-3)


# -- command line ---------------------------------------------------------------------------

SIM_KEYS = {"t", "theta", "alpha", "phi", "beta", "tension", "tug_debris_distance", "jacobi",
            "slack", "slack_time", "max_tension", "min_tug_debris_distance", "collision",
            "success"}


def _cli(capsys, *argv):
    from tether_jax.cli import main

    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_simulate_spatial_planar_json(capsys, rigid_paper):
    import json

    rc, out, _ = _cli(capsys, "tow", "simulate", "--model", "spatial", "--l1", "30", "--F", "2",
                      "--theta0", "0.1", "--alpha0", "0.3", "--n-out", str(N_OUT), "--json")
    assert rc == 0
    d = json.loads(out)
    assert SIM_KEYS <= set(d) and d["success"] and not d["slack"] and d["slack_time"] is None
    ref = tj.tow.simulate(CASE1, A0[:3], t_end=3000.0, n_out=N_OUT, model="paper")
    assert np.max(np.abs(np.array([d["theta"], d["alpha"], d["phi"]]).T - ref.q)) < 1e-9
    assert np.all(np.array(d["beta"]) == 0.0)
    assert d["max_tension"] >= max(d["tension"]) and not d["collision"]


def test_cli_simulate_elastic_slack_json(capsys, slack_run):
    import json

    rc, out, err = _cli(capsys, "tow", "simulate", "--model", "spatial", "--tether", "elastic",
                        "--EA", "1e4", "--l1", "30", "--F", "2", "--theta0", "0.1",
                        "--alpha0", "0.3", "--beta0", "0.05", "--stretch0", "-0.5",
                        "--t-end", "100", "--n-out", str(N_OUT), "--rtol", "1e-12",
                        "--atol", "1e-13", "--json")
    assert rc == 0 and "slack" in err
    d = json.loads(out)
    assert d["slack"] and d["slack_time"] == 0.0 and len(d["snaps"]) >= 2
    assert np.isclose(d["max_tension"], float(slack_run.max_tension), rtol=1e-12)


def test_cli_frequencies_spatial(capsys):
    import json

    rc, out, _ = _cli(capsys, "tow", "frequencies", "--model", "spatial", "--l1", "30", "--F",
                      "2", "--json")
    assert rc == 0
    d = json.loads(out)
    assert len(d["omega_squared"]) == len(d["modes"]) == 7
    assert d["modes"].count("in-plane") == 3


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--EA", "0"], "EA"),
        (["--beads", "0", "--tether", "beads"], "beads"),
        (["--tether-mass", "-1"], "tether_mass"),
        (["--tether", "beads", "--tether-mass", "0"], "tether_mass"),
        (["--tether-damping", "-2"], "tether_damping"),
        (["--collision-radius", "-1"], "collision_radius"),
    ],
)
def test_cli_bad_input_exits_2(capsys, argv, needle):
    rc, _, err = _cli(capsys, "tow", "simulate", "--model", "spatial", *argv)
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_cli_spatial_options_refused_for_planar_models(capsys):
    rc, _, err = _cli(capsys, "tow", "simulate", "--model", "paper", "--beta0", "0.1")
    assert rc == 2 and "--beta0" in err


def test_sweep_summaries_spatial(rigid_paper):
    """The ``tow`` sweep model's summaries with ``variant = "spatial"``, one member
    unbatched (the compiled program of ``rigid_paper``): equal to a direct run."""
    from tether_jax.studies import parse_config

    cfg = parse_config({
        "sweep": {"model": "tow"},
        "model": {"variant": "spatial", "tether": "rigid", "t_end": 300.0, "n_out": N_OUT,
                  "rtol": 1e-11, "atol": 1e-12},
        "grid": {"beta0": [0.1], "F": [2.0], "l1": [30.0]},
    })
    p = cfg.parameters() | {"beta0": 0.1, "F": 2.0, "l1": 30.0}
    out = cfg.model.summarise(p, cfg.options)
    one = simulate_spatial(CASE1, [0.1, 0.3, 0.0, 0.1, 0.0], t_end=300.0, n_out=N_OUT)
    assert bool(out["success"]) and not bool(out["slack"]) and not bool(out["collision"])
    assert float(out["max_abs_beta"]) == float(np.max(np.abs(one.angles[:, 3])))
    assert float(out["max_tension"]) == float(one.max_tension)
    assert float(out["min_tug_debris_distance"]) == float(one.min_distance)
    assert float(out["min_tension"]) == float(np.min(one.tension))


@pytest.mark.slow
def test_sweep_variant_spatial(rigid_paper):
    """``variant = "spatial"`` in a sweep (vmapped, ``member_batch=0`` instead of the
    model's one-by-one default: the vmap test of the spatial model): members equal single
    runs, the new fields are present."""
    from tether_jax.studies import parse_config, run_config

    cfg = parse_config({
        "sweep": {"model": "tow", "chunk_size": 2},
        "model": {"variant": "spatial", "tether": "rigid", "t_end": 300.0, "n_out": N_OUT,
                  "rtol": 1e-11, "atol": 1e-12, "critical_length": True},
        "grid": {"beta0": [0.0, 0.1], "F": [2.0], "l1": [30.0]},
    })
    ds = run_config(cfg, progress=False, member_batch=0).dataset
    assert bool(ds["success"].all()) and "max_tension" in ds and "collision" in ds
    lstar = float(tj.tow.critical_length(CASE1, "paper"))
    assert np.allclose(ds["l1_critical"].values, lstar, rtol=1e-12)
    assert not bool(ds["beyond_critical"].values.any())  # l1 = 30 m < l1*
    one = simulate_spatial(CASE1, [0.1, 0.3, 0.0, 0.1, 0.0], t_end=300.0, n_out=N_OUT)
    beta = ds["max_abs_beta"].values.ravel()
    assert beta[0] == 0.0 and np.isclose(beta[1], float(np.max(np.abs(one.angles[:, 3]))),
                                         rtol=1e-9)
    assert np.isclose(float(ds["max_tension"].values.ravel()[1]), float(one.max_tension),
                      rtol=1e-9)
    # the located closest approach is a cubic Hermite between step ends: a vmapped member
    # and the single run agree to its accuracy (measured 5e-9 relative)
    assert np.isclose(float(ds["min_tug_debris_distance"].values.ravel()[1]),
                      float(one.min_distance), rtol=1e-7)


# -- the tow design objective on the spatial model --------------------------------------------


def test_design_problem_spatial_options(capsys):
    from tether_jax.design import TowDesignProblem

    prob = TowDesignProblem(model="spatial")
    assert prob.line is not None and float(prob.line.EA) == 1e5
    with pytest.raises(ValueError, match="`line`"):
        TowDesignProblem(model="paper", line=TetherLine())
    with pytest.raises(ValueError, match="`model`"):
        TowDesignProblem(model="orbit")
    for argv, needle in ((["tow", "--model", "chain"], "spatial only"),
                         (["deploy", "--model", "spatial"], "optimise tow")):
        rc, _, err = _cli(capsys, "optimise", *argv)
        assert rc == 2 and needle in err


@pytest.mark.slow
def test_design_objective_spatial_equals_direct_simulation_and_gradient():
    """``TowDesignProblem(model="spatial")``: the objective is the time-mean of
    theta^2 + alpha^2 + phi^2 of a direct elastic spatial run with the ramped thrust, and
    its gradient (jacrev through the located slack/taut segments) matches central
    differences (measured: objective 3e-8, tension constraint 1e-4 relative; compile of
    the jacrev program ~400 s on 2 busy cores)."""
    from tether_jax.design import (ThrustRamp, TowDesignProblem, check_design_gradient,
                                   evaluate_design, oscillation_measure)

    line = TetherLine(EA=1e4)
    prob = TowDesignProblem(model="spatial", line=line, horizon=30.0, n_out=N_OUT,
                            rtol=1e-11, atol=1e-12)
    x = jnp.array([30.0, 2.0, 50.0, 0.5])
    ev = evaluate_design(prob, x)
    r = simulate_spatial(TowParams(l1=30.0), [0.1, 0.3, 0.0, 0.0, 0.0], line=line,
                         tether="elastic", thrust_profile=ThrustRamp(2.0, 50.0, 0.5),
                         t_end=30.0, n_out=N_OUT, rtol=1e-11, atol=1e-12)
    assert bool(ev.success)
    assert np.isclose(float(ev.objective), float(oscillation_measure(r.ts, r.angles[:, :3])),
                      rtol=1e-12)
    c = check_design_gradient(prob, x, rel_step=1e-5)
    assert c["rel_error"][0] < 1e-6 and c["rel_error"][1] < 1e-3, c["rel_error"]


@pytest.mark.parametrize("m", [12, 13])
def test_kkt_solve_pivots_like_lapack(m):
    """The in-JAX elimination (spatial._model._kkt_solve): a system whose leading block is zero
    (pivoting needed, as the KKT matrix's constraint block), against LAPACK, with its
    gradient and under vmap."""
    from tether_jax.tow.spatial._model import _kkt_solve

    rng = np.random.default_rng(m)
    K = rng.normal(size=(m, m))
    K[:4, :4] = 0.0
    b = rng.normal(size=m)
    x = np.concatenate(_kkt_solve(jnp.asarray(K), jnp.asarray(b), 9))
    ref = np.linalg.solve(K, b)
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    loss = lambda K_, solve: jnp.sum(solve(K_) ** 2)
    g = jax.grad(loss)(jnp.asarray(K), lambda K_: jnp.concatenate(_kkt_solve(K_, b, 9)))
    g_ref = jax.grad(loss)(jnp.asarray(K), lambda K_: jnp.linalg.solve(K_, b))
    np.testing.assert_allclose(g, g_ref, rtol=0, atol=1e-12 * np.abs(g_ref).max())
    Ks = jnp.stack([jnp.asarray(K), jnp.asarray(K[::-1])])
    xs = jax.vmap(lambda K_: jnp.concatenate(_kkt_solve(K_, b, 9)))(Ks)
    ref1 = np.linalg.solve(K[::-1], b)
    np.testing.assert_allclose(xs[1], ref1, rtol=0, atol=1e-13 * np.abs(ref1).max())
