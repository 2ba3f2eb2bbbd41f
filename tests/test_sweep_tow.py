"""The ``tow`` sweep model: summaries consistent with the geometry and the critical length."""

import numpy as np
import pytest

from tether_jax.studies import SweepConfigError, get_model, parse_config, run_config

# Independent reference for the Table 1 tow at F = 0.3 N, r = 6 871 000 m (SymPy
# derivation, see the project's validation data): l1* = 401.5022086 m.
L1_CRITICAL_F0P3 = 401.50220863165856


@pytest.fixture(scope="module")
def tow_grid():
    cfg = parse_config(
        {
            "sweep": {"model": "tow", "chunk_size": 4},
            "model": {"t_end": 600.0, "n_out": 31, "critical_length": True},
            "grid": {"F": [0.3, 2.0], "l1": [30.0, 600.0]},
        }
    )
    return run_config(cfg, progress=False).dataset


def test_tow_summaries(tow_grid):
    ds = tow_grid
    assert bool(ds["success"].all())
    p = get_model("tow").parameters
    # save times include t = 0: the peaks are at least the initial angles (0.1, 0.3, 0)
    assert np.all(ds["max_abs_theta"] >= 0.1) and np.all(ds["max_abs_alpha"] >= 0.3)
    # |tug - debris| = |x1 e(theta + alpha) + l1 e(alpha)| decreases with |theta|, so its
    # minimum over the save times sits at the peak |theta|
    l1, x1, th = ds["l1"].values, p["x1"], ds["max_abs_theta"].values
    expected = np.sqrt(l1**2 + x1**2 + 2 * l1 * x1 * np.cos(th))
    np.testing.assert_allclose(ds["min_tug_debris_distance"].values, expected, rtol=1e-12)
    # thrust-held tether: tension near F m2 / M > 0, never slack
    assert not ds["slack"].any() and np.all(ds["min_tension"] > 0)
    assert np.array_equal(ds["slack"].values, ds["min_tension"].values <= 0)


def test_tow_critical_length(tow_grid):
    ds = tow_grid
    lstar = ds["l1_critical"].values
    np.testing.assert_allclose(lstar[ds["F"].values == 0.3], L1_CRITICAL_F0P3, rtol=1e-8)
    assert np.all(lstar[ds["F"].values == 2.0] > lstar[ds["F"].values == 0.3][0])  # grows with F
    assert ds["beyond_critical"].values.tolist() == (ds["l1"].values > lstar).tolist()
    assert ds["beyond_critical"].values.tolist() == [False, True, False, False]


def test_tow_config_validation():
    with pytest.raises(SweepConfigError, match=r"model\.variant must be one of"):
        parse_config(
            {"sweep": {"model": "tow"}, "model": {"variant": "hill"}, "grid": {"F": [1.0]}}
        )
    with pytest.raises(SweepConfigError, match=r"grid\.l2: unknown parameter of model 'tow'"):
        parse_config({"sweep": {"model": "tow"}, "grid": {"l2": [1.0]}})
    cfg = parse_config({"sweep": {"model": "tow"}, "grid": {"m3": [-5.0, 10.0]}})
    with pytest.raises(ValueError, match="`m3`"):
        run_config(cfg, progress=False)


PROFILE = {"t": [0.0, 100.0], "F": [2.0, 0.5]}


def test_tow_sweep_thrust_profile():
    """Each member flies ``thrust_scale * profile(t / thrust_time_scale)``: its summaries
    are those of a direct ``simulate`` with that profile (and differ between members)."""
    import jax.numpy as jnp

    from tether_jax.tow import TowParams, simulate
    from tether_jax.tow import ThrustProfile

    cfg = parse_config({
        "sweep": {"model": "tow"},
        "model": {"t_end": 200.0, "n_out": 21, "thrust_profile": PROFILE},
        "grid": {"thrust_scale": [0.5, 1.0], "thrust_time_scale": [1.0, 3.0]},
    })
    ds = run_config(cfg, progress=False).dataset
    assert bool(ds["success"].all())
    for i in range(ds.sizes["member"]):
        s, ts = float(ds["thrust_scale"][i]), float(ds["thrust_time_scale"][i])
        prof = ThrustProfile(jnp.asarray(PROFILE["t"]) * ts, jnp.asarray(PROFILE["F"]) * s)
        ref = simulate(TowParams(), jnp.array([0.1, 0.3, 0.0]), t_end=200.0, n_out=21,
                       rtol=1e-9, atol=1e-10, thrust_profile=prof)  # the sweep's defaults
        # same tolerances; the sweep's tuple-of-scalars layout rounds differently (1.8e-10
        # measured), the profile's scaling would show at order one
        np.testing.assert_allclose(float(ds["min_tension"][i]), float(ref.min_tension),
                                   rtol=1e-8)
        np.testing.assert_allclose(float(ds["max_abs_theta"][i]),
                                   float(np.max(np.abs(ref.q[:, 0]))), rtol=1e-8)
    assert len(np.unique(np.round(ds["min_tension"].values, 9))) == 4


def test_tow_sweep_thrust_profile_validation():
    base = {"sweep": {"model": "tow"}, "grid": {"l1": [30.0]}}
    with pytest.raises(SweepConfigError, match=r"model\.thrust_profile: `t` must be strictly"):
        parse_config({**base, "model": {"thrust_profile": {"t": [0.0, 0.0], "F": [1.0, 1.0]}}})
    with pytest.raises(SweepConfigError, match=r"model\.thrust_profile must be a table"):
        parse_config({**base, "model": {"thrust_profile": [1.0]}})
    with pytest.raises(SweepConfigError, match=r"grid\.F: has no effect here"):
        parse_config({"sweep": {"model": "tow"}, "model": {"thrust_profile": PROFILE},
                      "grid": {"F": [1.0, 2.0]}})
    with pytest.raises(SweepConfigError, match=r"fixed\.thrust_scale: has no effect"):
        parse_config({**base, "fixed": {"thrust_scale": 2.0}})
    with pytest.raises(SweepConfigError, match="nonlinear variant"):
        parse_config({**base, "model": {"variant": "linear", "thrust_profile": PROFILE}})
    with pytest.raises(SweepConfigError, match="critical_length"):
        parse_config({**base, "model": {"critical_length": True, "thrust_profile": PROFILE}})
    cfg = parse_config({"sweep": {"model": "tow"}, "model": {"thrust_profile": PROFILE},
                        "grid": {"thrust_scale": [-1.0, 1.0]}})
    with pytest.raises(ValueError, match="`thrust_scale`"):
        run_config(cfg, progress=False)
