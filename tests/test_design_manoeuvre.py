"""The burn manoeuvre: classical shapers, the free-profile design, the CLI contract."""

import contextlib
import io
import json
import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from tether_jax.cli import main as cli_main
from tether_jax.design import burn as mn
from tether_jax.design import burn as sh
from tether_jax.design import Evaluation
from tether_jax.tow import ThrustProfile


def _residual(A, t, w, z, power=0):
    """Residual vibration of impulses (A, t) on a mode (w, z), and its derivative in w."""
    wd = w * math.sqrt(1 - z * z)
    return abs(np.sum(A * t**power * np.exp(z * w * t) * np.exp(1j * wd * t)))


def test_shaper_impulses_cancel_their_modes():
    w, z = 0.73, 0.03
    for fn in (sh.zv, sh.zvd):
        A, t = fn(w, z)
        assert math.isclose(A.sum(), 1.0) and _residual(A, t, w, z) < 1e-12
    A, t = sh.zvd(w, z)
    assert _residual(A, t, w, z, power=1) < 1e-9  # ZVD: derivative zero too
    A, t = sh.posicast(w)
    assert _residual(A, t, w, 0.0) < 1e-12
    both = sh.convolve(sh.zvd(w, z), sh.zvd(0.02, 0.0))
    assert _residual(*both, w, z) < 1e-9 and _residual(*both, 0.02, 0.0) < 1e-12
    assert math.isclose(both[0].sum(), 1.0)
    with pytest.raises(ValueError, match="zeta"):
        sh.zv(1.0, 1.0)


def test_shaped_profile_keeps_impulse_and_bound():
    A, t = sh.zvd(0.73, 0.03)
    p = sh.shaped_profile(A, t, 2.0, 30.0, ramp=0.5)
    assert math.isclose(float(p.impulse(1e4)), 60.0, rel_tol=1e-12)
    assert float(jnp.max(p.F)) <= 2.0 + 1e-12 and float(p.F[-1]) == 0.0
    assert float(p(2.0)) == pytest.approx(2.0 * A[0])


def test_free_profile_delivers_delta_v():
    sc = mn.BurnScenario(delta_v=0.03, F_max=2.0)
    x = jnp.array([0.3, 0.8, 0.6, 1.0, 2.0, 0.5])
    p = mn.free_profile(sc, x, 3)
    assert math.isclose(float(p.impulse(1e5)), float(sc.impulse), rel_tol=1e-12)
    assert float(jnp.max(p.F)) <= 2.0 and float(p.F[-1]) == 0.0
    assert mn.pad_profile(p).num_knots == mn.MAX_KNOTS
    assert float(mn.pad_profile(p)(p.t[-1] + 0.5)) == 0.0


def test_burn_objective_ignores_trend_sees_ringing_and_closing():
    t = np.linspace(0.0, 100.0, 101)
    z = np.zeros_like(t)
    win = dict(burn_end=30.0, coast_gap=10.0, coast_horizon=50.0)  # W = [40, 90] s
    kw = dict(win, stretch_scale=0.01, speed_scale=0.5)
    flat = 100.0 + 1e-4 * (t - 40.0) ** 2  # at rest at the window's start, then a slow drift
    assert float(mn.burn_objective(t, flat, z, z, z, z, **kw)) < 1e-12
    ring = flat + 0.01 * np.sin(0.7 * t)
    assert float(mn.burn_objective(t, ring, z, z, z, z, **kw)) == pytest.approx(0.5, rel=0.05)
    closing = 100.0 - 0.02 * t + 1e-4 * t**2  # dD/dt = -0.02 + 2e-4 t: -0.012 m/s at 40 s
    v = float(mn.closing_speed(t, closing, **win))
    assert v == pytest.approx(0.012, rel=1e-9)
    J = float(mn.burn_objective(t, closing, z, z, z, z, **kw))
    assert J == pytest.approx(0.5 * (0.012 / 0.5) ** 2, rel=1e-9)
    opening = 100.0 + 0.012 * t
    assert float(mn.burn_objective(t, opening, z, z, z, z, **kw)) == pytest.approx(J, rel=1e-9)
    # the window follows the burn end: the same closing 20 s later is measured 20 s later
    late = dict(kw, burn_end=50.0)
    assert float(mn.closing_speed(t, closing, **dict(win, burn_end=50.0))) == pytest.approx(
        0.02 - 2e-4 * 60.0, rel=1e-9)
    # outside the window nothing counts; the weights are the trapezoid rule on saves and
    # continuous in the burn end
    spoilt = ring + np.where((t < 40.0) | (t > 90.0), 5.0 * np.sin(3.0 * t), 0.0)
    assert float(mn.burn_objective(t, spoilt, z, z, z, z, **kw)) == pytest.approx(
        float(mn.burn_objective(t, ring, z, z, z, z, **kw)), rel=1e-12)
    w = np.asarray(mn.window_weights(t, 30.0, coast_gap=10.0, coast_horizon=50.0))
    assert w[40] == w[90] == 0.5 and np.all(w[41:90] == 1.0) and w.sum() == 50.0
    J = [float(mn.burn_objective(t, ring, z, z, z, z, **dict(late, burn_end=b)))
         for b in (29.999, 30.0, 30.001)]
    assert abs(J[2] - J[0]) < 1e-3 * J[1]


