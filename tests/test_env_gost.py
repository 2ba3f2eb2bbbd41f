"""GOST R 25645.166-2004 against the standard's check tables; Sun direction; MSIS spread."""

import re
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax.environment as env

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
if not DATA.exists():
    DATA = Path("/work/shared/data")
GOST_DIR = DATA / "gost_r_25645_166_2004"
REF_DIR = DATA / "atmosphere_reference"
F0S = (75, 100, 125, 150, 175, 200, 250)


def _num(s: str) -> float:
    return float(re.sub(r"np\.float64\((.*)\)", r"\1", s.strip()))


def _read(path: Path) -> list[list[str]]:
    if not path.exists():
        pytest.skip(f"shared data absent: {path}")
    return [ln.split(",") for ln in path.read_text().splitlines()
            if ln.strip() and ln[0].isdigit()]


def test_check_tables_4_to_9():
    data = np.array([[_num(x) for x in r] for r in _read(GOST_DIR / "tables4_9_reference.csv")])
    keys = ["rho_night", "K0p", "K1p", "K2p", "K3p", "K4p"]
    worst = {}
    for f0 in F0S:
        sel = data[data[:, 1] == f0]
        fac = env.GOSTAtmosphere(f107=f0, f81=f0).height_factors(sel[:, 0])
        for j, k in enumerate(keys):
            ref, got = sel[:, 2 + j], np.asarray(fac[k])
            if k == "rho_night":  # Table 4 prints 3 significant digits
                err = np.abs(got / ref - 1)
                tol = np.full_like(err, 5e-3)
            else:  # Tables 5-9 print 3 decimals
                err = np.abs(got - ref)
                tol = np.full_like(err, 1e-3)
                if k == "K2p" and f0 == 125:  # Table 7 misprint at 780 km: off by exactly 2
                    tol[sel[:, 0] == 780] = 2.001
                if k == "K2p" and f0 == 200:  # Table 7 drifts from the d-polynomial above 700 km
                    tol[sel[:, 0] > 700] = 0.016
            assert np.all(err <= tol), (k, f0, sel[err > tol, 0], err[err > tol])
            worst[k] = max(worst.get(k, 0.0), float(np.max(err)))
    assert worst["rho_night"] < 5e-3


def test_k4_kp_factor_matches_tables_10_and_11():
    for name, flag in (("table10_K4pp_daily_Kp.csv", False), ("table11_K4pp_3h_kp.csv", True)):
        rows = np.array([[_num(x) for x in r] for r in _read(GOST_DIR / name)])
        for j, f0 in enumerate(F0S):
            atm = env.GOSTAtmosphere(f107=f0, f81=f0, kp=rows[:, 0], kp_3hour=flag)
            from tether_jax.environment._gost import _KP_3H, _KP_DAILY, _horner

            coef = jnp.asarray((_KP_3H if flag else _KP_DAILY)[j])
            np.testing.assert_allclose(_horner(coef, atm.kp), rows[:, 1 + j], atol=1.5e-3)


def test_ap_kp_conversion():
    assert float(env.ap_to_kp(12.0)) == pytest.approx(8 / 3)
    assert float(env.kp_to_ap(8 / 3)) == pytest.approx(12.0)
    assert float(env.ap_to_kp(400.0)) == pytest.approx(9.0)


def test_reference_values_night_and_bulge():
    rows = _read(REF_DIR / "reference_values_F150_Ap12.csv")
    h = np.array([_num(r[0]) for r in rows])
    night = np.array([_num(r[5]) for r in rows])
    bulge = np.array([_num(r[6]) for r in rows])
    atm = env.GOSTAtmosphere(f107=150.0, f81=150.0, kp=env.ap_to_kp(12.0))
    fac = atm.height_factors(h)
    np.testing.assert_allclose(fac["rho_night"], night, rtol=2e-3)  # 4 printed digits
    # phi = 0, K2 = 0: pick the day where A(d) = 0 is not needed; build it from the factors
    k4 = fac["K4p"] * 0.0  # Kp = 8/3: K4'' = 0 (Table 10)
    np.testing.assert_allclose(fac["rho_night"] * (1 + fac["K1p"] + k4), bulge, rtol=2e-3)
    # the full model at the bulge apex with day-of-year factor removed equals the same
    rho = atm.density_from_geometry(h * 1e3, jnp.ones_like(h), _day_with_zero_a())
    np.testing.assert_allclose(rho, bulge, rtol=2e-3)


