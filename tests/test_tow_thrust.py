"""The piecewise-linear thrust profile (tether_jax.tow.ThrustProfile): values, impulse, the
smooth ramp expressed as one, gradients in knots and times, jit/vmap, bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from tether_jax.design import ThrustRamp
from tether_jax.tow import ThrustProfile

PROFILE = ThrustProfile([20.0, 100.0, 250.0, 400.0], [0.5, 2.0, 2.0, 0.2])


def test_values_linear_between_knots_first_and_last_held():
    p = ThrustProfile([10.0, 110.0, 300.0], [1.0, 3.0, 0.5])
    t = np.array([0.0, 10.0, 60.0, 110.0, 205.0, 300.0, 1e5])
    np.testing.assert_allclose(p(t), np.interp(t, [10.0, 110.0, 300.0], [1.0, 3.0, 0.5]),
                               rtol=0, atol=1e-15)
    assert float(ThrustProfile.constant(2.0)(123.0)) == 2.0
    assert float(ThrustProfile.constant(2.0).impulse(10.0)) == 20.0


@pytest.mark.parametrize("t_end", [0.0, 30.0, 100.0, 180.0, 400.0, 1000.0])
def test_impulse_is_the_integral(t_end):
    p = ThrustProfile([20.0, 100.0, 250.0, 400.0], [0.5, 2.0, 2.0, 0.0])
    ts = np.linspace(0.0, t_end, 200_001)
    ref = np.trapezoid(np.asarray(p(ts)), ts) if t_end > 0 else 0.0
    assert float(p.impulse(t_end)) == pytest.approx(ref, rel=1e-9, abs=1e-9)


def test_smooth_ramp_as_a_profile():
    level, tau, rho = 2.0, 300.0, 0.25
    prof, ramp = ThrustProfile.smooth_ramp(level, tau, rho), ThrustRamp(level, tau, rho)
    np.testing.assert_allclose(prof(prof.t), ramp(prof.t), rtol=1e-14)
    t = np.linspace(0.0, 2.0 * tau, 4001)
    err = np.max(np.abs(np.asarray(prof(t)) - np.asarray(ramp(t))))
    bound = 5.7735 * (1 - rho) * level / (8 * 32**2)  # max|S''| = 10/sqrt(3) = 5.7735
    assert 0.5 * bound < err <= bound
    assert float(prof(1e4)) == level


def test_gradients_in_thrusts_and_times_match_central_differences():
    def f(t, F):
        p = ThrustProfile(t, F)
        return p(180.0) + 0.01 * p.impulse(330.0)

    t0, F0 = PROFILE.t, PROFILE.F
    gt, gF = jax.grad(f, argnums=(0, 1))(t0, F0)
    for g, x, which in ((gt, t0, 0), (gF, F0, 1)):
        for i in range(4):
            e = jnp.zeros(4).at[i].set(1e-4)
            args_p = (t0 + e, F0) if which == 0 else (t0, F0 + e)
            args_m = (t0 - e, F0) if which == 0 else (t0, F0 - e)
            fd = (f(*args_p) - f(*args_m)) / 2e-4
            assert float(g[i]) == pytest.approx(float(fd), rel=1e-7, abs=1e-10), (which, i)
    assert float(jnp.abs(gt[1])) > 0  # the knot time moves the value
    # the smooth ramp is differentiable in its three arguments
    g = jax.grad(lambda a: ThrustProfile.smooth_ramp(a[0], a[1], a[2])(120.0))(
        jnp.array([2.0, 300.0, 0.25]))
    assert np.all(np.isfinite(np.asarray(g))) and np.all(np.asarray(g) != 0)


def test_kinks_are_the_knots_where_the_slope_changes():
    p = ThrustProfile([5.0, 10.0, 20.0, 30.0, 40.0, 50.0], [2.0, 2.5, 3.5, 1.0, 0.0, 0.0])
    # slopes 0 | 0.1, 0.1, -0.25, -0.1, 0 | 0: t = 10 (collinear) and 50 (flat) are smooth
    np.testing.assert_array_equal(p.kinks(), [5.0, np.inf, 20.0, 30.0, 40.0, np.inf])
    np.testing.assert_array_equal(ThrustProfile.constant(2.0).kinks(), [np.inf])
    flat_start = ThrustProfile([0.0, 10.0], [0.0, 1.0])  # F held at 0 before t = 0: a kink
    np.testing.assert_array_equal(flat_start.kinks(), [0.0, 10.0])


def test_jit_and_vmap_over_profiles():
    F = jnp.stack([PROFILE.F, 2.0 * PROFILE.F, 0.5 * PROFILE.F])
    batch = jax.vmap(lambda F: ThrustProfile(PROFILE.t, F))(F)
    vals = jax.jit(jax.vmap(lambda p: p(180.0)))(batch)
    np.testing.assert_allclose(vals, np.array([1.0, 2.0, 0.5]) * float(PROFILE(180.0)))
    np.testing.assert_allclose(jax.jit(lambda p, t: p.impulse(t))(PROFILE, 400.0),
                               PROFILE.impulse(400.0))


@pytest.mark.parametrize(
    ("t", "F", "match"),
    [
        ([0.0, 10.0, 10.0], [1.0, 1.0, 1.0], r"strictly increasing, got t\[2\] = 10.0"),
        ([0.0, 20.0, 10.0], [1.0, 1.0, 1.0], "strictly increasing"),
        ([-1.0, 10.0], [1.0, 1.0], r"t\[0\] must be >= 0"),
        ([0.0, 10.0], [1.0, -0.5], r"F\[1\] must be finite and >= 0"),
        ([0.0, float("nan")], [1.0, 1.0], r"t\[1\] must be finite"),
        ([0.0, 10.0], [1.0, float("inf")], r"F\[1\] must be finite"),
        ([0.0, 10.0], [1.0], "same length"),
        ([], [], "at least one knot"),
        ([[0.0, 1.0]], [[1.0, 1.0]], "1-D"),
    ],
)
def test_bad_profiles_name_what_is_wrong(t, F, match):
    with pytest.raises(ValueError, match=match):
        ThrustProfile(t, F)


@pytest.mark.parametrize(
    ("obj", "match"),
    [
        ([1, 2], "must be a JSON object"),
        ({"t": [0.0]}, "missing key 'F'"),
        ({"t": [0.0], "F": [1.0], "G": 1}, "unknown key 'G'"),
        ({"t": [0.0, "a"], "F": [1.0, 1.0]}, r"t\[1\] must be a number"),
        ({"t": [0.0, 5.0], "F": [1.0, True]}, r"F\[1\] must be a number"),
        ({"t": 3.0, "F": [1.0]}, "'t' must be a non-empty list"),
        ({"t": [0.0, 5.0], "F": [1.0, -2.0]}, r"--thrust-profile: F\[1\] must be finite"),
    ],
)
def test_from_json_names_what_is_wrong(obj, match):
    with pytest.raises(ValueError, match=match):
        ThrustProfile.from_json(obj, name="--thrust-profile")


def test_from_json_round_trip():
    p = ThrustProfile.from_json({"t": [0, 100, 250.5], "F": [0, 2, 1.5]})
    assert ThrustProfile.from_json(p.as_dict()).as_dict() == p.as_dict()
    assert p.as_dict() == {"t": [0.0, 100.0, 250.5], "F": [0.0, 2.0, 1.5]}


# ---- tether-jax tow simulate --thrust-profile ----


def _cli(argv):
    import contextlib
    import io

    from tether_jax.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main(["tow", "simulate", *argv])
    return rc, out.getvalue()


@pytest.mark.parametrize(
    ("profile", "extra", "match"),
    [
        ({"t": [0, 50, 40], "F": [0, 2, 2]}, ["--model", "spatial"],
         r"--thrust-profile: `t` must be strictly increasing, got t\[2\] = 40.0"),
        ({"t": [0, 50], "F": [0, -2]}, ["--model", "spatial"],
         r"--thrust-profile: F\[1\] must be finite and >= 0"),
        ({"t": [0, 50]}, ["--model", "spatial"], "--thrust-profile: missing key 'F'"),
        ({"t": [0, 50], "F": [1, 2]}, ["--model", "spatial", "--F", "2"],
         "replaces the constant thrust"),
        ({"t": [0, 50], "F": [1, 2]}, ["--model", "linear"], "--model linear is linearised"),
    ],
)
def test_cli_bad_profiles_exit_2_naming_what_is_wrong(tmp_path, capsys, profile, extra, match):
    import json
    import re

    path = tmp_path / "profile.json"
    path.write_text(json.dumps(profile))
    rc, _ = _cli(["--thrust-profile", str(path), *extra, "--json"])
    err = capsys.readouterr().err
    assert rc == 2 and re.search(match, err) and len(err.strip().splitlines()) == 1, err


@pytest.mark.slow
def test_cli_constant_profile_equals_constant_thrust(tmp_path):
    import json

    path = tmp_path / "profile.json"
    path.write_text(json.dumps({"t": [0.0], "F": [2.0]}))
    common = ["--model", "spatial", "--tether", "elastic", "--t-end", "50", "--n-out", "3",
              "--json"]
    rc1, a = _cli(["--thrust-profile", str(path), *common])
    rc2, b = _cli(["--F", "2", *common])
    assert rc1 == rc2 == 0
    np.testing.assert_allclose(json.loads(a)["tension"], json.loads(b)["tension"], rtol=1e-12)


@pytest.mark.parametrize("model", ["paper", "exact", "orbit"])
def test_planar_simulate_takes_the_profile_as_f_of_t(model):
    from tether_jax.tow import TowParams, simulate

    p = TowParams(l1=30.0, F=2.0)
    kw = dict(t_end=200.0, n_out=5, model=model, rtol=1e-10, atol=1e-11)
    const = simulate(p, [0.1, 0.3, 0.0], **kw)
    # two knots like the ramp below: one compiled program for both profiles
    same = simulate(p.replace(F=0.7), [0.1, 0.3, 0.0], **kw,
                    thrust_profile=ThrustProfile([0.0, 100.0], [2.0, 2.0]))
    np.testing.assert_allclose(same.q, const.q, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(same.tension, const.tension, rtol=1e-12)
    # a ramp: the tension follows F(t) (the straight-tow share m23/M of the thrust at rest)
    ramp = ThrustProfile([0.0, 100.0], [0.5, 2.0])
    res = simulate(p, [0.0, 0.0, 0.0], **kw, thrust_profile=ramp)
    share = float((p.m2 + p.m3) / (p.m1 + p.m2 + p.m3))
    assert float(res.tension[0]) == pytest.approx(0.5 * share, rel=1e-6)
    with pytest.raises(ValueError, match="thrust_profile"):
        simulate(p, [0.1, 0.3, 0.0], t_end=10.0, model="linear", thrust_profile=ramp)
    if model != "paper":  # the profile enters every model the same way (F of time t)
        return
    # differentiable in the knots
    g = jax.grad(lambda F: simulate(p, [0.1, 0.3, 0.0], **kw,
                                    thrust_profile=ThrustProfile([0.0, 100.0], F)).q[-1, 0])(
        jnp.array([0.5, 2.0]))
    assert np.all(np.isfinite(np.asarray(g))) and np.all(np.asarray(g) != 0)