def test_burn_end_and_threshold():
    p = ThrustProfile([0.0, 5.0, 9.0, 12.0, 20.0], [2.0, 0.0, 3.0, 0.0, 0.0])
    assert float(mn.burn_end(p)) == 12.0 and float(mn.burn_end(mn.pad_profile(p))) == 12.0
    sc = mn.BurnScenario(min_tension=0.5, max_burn_time=50.0, coast_gap=10.0,
                         coast_horizon=40.0)
    M, m1 = float(sc.params.total_mass), float(sc.params.m1)
    assert float(sc.thrust_threshold) == pytest.approx(0.5 * M / (M - m1), rel=1e-12)
    assert float(sc.thrust_threshold) == pytest.approx(0.5286, abs=1e-4)  # Table 1 bodies
    assert float(sc.t_end) == 101.0 and sc.n_out == 102  # the latest window and one save
    box = mn.free_box(3, float(sc.thrust_threshold / sc.F_max))
    assert float(np.asarray(box.lower)[0]) * float(sc.F_max) == pytest.approx(
        float(sc.thrust_threshold))
    with pytest.raises(ValueError, match="min_tension"):
        mn.BurnScenario(F_max=1.0, min_tension=0.99)
    with pytest.raises(ValueError, match="max_burn_time"):
        mn.BurnDesignProblem(sc, 3, max_burn_time=60.0)
    with pytest.raises(ValueError, match="`adjoint` must be 'reverse' or 'forward'"):
        mn.BurnDesignProblem(sc, 3, adjoint="replay")
    # the optimiser's Jacobian differentiates the forward-mode twin (jacfwd)
    p = mn.BurnDesignProblem(sc, 3)
    assert (p.adjoint, p.forward_mode().adjoint) == ("reverse", "forward")


def test_speed_scale_is_the_tug_spring_frequency():
    sc = mn.BurnScenario(F_max=10.0)
    p, EA = sc.params, float(sc.line.EA)
    M, m1 = float(p.total_mass), float(p.m1)
    omega = math.sqrt(EA / float(p.l1) / (m1 * (M - m1) / M))
    assert float(sc.speed_scale) == pytest.approx(float(sc.stretch_scale) * omega, rel=1e-12)


def test_start_candidates_inside_box_and_exact_delta_v():
    sc = mn.BurnScenario(delta_v=0.05, F_max=10.0)
    box = mn.free_box(3, float(sc.thrust_threshold / sc.F_max))
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    c = mn.start_candidates(sc, 3, period=8.64, max_burn_time=100.0)
    assert set(c) == {"trapezoid", "period_ramps", "slow_ramp_down", "full_thrust",
                      "half_level_ramps", "quarter_level_ramps", "filling_ramps",
                      "phase_ramps_2", "phase_ramps_4"}  # n = 1: a hold 29x its ramps
    for x in c.values():
        assert np.all(x > lo) and np.all(x < hi)
        p = mn.free_profile(sc, jnp.asarray(x), 3)
        assert math.isclose(float(p.impulse(1e5)), float(sc.impulse), rel_tol=1e-12)
    for name, burn in (("period_ramps", None), ("filling_ramps", 97.0)):
        p = mn.free_profile(sc, jnp.asarray(c[name]), 3)
        assert float(p.t[1]) == pytest.approx(8.64, rel=1e-9)  # ramp up over one period
        assert float(p.t[3] - p.t[2]) == pytest.approx(8.64, rel=1e-9)
        if burn is not None:  # the burn fills 0.97 of the cap
            assert float(p.t[3]) == pytest.approx(burn, rel=1e-9)
    thr = float(sc.thrust_threshold)
    c = mn.start_candidates(sc, 4, period=8.64)
    for n in (1, 2, 4):  # the threshold crossed 0.75 period before the end of the ramp down
        p = mn.free_profile(sc, jnp.asarray(c[f"phase_ramps_{n}"]), 4)
        assert math.isclose(float(p.impulse(1e5)), float(sc.impulse), rel_tol=1e-12)
        assert float(p.F[3]) == pytest.approx(n * thr / 0.75, rel=1e-9)
        assert float(p.t[4] - p.t[3]) == pytest.approx(n * 8.64, rel=1e-9)
        assert float(p.t[4]) - float(jnp.interp(thr, p.F[3:][::-1], p.t[3:][::-1])) == (
            pytest.approx(0.75 * 8.64, rel=1e-9))


