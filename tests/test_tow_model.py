"""Physics invariants of the slosh-tow models (fast: small horizons, compile-once)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import shared_json

import tether_jax as tj
from tether_jax.tow import TowParams

CASE1 = TowParams(l1=30.0, F=2.0)
Q0 = jnp.array([0.1, 0.3, 0.0])


@pytest.fixture(scope="module")
def case1_paper():
    return tj.tow.simulate(CASE1, Q0, t_end=3000.0, n_out=11, model="paper")


def test_reference_trajectory_paper(case1_paper):
    ref = shared_json("validation/tow_table1.json")["case1"]
    assert np.allclose(case1_paper.ts, ref["times"])
    assert np.max(np.abs(np.asarray(case1_paper.q) - np.array(ref["paper"]))) < 1e-6
    assert bool(case1_paper.success)


def test_reference_frequencies_and_critical_lengths():
    ref = shared_json("validation/tow_table1.json")
    w = tj.tow.natural_frequencies(CASE1)
    assert np.allclose(w, ref["case1"]["frequencies_rad_s"], rtol=1e-8)
    p = TowParams(F=0.3)
    assert np.isclose(tj.tow.critical_length(p), ref["critical_length_F0p3"], rtol=1e-8)
    assert np.isclose(
        tj.tow.critical_length(p.replace(F=2.0)), ref["critical_length_F2"], rtol=1e-8
    )
    assert np.isclose(
        tj.tow.approximate_critical_length(p), ref["critical_length_eq30_F0p3"], rtol=1e-8
    )


def test_tension_of_straight_tow_is_thrust_share():
    # steady straight tow: the tether accelerates debris + fuel, T = F (m2 + m3) / M
    for name in ("paper", "exact"):
        m = tj.tow.make_model(CASE1, name)
        T = eqx.filter_jit(lambda m, q, qd: m.tension(q, qd))(m, jnp.zeros(3), jnp.zeros(3))
        assert np.isclose(T, 2.0 * 3500.0 / 3700.0, rtol=1e-9)


@pytest.mark.parametrize("name", ["paper", "exact"])
@pytest.mark.parametrize("F", [0.0, 2.0])
def test_jacobi_integral_conserved(name, F):
    m = tj.tow.make_model(CASE1.replace(F=F), name)
    y0 = (Q0, jnp.array([1e-3, -2e-3, 5e-3]))
    ts = jnp.linspace(0.0, 1500.0, 4)
    sol = tj.integrate(m.vector_field, y0, ts, rtol=1e-12, atol=1e-13)
    h = jax.vmap(m.energy)(*sol.ys)
    scale = jnp.max(jnp.abs(h - h[0])) / jnp.abs(h[0])
    assert scale < 1e-10, scale


@pytest.mark.parametrize("name", ["paper", "exact"])
def test_equilibria_are_fixed_points(name):
    p = TowParams(l1=900.0, F=0.3)
    eqs = tj.tow.equilibria(p, name)
    assert len(eqs["equilibria"]) == 3  # 0 and a symmetric pair above l1*
    m = tj.tow.make_model(p, name)
    for e in eqs["equilibria"] + eqs["other_equilibria"]:
        q = jnp.array([e["theta"], e["alpha"], e["phi"]])
        qdd = m.accelerations(q, jnp.zeros(3))
        assert np.max(np.abs(qdd)) < 1e-14
    pair = eqs["equilibria"][2]
    assert pair["stable"] and not eqs["equilibria"][1]["stable"]
    # symmetric pair (exactly in the paper model; to O(l1 / r) in the exact one)
    assert np.isclose(
        pair["alpha"], -eqs["equilibria"][0]["alpha"], atol=1e-12 if name == "paper" else 1e-3
    )
    if name == "paper":
        ref = shared_json("validation/tow_table1.json")["stationary_pair_l1_900_F0p3"]
        assert np.allclose(
            [pair["theta"], pair["alpha"], pair["phi"]],
            [ref["theta"], ref["alpha"], ref["phi"]],
            atol=1e-9,
        )


def test_single_equilibrium_below_critical_length():
    eqs = tj.tow.equilibria(TowParams(l1=100.0, F=0.3))
    assert [(e["alpha"], e["stable"]) for e in eqs["equilibria"]] == [(0.0, True)]


def test_autodiff_linearisation_matches_finite_differences():
    p = TowParams(l1=900.0, F=0.3)
    q0 = jnp.array([e for e in tj.tow.equilibria(p)["equilibria"][2].values()][:3])
    lin = tj.tow.linearise(p, q0)
    m = tj.tow.make_model(p)
    acc = lambda q, qd: m.accelerations(q, qd)
    h = 1e-6
    eye = np.eye(3)
    dq = np.stack(
        [(acc(q0 + h * e, jnp.zeros(3)) - acc(q0 - h * e, jnp.zeros(3))) / (2 * h) for e in eye],
        axis=1,
    )
    dqd = np.stack([(acc(q0, h * e) - acc(q0, -h * e)) / (2 * h) for e in eye], axis=1)
    Ainv = np.linalg.inv(lin.A)
    assert np.allclose(dq, -Ainv @ lin.B, rtol=1e-5, atol=1e-12)
    assert np.allclose(dqd, -Ainv @ lin.G, rtol=1e-5, atol=1e-12)
    assert np.allclose(lin.G, -lin.G.T, atol=1e-9 * np.abs(lin.G).max())  # gyroscopic
    assert np.abs(lin.G).max() > 0  # ... and non-zero off the straight configuration
    assert np.allclose(lin.B, lin.B.T, rtol=1e-9)
    lin0 = tj.tow.linearise(p)
    assert np.abs(lin0.G).max() == 0.0  # zero at theta = alpha = phi = 0


def test_linear_vs_nonlinear_small_and_large_amplitude():
    small = 1e-3 * Q0
    kw = dict(t_end=1000.0, n_out=11)
    nl = tj.tow.simulate(CASE1, small, model="paper", **kw)
    li = tj.tow.simulate(CASE1, small, model="linear", **kw)
    err_small = np.max(np.abs(nl.q - li.q)) / np.max(np.abs(nl.q))
    assert err_small < 1e-3, err_small  # amplitude-squared effects only
    nl = tj.tow.simulate(CASE1, Q0, model="paper", **kw)
    li = tj.tow.simulate(CASE1, Q0, model="linear", **kw)
    err_large = np.max(np.abs(nl.q - li.q)) / np.max(np.abs(nl.q))
    assert 0.05 < err_large < 1.0, err_large  # alpha0 = 0.3 is not a small amplitude


def test_paper_and_exact_agree_to_first_order_in_length_over_radius():
    for l1 in (30.0, 300.0):
        p = TowParams(l1=l1, F=2.0)
        Bp = tj.tow.linearise(p, model="paper").B
        Be = tj.tow.linearise(p, model="exact").B
        rel = np.max(np.abs(Be - Bp)) / np.max(np.abs(Bp))
        # the neglected gravity terms are O(R/r) relative to the tidal ones
        assert 0 < rel < 10 * (l1 + 10) / float(p.orbit_radius), (l1, rel)


def test_printed_matrices_differ_where_documented():
    for l1 in (30.0, 300.0):
        p = TowParams(l1=l1, F=2.0)
        lin = tj.tow.linearise(p)
        Ap, Bp = tj.tow.printed_matrices(p)
        M = float(p.total_mass)
        dA, dB = np.asarray(Ap - M * lin.A), np.asarray(Bp - M * lin.B)
        # a12 = a21 and a22 omit Jz M; b22 omits the gravity-gradient term
        assert np.allclose(
            dA,
            -M * float(p.Jz) * np.array([[0, 1, 0], [1, 1, 0], [0, 0, 0]]),
            atol=1e-6 * np.abs(Ap).max(),
        )
        gg = 3 * float(p.Jy - p.Jx) * M * float(p.orbital_rate) ** 2
        assert np.allclose(dB, gg * np.diag([0, 1, 0]), atol=1e-9 * np.abs(Bp).max())


def test_orbit_model_decays_at_the_gauss_rate():
    p = CASE1
    m = tj.tow.make_model(p, "orbit")
    y0 = m.initial_state(jnp.zeros(3), jnp.zeros(3))
    sol = tj.integrate(m.vector_field, y0, jnp.linspace(0.0, 3000.0, 3), rtol=1e-11, atol=1e-9)
    q, qd = sol.ys
    r, rd, nud = q[:, 0], qd[:, 0], qd[:, 1]
    a = 1.0 / (2.0 / r - (rd**2 + (r * nud) ** 2) / p.mu)
    n = p.orbital_rate
    expected = -2.0 * p.F / (p.total_mass * n) * 3000.0  # da/dt = 2 a_t / n, braking
    assert np.isclose(a[-1] - a[0], expected, rtol=2e-2), (a[-1] - a[0], expected)


def test_orbit_model_without_thrust_follows_exact_model():
    p = CASE1.replace(F=0.0)
    kw = dict(t_end=600.0, n_out=3)
    a = tj.tow.simulate(p, Q0, model="orbit", **kw)
    b = tj.tow.simulate(p, Q0, model="exact", **kw)
    assert np.max(np.abs(a.q - b.q)) < 1e-5
    assert np.max(np.abs(a.radius - p.orbit_radius)) < 1.0


def test_scipy_cross_check():
    from scipy.integrate import solve_ivp

    m = tj.tow.make_model(CASE1, "paper")
    f = jax.jit(lambda y: jnp.concatenate(m.vector_field(0.0, (y[:3], y[3:]))))
    ref = solve_ivp(
        lambda t, y: np.asarray(f(jnp.asarray(y))),
        (0.0, 600.0),
        np.concatenate([Q0, np.zeros(3)]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
    )
    res = tj.tow.simulate(CASE1, Q0, t_end=600.0, n_out=3)
    assert np.max(np.abs(res.q[-1] - ref.y[:3, -1])) < 1e-8


def test_jit_vmap_and_no_recompilation():
    run = eqx.filter_jit(
        eqx.debug.assert_max_traces(
            lambda p: tj.tow.simulate(p, Q0, t_end=300.0, n_out=3, throw=False).q[-1], max_traces=1
        )
    )
    a = run(CASE1)
    b = run(CASE1.replace(l1=35.0, F=1.5, m3=400.0))
    assert not np.allclose(a, b)
    batch = jax.vmap(lambda l1: TowParams(l1=l1, F=2.0))(jnp.array([30.0, 35.0]))
    out = jax.vmap(lambda p: tj.tow.simulate(p, Q0, t_end=300.0, n_out=3, throw=False))(batch)
    assert out.q.shape == (2, 3, 3) and bool(jnp.all(out.success))
    assert np.allclose(out.q[0, -1], a, rtol=1e-9, atol=1e-12)
    assert out.q.dtype == jnp.float64


def test_grad_matches_central_difference():
    def loss(F):
        p = eqx.tree_at(lambda p: p.F, CASE1, F)
        return tj.tow.simulate(p, Q0, t_end=300.0, n_out=3, rtol=1e-10, atol=1e-11).q[-1, 1]

    F0, h = 2.0, 1e-4
    g = jax.grad(loss)(jnp.asarray(F0))
    fd = (loss(jnp.asarray(F0 + h)) - loss(jnp.asarray(F0 - h))) / (2 * h)
    assert np.isclose(g, fd, rtol=1e-5), (g, fd)


def test_critical_length_gradient_and_limits():
    p = TowParams(F=0.3)
    f = lambda F: tj.tow.critical_length(eqx.tree_at(lambda p: p.F, p, F))
    g = jax.grad(f)(jnp.asarray(0.3))
    h = 1e-5
    fd = (f(jnp.asarray(0.3 + h)) - f(jnp.asarray(0.3 - h))) / (2 * h)
    assert np.isclose(g, fd, rtol=1e-6)
    assert float(f(jnp.asarray(0.0))) == 0.0  # no thrust: the straight tow is never stable
    assert np.isinf(f(jnp.asarray(1e5)))  # stable up to the scan limit
    # just below / above l1*, the smallest omega^2 changes sign
    lc = float(f(jnp.asarray(0.3)))
    assert tj.tow.omega_squared(p.replace(l1=0.999 * lc))[0] > 0
    assert tj.tow.omega_squared(p.replace(l1=1.001 * lc))[0] < 0


def test_slack_is_reported():
    # debris pointing away from the tug (theta near pi) and spinning: the attachment
    # point accelerates towards the tug, the tether would have to push (T < 0)
    res = tj.tow.simulate(
        CASE1.replace(F=0.1),
        jnp.array([3.0, 0.0, 0.0]),
        jnp.array([0.05, 0.0, 0.0]),
        t_end=300.0,
        n_out=3,
    )
    assert bool(res.slack) and float(res.min_tension) < 0.0
    assert float(res.min_tension) == float(jnp.min(res.tension))


@pytest.mark.parametrize(
    "field,value", [("m1", -1.0), ("l1", 0.0), ("m3", jnp.nan), ("orbit_radius", 1e6), ("F", -0.1)]
)
def test_bad_parameters_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"`{field}`"):
        TowParams(**{field: value})


def test_float64_preserved():
    lin = tj.tow.linearise(CASE1)
    assert lin.A.dtype == jnp.float64 and lin.B.dtype == jnp.float64


def test_continuation_follows_the_stable_branch_down_to_zero():
    p = TowParams(F=0.3)
    ref = shared_json("validation/tow_table1.json")
    start = tj.tow.equilibria(p.replace(l1=900.0))["equilibria"][2]
    ls = jnp.array([900.0, 700.0, 500.0, 420.0, 380.0, 200.0])
    qs, res = tj.tow.equilibrium_branch(
        p, ls, jnp.array([start["theta"], start["alpha"], start["phi"]])
    )
    assert float(jnp.max(res)) < 1e-8
    alpha = np.asarray(qs[:, 1])
    assert np.all(np.diff(alpha[:4]) < 0)  # the pair closes as l1 falls towards l1*
    assert ref["critical_length_F0p3"] < 420.0 and np.all(np.abs(alpha[4:]) < 1e-8)