def _day_with_zero_a() -> float:
    """A day of year where the semi-annual factor A(d) crosses zero (bisection)."""
    from tether_jax.environment._gost import _A, _horner

    lo, hi = 1.0, 60.0
    f = lambda d: float(_horner(jnp.asarray(_A), jnp.asarray(d)))
    assert f(lo) * f(hi) < 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(lo) * f(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def test_half_angle_is_the_correct_one():
    # at phi = 90 deg the bulge factor is K1' * (1/2)^(n/2), not (3/2)^(...) (known slip)
    atm = env.GOSTAtmosphere()
    d = _day_with_zero_a()
    h = jnp.array(400e3)
    rho90 = atm.density_from_geometry(h, 0.0, d)
    fac = atm.height_factors(h / 1e3)
    n = 2.058 + 0.005887 * 400 - 4.012e-6 * 400**2
    k4 = fac["K4p"] * (-0.1315 + 0.061603 * (8 / 3) - 0.0070866 * (8 / 3) ** 2
                       + 0.00092813 * (8 / 3) ** 3)
    want = fac["rho_night"] * (1 + fac["K1p"] * 0.5 ** (n / 2) + k4)
    assert float(rho90) == pytest.approx(float(want), rel=1e-12)


def test_density_is_largest_near_bulge_apex_and_grads_finite():
    t = env.utc_to_j2000_seconds("2000-03-20T12:00:00Z")
    atm = env.GOSTAtmosphere()
    lon = jnp.linspace(-np.pi, np.pi, 73)[:-1]
    r = (env.WGS84_A + 400e3) * jnp.stack([jnp.cos(lon), jnp.sin(lon), jnp.zeros_like(lon)], -1)
    rho = atm.density(r, t)
    cphi = atm.bulge_cosine(r, t)
    assert int(jnp.argmax(rho)) == int(jnp.argmax(cphi))
    sun_lon = float(jnp.arctan2(*env.eci_to_ecef(env.sun_direction_eci(t), t)[1::-1]))
    apex_lon = float(lon[jnp.argmax(rho)])
    assert abs((apex_lon - sun_lon) - 0.5585) < 0.1  # bulge lags the Sun by phi1 (eastward)
    # gradients at many points in range, including the poles and the anti-bulge point
    key = jax.random.key(3)
    d = jax.random.normal(key, (64, 3))
    d = d / jnp.linalg.norm(d, axis=-1, keepdims=True)
    hs = jnp.linspace(130e3, 1450e3, 64)[:, None]
    pts = jnp.concatenate([d * (env.WGS84_A + hs), jnp.array([[0, 0, 6.9e6], [0, 0, -6.9e6]])])
    anti = -env.eci_to_ecef(env.sun_direction_eci(t), t) * 6.9e6
    pts = jnp.concatenate([pts, anti[None]])
    g = jax.jit(jax.vmap(jax.grad(lambda x: jnp.log(atm.density(x, t)))))(pts)
    assert bool(jnp.all(jnp.isfinite(g)))
    gt = jax.grad(lambda s: atm.density(pts[0], s))(t)
    assert bool(jnp.isfinite(gt))


def test_out_of_range_extrapolation_is_continuous():
    atm = env.GOSTAtmosphere()
    for edge in (120e3, 1500e3):
        lo = atm.density_from_geometry(edge - 1.0, 0.3, 100.0)
        hi = atm.density_from_geometry(edge + 1.0, 0.3, 100.0)
        assert float(jnp.abs(lo / hi - 1)) < 1e-3
    assert float(atm.density_from_geometry(100e3, 0.3, 100.0)) > float(
        atm.density_from_geometry(120e3, 0.3, 100.0))


def test_gost_jit_vmap_no_recompile_and_errors():
    f = eqx.filter_jit(eqx.debug.assert_max_traces(lambda m, x, t: m.density(x, t), max_traces=1))
    x = jnp.array([[6.8e6, 0.0, 0.0], [0.0, 6.9e6, 1e5]])
    a = f(env.GOSTAtmosphere(f107=120.0, f81=110.0, kp=3.0), x, jnp.asarray(1e6))
    b = f(env.GOSTAtmosphere(f107=180.0, f81=160.0, kp=1.0), x, jnp.asarray(2e6))
    assert a.shape == b.shape == (2,)
    np.testing.assert_allclose(
        jax.vmap(lambda p: env.GOSTAtmosphere(f107=120.0, f81=110.0, kp=3.0).density(p, 1e6))(x),
        a, rtol=1e-13)
    with pytest.raises(ValueError, match="kp"):
        env.GOSTAtmosphere(kp=10.0)
    with pytest.raises(ValueError, match="f81"):
        env.GOSTAtmosphere(f81=-1.0)


def test_sun_direction():
    # June solstice 2000-06-21 01:48 UTC: declination = obliquity 23.439 deg
    s = env.sun_direction_eci(env.utc_to_j2000_seconds("2000-06-21T01:48:00Z"))
    assert float(jnp.degrees(jnp.arcsin(s[2]))) == pytest.approx(23.439, abs=0.01)
    # March equinox 2000-03-20 07:35 UTC: declination 0
    s = env.sun_direction_eci(env.utc_to_j2000_seconds("2000-03-20T07:35:00Z"))
    assert abs(float(jnp.degrees(jnp.arcsin(s[2])))) < 0.01
    # Vallado (2013) Example 5-1, 2006-04-02 0h UT: MOD (0.9771945, 0.1924424, 0.0834308) AU
    ref = np.array([0.9771945, 0.1924424, 0.0834308])
    got = env.sun_direction_mod(env.utc_to_j2000_seconds("2006-04-02T00:00:00Z"))
    ang = np.degrees(np.arccos(np.dot(ref / np.linalg.norm(ref), got)))
    assert ang < 0.01
    # 12:00 UTC on 2000-03-20: equation of time -7.4 min, so the Sun is 1.85 deg east of
    # Greenwich (it transits at 12:07.4 UTC)
    t = env.utc_to_j2000_seconds("2000-03-20T12:00:00Z")
    s_ecef = env.eci_to_ecef(env.sun_direction_eci(t), t)
    assert float(jnp.degrees(jnp.arctan2(s_ecef[1], s_ecef[0]))) == pytest.approx(1.85, abs=0.1)


def test_optional_pymsis_spread():
    pymsis = pytest.importorskip("pymsis", reason="pymsis not installed (optional)")
    date = np.datetime64("2000-03-20T12:00")
    h = np.array([200.0, 300.0, 400.0, 500.0])
    out = pymsis.calculate(date, 0.0, 0.0, h, f107s=150.0, f107as=150.0, aps=[[12.0] * 7],
                           version=0)
    msis = np.asarray(out)[..., 0].ravel()
    t = env.utc_to_j2000_seconds("2000-03-20T12:00:00Z")
    atm = env.GOSTAtmosphere(f107=150.0, f81=150.0, kp=env.ap_to_kp(12.0))
    r = jnp.stack([env.WGS84_A + h * 1e3, 0 * h, 0 * h], axis=-1)
    ratio = np.asarray(atm.density(r, t)) / msis
    assert np.all((ratio > 0.5) & (ratio < 2.0))


def test_spread_against_shared_nrlmsise00_values():
    """GOST vs the NRLMSISE-00 densities of shared/data (pymsis run offline, F10.7 = 150, Ap = 12).

    Measured: noon (lat 0, lon 0, 2000-03-20 12 UT) within 6 %, the lat/lon/UT mean within
    3.4 % (200-500 km); vs NRLMSIS 2.1 noon within 14 %. Tolerances leave a margin.
    """
    rows = _read(REF_DIR / "reference_values_F150_Ap12.csv")
    h = np.array([_num(r[0]) for r in rows])
    noon = np.array([_num(r[1]) for r in rows])
    mean = np.array([_num(r[3]) for r in rows])
    atm = env.GOSTAtmosphere(f107=150.0, f81=150.0, kp=env.ap_to_kp(12.0))
    t = env.utc_to_j2000_seconds("2000-03-20T12:00:00Z")
    r = jnp.stack([env.WGS84_A + h * 1e3, 0 * h, 0 * h], axis=-1)
    np.testing.assert_allclose(atm.density(r, t), noon, rtol=0.08)
    # the crude mean of the reference: lon 0..330 step 30, lat -60..60 step 30, 8 UT times
    t0 = env.utc_to_j2000_seconds("2000-03-20T00:00:00Z")
    lat, lon, ut = np.meshgrid(np.radians(np.arange(-60, 61, 30)),
                               np.radians(np.arange(0, 360, 30)), np.arange(8) * 3 * 3600.0,
                               indexing="ij")
    e2 = env.WGS84_F * (2 - env.WGS84_F)
    n = env.WGS84_A / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    hh = h[:, None, None, None] * 1e3
    pts = np.stack([(n + hh) * np.cos(lat) * np.cos(lon), (n + hh) * np.cos(lat) * np.sin(lon),
                    (n * (1 - e2) + hh) * np.sin(lat)], axis=-1)
    tt = np.broadcast_to(t0 + ut, pts.shape[:-1])
    rho = np.asarray(jax.jit(lambda x, s: atm.density(x, s))(jnp.asarray(pts), jnp.asarray(tt)))
    w = np.broadcast_to(np.cos(lat), rho.shape)
    gost_mean = np.sum(rho * w, axis=(1, 2, 3)) / np.sum(w, axis=(1, 2, 3))
    np.testing.assert_allclose(gost_mean, mean, rtol=0.06)