def test_cap_phase_ramps_fill_the_cap_and_cross_the_threshold_in_phase():
    sc = mn.BurnScenario(delta_v=0.05, F_max=10.0)
    P, thr = 8.64, float(sc.thrust_threshold)
    box = mn.free_box(4, thr / float(sc.F_max))
    for cap, n in ((74.4, 6), (148.8, 2)):  # n = 7 at 74.4 s: segment ratio 40 > 25
        x = mn.cap_phase_ramps(sc, 4, P, cap)
        assert np.all(x > np.asarray(box.lower)) and np.all(x < np.asarray(box.upper))
        p = mn.free_profile(sc, jnp.asarray(x), 4)
        assert math.isclose(float(p.impulse(1e5)), float(sc.impulse), rel_tol=1e-12)
        assert float(mn.burn_end(p)) == pytest.approx(0.97 * cap, rel=1e-9)
        assert float(p.t[1]) == pytest.approx(P, rel=1e-9)  # ramp up over one period
        assert float(p.t[4] - p.t[3]) == pytest.approx(n * P, rel=1e-9)  # n periods down
        before = (float(p.t[4]) - float(jnp.interp(thr, p.F[3:][::-1], p.t[3:][::-1]))) / P
        assert 0.5 <= before % 1.0 <= 1.0 and abs(before % 1.0 - 0.75) < 0.05
    # too short for a whole-period ramp down crossing in phase; no hold with two knots
    assert mn.cap_phase_ramps(sc, 4, P, 37.2) is None
    assert mn.cap_phase_ramps(sc, 2, P, 74.4) is None


class _Quadratic(eqx.Module):
    """min (x0 - 2)^2 + 10 (x1 - x0^2)^2 s.t. x0 <= 1.5 (constrained optimum (1.5, 2.25))."""

    def __call__(self, x):
        J = (x[0] - 2.0) ** 2 + 10.0 * (x[1] - x[0] ** 2) ** 2
        return Evaluation(J, jnp.stack([x[0] - 1.5]), jnp.asarray(True))


def test_polish_converges_on_an_analytic_problem():
    """From a zero multiplier: the rounds of the method of multipliers find the active
    constraint's multiplier (2 (2 - 1.5) = 1) and the constrained optimum."""
    from tether_jax.design import Box
    box = Box(("a", "b"), [0.0, 0.0], [3.0, 5.0], (False, False))
    out = mn.polish(_Quadratic(), box, jnp.array([0.8, 1.0]), np.zeros(1), scale=1.0,
                    penalty=20.0, iterations=15, rounds=4)
    assert out["feasible"]
    np.testing.assert_allclose(out["x_best"], [1.5, 2.25], atol=3e-3)
    assert out["objective_best"] == pytest.approx(0.25, abs=2e-3)
    assert out["multipliers"][0] == pytest.approx(1.0, abs=0.05)


def test_star_grid_verdict_on_an_analytic_problem():
    from tether_jax.design import Box
    box = Box(("a", "b"), [0.0, 0.0], [3.0, 5.0], (False, False))
    at = mn.star_grid(_Quadratic(), box, np.array([1.5, 2.25]))
    assert at["confirmed"] and at["members"] == 5 and at["centre_feasible"]
    off = mn.star_grid(_Quadratic(), box, np.array([1.0, 1.5]))  # feasible, not optimal
    assert off["centre_feasible"] and not off["confirmed"]
    assert off["best_neighbour_objective"] < off["centre_objective"]


