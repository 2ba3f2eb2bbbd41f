"""The spatial tow's minimum tension while thrusting: located on the continuous solution
(steps end where the thrust crosses the floor; cubic Hermite between step ends), so that a
dip between saves or a slack interval while thrusting cannot be missed."""

import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax as tj

P = tj.tow.TowParams(l1=30.0, F=2.0)
LINE = tj.tow.TetherLine(EA=1e4)
FLOOR = 0.6  # [N]


def _profile(low):
    """Full thrust 2.4 N from t = 0, a step down to ``low`` at 20 s (excites the tether's
    axial mode: a tension dip), the burn's end at 41 s."""
    return tj.tow.ThrustProfile([0.0, 1e-3, 20.0, 20.2, 40.0, 41.0],
                                jnp.stack([0.6, 2.4, 2.4, low, low, 0.0]))


def _run(profile, n_out, floor=FLOOR):
    return tj.tow.simulate_spatial(P, [0.0, 0.2, 0.0, 0.0, 0.0], line=LINE, tether="elastic",
                                   thrust_profile=profile, thrust_floor=floor, t_end=60.0,
                                   n_out=n_out, rtol=1e-10, atol=1e-10)


@pytest.fixture(scope="module")
def runs():
    """``{low: (coarse, dense)}``: 13 saves (5 s apart) and 3001 (0.02 s apart)."""
    return {low: (_run(_profile(low), 13), _run(_profile(low), 3001)) for low in (2.0, 1.5)}


def _thrusting_saves(res, profile):
    on = np.asarray(profile(res.ts)) >= FLOOR
    return np.asarray(res.ts)[on], np.asarray(res.tension)[on]


def test_a_dip_between_saves_is_located(runs):
    """Taut while thrusting (low = 2 N): the coarse run's located minimum lies below every
    thrusting save and agrees with a 250x denser sampling to 1e-2."""
    coarse, dense = runs[2.0]
    prof = _profile(2.0)
    _, Tc = _thrusting_saves(coarse, prof)
    td, Td = _thrusting_saves(dense, prof)
    m = float(coarse.min_tension_thrusting)
    assert m > 0 and m < Tc.min() - 0.1  # the saves miss the dip by > 0.1 N
    assert m == pytest.approx(Td.min(), rel=1e-2)
    assert float(coarse.min_tension_thrusting_time) == pytest.approx(td[np.argmin(Td)], abs=0.05)
    assert float(dense.min_tension_thrusting) <= Td.min() + 1e-12
    assert float(prof(coarse.min_tension_thrusting_time)) >= FLOOR


def test_slack_while_thrusting_is_located(runs):
    """low = 1.5 N slackens the tether while the tug still thrusts: every coarse thrusting
    save is taut (> 0.5 N) yet the located signed minimum is negative, inside a slack
    segment; the dense saves see the zero tension."""
    coarse, dense = runs[1.5]
    prof = _profile(1.5)
    _, Tc = _thrusting_saves(coarse, prof)
    _, Td = _thrusting_saves(dense, prof)
    assert Tc.min() > 0.5 and Td.min() == 0.0
    m, tm = float(coarse.min_tension_thrusting), float(coarse.min_tension_thrusting_time)
    assert m < 0 and float(prof(tm)) >= FLOOR
    t0, t1 = np.asarray(coarse.segment_start), np.asarray(coarse.segment_end)
    slack = ~np.asarray(coarse.segment_taut) & np.isfinite(t0)
    assert np.any(slack & (t0 <= tm) & (tm <= t1))
    # the same located record whatever the save grid (the saves do not change the steps)
    assert float(dense.min_tension_thrusting) == pytest.approx(m, rel=1e-9)


def test_floor_crossing_ends_a_step(runs):
    """A thrust ramp crossing the floor inside a knot interval: the located minimum at the
    crossing is exact (the dense run's save at the same time agrees to 1e-9) and a floor
    above the peak thrust leaves nothing to locate (NaN)."""
    # six knots, as _profile's: the same compiled programs
    prof = tj.tow.ThrustProfile([0.0, 2.0, 30.0, 31.0, 32.0, 33.0], [0.0, 2.4, 2.4, 0.0, 0.0, 0.0])
    coarse = _run(prof, 13)
    assert float(coarse.min_tension_thrusting_time) == pytest.approx(0.5, abs=1e-9)
    dense = _run(prof, 3001)  # saves 0.02 s apart: one at 0.5 s
    i = int(np.argmin(np.abs(np.asarray(dense.ts) - 0.5)))
    assert float(coarse.min_tension_thrusting) == pytest.approx(float(dense.tension[i]),
                                                                rel=1e-9)
    assert np.isnan(float(_run(prof, 13, floor=3.0).min_tension_thrusting))


def test_thrust_floor_is_checked():
    with pytest.raises(ValueError, match="thrust_floor"):
        _run(_profile(2.0), 13, floor=-1.0)