def test_refine_restarts_from_candidates_and_grid_neighbours():
    """refine_burn: a lower candidate first, then polish restarts from the star grid's
    lower neighbour until the grid confirms, never more than `restarts`, never uphill."""
    from tether_jax.design import Box
    box = Box(("a", "b"), [0.0, 0.0], [3.0, 5.0], (False, False))
    prob = _Quadratic()

    def design(x):
        return {"x": np.asarray(x), "objective": float(prob(jnp.asarray(x)).objective),
                "multipliers": np.zeros(1), "scale": 1.0, "feasible": True}

    d0 = design([0.6, 0.9])
    d = mn.refine_burn(prob, box, d0, restarts=1, polish_iterations=1, polish_rounds=1,
                       candidates={"other": np.array([1.0, 1.0]), "worse": np.array([0.1, 4.0])})
    assert [r["from"] for r in d["restarts"]] == ["other"] and d["restarts"][0]["improved"]
    assert d["objective"] <= float(prob(jnp.array([1.0, 1.0])).objective)
    assert not d["grid"]["confirmed"]  # one restart allowed: stopped before the optimum
    d = mn.refine_burn(prob, box, d0, restarts=6, polish_iterations=1, polish_rounds=1)
    J = [r["objective"] for r in d["restarts"]]
    assert 1 <= len(J) <= 6 and all(b <= a for a, b in zip(J, J[1:], strict=False))
    assert {r["from"] for r in d["restarts"]} == {"grid_neighbour"}
    assert d["objective"] < d0["objective"]
    done = mn.refine_burn(prob, box, design([1.5, 2.25]), restarts=3)
    assert done["grid"]["confirmed"] and done["restarts"] == []


def test_metrics_take_the_located_min_tension():
    """The reported min tension while thrusting is the run's located
    ``min_tension_thrusting`` clipped at 0 (slack while thrusting: 0 N), the constraint's
    input the signed value (negative while slack: a slope toward taut)."""
    import types

    sc = mn.BurnScenario(F_max=10.0, min_tension=0.5)
    prof = ThrustProfile([0.0, 10.0, 20.0], [10.0, 10.0, 0.0])
    ts = jnp.linspace(0.0, float(sc.t_end), 201)
    zeros = jnp.zeros_like(ts)
    for signed, shown in ((-0.7, 0.0), (0.3, 0.3)):
        res = types.SimpleNamespace(ts=ts, angles=jnp.zeros((ts.shape[0], 5)),
                                    tug_debris_distance=100.0 + zeros,
                                    tension=jnp.full_like(ts, 5.0),  # saves that miss the dip
                                    min_tension_thrusting=jnp.asarray(signed),
                                    min_distance=jnp.asarray(100.0), success=jnp.asarray(True))
        m = sc.metrics(prof, res)
        assert float(m["min_tension"]) == pytest.approx(shown)
        assert float(m["signed_min_tension"]) == pytest.approx(signed)


@pytest.fixture(scope="module")
def report():
    """A small burn: F_max = 100 N (swing modes 10x faster, short shapers), 2 knots,
    3 optimiser steps and 2 polish iterations, the gradient check."""
    sc, cl = mn.burn_setup(0.05, F_max=100.0, coast_horizon=20.0, min_tension=0.5,
                           min_distance=20.0)
    rep = mn.burn_report(sc, cl, knots=2, steps=3, polish_iterations=2, check=True, grid=False)
    return sc, rep


@pytest.mark.slow  # compiles the linearisation, the run, its Jacobian: ~7 min on 2 loaded cores
def test_report_structure_and_gradient(report):
    sc, rep = report
    assert [e["name"] for e in rep["shapers"]] == list(sh.SHAPER_NAMES)
    for e in rep["shapers"] + [rep["optimum"]]:
        assert set(e) >= {"name", "thrust_profile", "objective", "min_tension",
                          "min_tug_debris_distance"}
        p = ThrustProfile.from_json(e["thrust_profile"])
        assert math.isclose(float(p.impulse(1e5)), float(sc.impulse), rel_tol=1e-9)
        assert float(jnp.max(p.F)) <= float(sc.F_max) * (1 + 1e-12)
        assert e["burn_time"] == pytest.approx(float(mn.burn_end(p)))
        assert e["burn_time"] <= float(sc.max_burn_time)
        assert e["coast_window"][1] <= float(sc.t_end)
    assert rep["gradient_check"]["max_rel_error"] < 1e-3, rep["gradient_check"]
    step = rep["shapers"][0]
    assert step["objective"] > 10 * min(e["objective"] for e in rep["shapers"][1:])


def _simulate_cli(args):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli_main(["tow", "simulate", *args, "--json"])
    return rc, json.loads(buf.getvalue())


def _thrust_profile_cli() -> bool:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        cli_main(["tow", "simulate", "--help"])
    return "--thrust-profile" in buf.getvalue()


def _check_series(sc, entry, out, dense):
    """The entry's numbers from a `tow simulate --json` series, by their definitions (the
    min tension while thrusting from a dense series: the reported one is located)."""
    p = ThrustProfile.from_json(entry["thrust_profile"])
    t = np.asarray(out["t"])
    M, m1 = float(sc.params.total_mass), float(sc.params.m1)
    on = np.asarray(p(np.asarray(dense["t"]))) >= float(sc.min_tension) * M / (M - m1)  # F_thr
    tmin = float(np.min(np.asarray(dense["tension"])[on]))
    assert entry["min_tension"] <= tmin + 1e-9  # located: never above a sampled value
    # the burn end from the profile's knots: the knot after the last one with F > 0
    tk, Fk = np.asarray(entry["thrust_profile"]["t"]), np.asarray(entry["thrust_profile"]["F"])
    t_b = float(tk[np.flatnonzero(Fk > 0)[-1] + 1])
    J = float(mn.burn_objective(t, np.asarray(out["tug_debris_distance"]),
                                *(np.asarray(out[k]) for k in ("theta", "alpha", "phi", "beta")),
                                burn_end=t_b, coast_gap=float(sc.coast_gap),
                                coast_horizon=float(sc.coast_horizon),
                                stretch_scale=float(sc.stretch_scale),
                                speed_scale=float(sc.speed_scale)))
    assert t_b == pytest.approx(entry["burn_time"], rel=1e-12)
    assert t[-1] >= t_b + float(sc.coast_gap + sc.coast_horizon)
    assert tmin == pytest.approx(entry["min_tension"], rel=1e-2, abs=1e-6)
    assert out["min_tug_debris_distance"] == pytest.approx(entry["min_tug_debris_distance"],
                                                           rel=1e-2)
    assert J == pytest.approx(entry["objective"], rel=1e-2)


@pytest.mark.slow
def test_profiles_reproduce_through_tow_simulate(report, tmp_path):
    """Every reported profile, re-simulated by `tow simulate --model spatial --tether
    elastic --thrust-profile` with the report's simulate_args, gives its numbers."""
    sc, rep = report
    if not _thrust_profile_cli():
        pytest.skip("`tow simulate --thrust-profile` not available in this checkout")
    for e in [rep["shapers"][0], rep["shapers"][3], rep["optimum"]]:
        path = tmp_path / f"{e['name']}.json"
        path.write_text(json.dumps(e["thrust_profile"]))
        rc, out = _simulate_cli([*rep["simulate_args"], "--thrust-profile", str(path)])
        assert rc == 0 and out["success"]
        rc, dense = _simulate_cli([*rep["simulate_args"], "--thrust-profile", str(path),
                                   "--n-out", "4001"])
        assert rc == 0 and dense["success"]
        _check_series(sc, e, out, dense)


def test_cli_errors(capsys):
    burn = ["optimise", "burn", "--delta-v", "0.1"]
    tow_burn = ["optimise", "tow", "--manoeuvre", "burn", "--delta-v", "0.1"]
    for argv, msg in ((["optimise", "tow", "--manoeuvre", "burn"],
                       "the following arguments are required: --delta-v"),
                      (["optimise", "burn"], "the following arguments are required: --delta-v"),
                      # options of another target: argparse's error naming the option
                      (["optimise", "deploy", "--manoeuvre", "burn", "--delta-v", "0.1"],
                       "unrecognized arguments: --manoeuvre burn --delta-v 0.1 (--manoeuvre "
                       "is an option of `optimise tow`"),
                      (["optimise", "tow", "--delta-v", "0.1"],
                       "unrecognized arguments: --delta-v 0.1 (--delta-v is an option of "
                       "`optimise burn` (= `optimise tow --manoeuvre burn`))"),
                      ([*tow_burn, "--x0", "x.json"],
                       "unrecognized arguments: --x0 x.json (--x0 is an option of "
                       "`optimise deploy`)"),
                      ([*burn, "--x0", "x.json"], "unrecognized arguments: --x0 x.json"),
                      ([*tow_burn, "--model", "spatial"], "unrecognized arguments: --model"),
                      ([*tow_burn, "--knots", "1"], "--knots"),
                      ([*burn, "--knots", "31"], "--knots must be in [2, 30]"),
                      ([*tow_burn, "--grid-restarts", "11"], "--grid-restarts"),
                      ([*burn, "--robust", "1"], "--robust must be 0"),
                      ([*tow_burn, "--min-tension", "9.6"], "thrusting threshold"),
                      ([*burn, "--min-tension", "9.6"], "thrusting threshold")):
        try:
            code = cli_main(argv)
        except SystemExit as e:  # argparse's own errors
            code = e.code
        assert code == 2, argv
        err = capsys.readouterr().err
        assert msg in err and len(err.strip().splitlines()) == 1, err
