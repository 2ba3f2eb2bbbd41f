"""Benchmark: deployed chain (Sec. 4), J2 + exponential drag, rtol = atol = 1e-9.

Reports compile time, warm wall time per orbit, steps and RHS evaluations (Dopri8: 12 per
step + 1), a vmapped batch of perturbed trajectories, O(N) scaling, and a scipy
``solve_ivp`` DOP853 baseline with a pure NumPy vector field of the same model
(point-for-point the same equations: J2, WGS-84 geodetic height by the same Bowring
iteration, co-rotating exponential drag, banded tension solve; no JAX call inside).

Fair comparison: both solvers run over a ladder of tolerances; each run's final-position
error is measured against a much tighter JAX solution (rtol 1e-13), and the wall time at
equal error (``--target-error``, default 1 cm) is read off by log-log interpolation along
each ladder. ``--json`` prints one JSON object.
"""

import argparse
import json
import math
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import tether_jax  # noqa: F401
from tether_jax.environment import (
    EARTH_ROTATION_RATE,
    WGS84_A,
    WGS84_F,
    ExponentialAtmosphere,
    J2Gravity,
)
from tether_jax.tether import ChainState, OrbitParams, default_environment, paper_deployed
from tether_jax.tether._deploy import simulate_chain


def _case(n):
    orbit = OrbitParams()
    env = default_environment(
        orbit, gravity=J2Gravity(), atmosphere=ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3)
    )
    return paper_deployed(n, environment=env)


def _timed(f, *a, repeat=3):
    t = time.perf_counter()
    out = jax.block_until_ready(f(*a))
    first = time.perf_counter() - t
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = jax.block_until_ready(f(*a))
        best = min(best, time.perf_counter() - t)
    return out, first, best


def _np_geodetic_height(P):
    """Height above WGS-84 [m], NumPy; rotation-invariant about z, so ECI positions do."""
    a, f = WGS84_A, WGS84_F
    b, e2 = a * (1.0 - f), f * (2.0 - f)
    ep2 = e2 / (1.0 - e2)
    p = np.hypot(P[:, 0], P[:, 1])
    z = P[:, 2]
    beta = np.arctan2(z, (1.0 - f) * p)
    for _ in range(3):  # Bowring step + two refinements, as the JAX version
        sb, cb = np.sin(beta), np.cos(beta)
        lat = np.arctan2(z + ep2 * b * sb**3, p - e2 * a * cb**3)
        beta = np.arctan2((1.0 - f) * np.sin(lat), np.cos(lat))
    sl, cl = np.sin(lat), np.cos(lat)
    return p * cl + z * sl - a * np.sqrt(1.0 - e2 * sl * sl)


def _numpy_rhs(model):
    s = model.system
    n = s.num_points
    m = np.asarray(model.masses(model.initial_config()))
    c = np.concatenate(
        [[float(s.c_satellite)], np.full(n - 2, float(s.c_bead)), [float(s.c_capsule)]]
    )
    g = model.environment.gravity
    mu, R, j2 = float(g.mu), float(g.radius), float(g.j2)
    atm = model.environment.atmosphere
    rho0, h0, H = float(atm.rho0), float(atm.h0), float(atm.scale_height)
    from scipy.linalg import solve_banded

    omega = np.array([0.0, 0.0, EARTH_ROTATION_RATE])

    def rhs(t, y):
        P = y[: 3 * n].reshape(n, 3)
        V = y[3 * n :].reshape(n, 3)
        r2 = np.sum(P * P, 1, keepdims=True)
        rn = np.sqrt(r2)
        z2 = P[:, 2:3] ** 2 / r2
        k = 1.5 * j2 * mu * R**2 / (r2 * r2 * rn)  # J2 is axisymmetric: ECI = ECEF form
        acc = -mu * P / (r2 * rn) + k * P * (5 * z2 - np.array([1.0, 1.0, 3.0]))
        h = _np_geodetic_height(P)
        rho = rho0 * np.exp(-(h - h0) / H)
        vrel = V - np.cross(omega, P)
        acc = acc - (c * rho * np.linalg.norm(vrel, axis=1))[:, None] * vrel
        dr, dv, da = P[1:] - P[:-1], V[1:] - V[:-1], acc[1:] - acc[:-1]
        L = np.linalg.norm(dr, axis=1)
        e = dr / L[:, None]
        b = np.sum(e * da, 1) + np.sum(dv * dv, 1) / L
        cosv = np.sum(e[1:] * e[:-1], 1)
        ab = np.zeros((3, n - 1))
        ab[1] = 1 / m[1:] + 1 / m[:-1]
        ab[0, 1:] = -cosv / m[1:-1]
        ab[2, :-1] = -cosv / m[1:-1]
        T = solve_banded((1, 1), ab, b)
        f = T[:, None] * e
        F = np.zeros((n, 3))
        F[1:] -= f
        F[:-1] += f
        return np.concatenate([V.ravel(), (acc + F / m[:, None]).ravel()])

    return rhs


def _at_error(pairs, target):
    """Wall time at ``target`` error by log-log interpolation along (error, wall) pairs."""
    pairs = sorted((e, w) for e, w in pairs if e > 0)
    le = np.log([e for e, _ in pairs])
    lw = np.log([w for _, w in pairs])
    lt = math.log(target)
    if not le[0] <= lt <= le[-1]:
        return None  # outside the ladder: no extrapolation
    return float(np.exp(np.interp(lt, le, lw)))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--scaling", default="10,40,160,640")
    ap.add_argument(
        "--target-error",
        type=float,
        default=1e-2,
        help="final position error [m] at which the solvers are compared",
    )
    ap.add_argument("--jax-tols", default="1e-8,1e-9,1e-10,1e-11")
    ap.add_argument("--scipy-tols", default="1e-8,1e-9,1e-10,1e-11,1e-12")
    ap.add_argument("--no-scipy", action="store_true")
    args = ap.parse_args(argv)
    T_ORBIT = 5410.0
    out = {
        "n": args.n,
        "t_end_s": T_ORBIT,
        "rtol": 1e-9,
        "atol": 1e-9,
        "device": str(jax.devices()[0]),
        "target_error_m": args.target_error,
    }
    model, y0 = _case(args.n)
    ts = jnp.array([0.0, T_ORBIT])
    # tolerances as traced arrays: one compilation serves the whole ladder
    run = eqx.filter_jit(lambda m, y, tol: simulate_chain(m, y, ts, rtol=tol, atol=tol))
    tol9 = jnp.asarray(1e-9)
    res, first, warm = _timed(run, model, y0, tol9)
    out.update(
        compile_plus_first_s=first,
        warm_s=warm,
        num_steps=int(res.num_steps),
        rhs_evaluations=int(res.num_steps) * 12 + 1,
    )
    tight = simulate_chain(model, y0, ts, rtol=1e-13, atol=1e-12, max_steps=400_000)
    ref_final = np.asarray(tight.states.position[-1])

    def err(pos):
        return float(np.max(np.linalg.norm(np.asarray(pos) - ref_final, axis=-1)))

    out["jax_final_position_error_m"] = err(res.states.position[-1])
    ladder = []
    for tol in [float(x) for x in args.jax_tols.split(",") if x]:
        r, _, w = _timed(run, model, y0, jnp.asarray(tol), repeat=2)
        ladder.append(
            {
                "tol": tol,
                "wall_s": w,
                "num_steps": int(r.num_steps),
                "final_position_error_m": err(r.states.position[-1]),
            }
        )
    out["jax_ladder"] = ladder
    out["jax_wall_s_at_target_error"] = _at_error(
        [(x["final_position_error_m"], x["wall_s"]) for x in ladder], args.target_error
    )
    # batch of perturbed trajectories
    key = jax.random.PRNGKey(0)
    dv = jax.random.normal(key, (args.batch, 3)) * 1e-3
    y_b = jax.vmap(lambda d: ChainState(y0.position, y0.velocity.at[-1].add(d)))(dv)
    brun = eqx.filter_jit(
        jax.vmap(
            lambda y: simulate_chain(
                model, y, ts, rtol=1e-9, atol=1e-9, throw=False
            ).states.position[-1]
        )
    )
    _, bfirst, bwarm = _timed(brun, y_b, repeat=1)
    out.update(
        batch=args.batch,
        batch_compile_plus_first_s=bfirst,
        batch_warm_s=bwarm,
        batch_orbits_per_s=args.batch / bwarm,
    )
    # O(N) scaling (one compilation per N)
    scaling = {}
    for n in [int(x) for x in args.scaling.split(",") if x]:
        mdl, yy = _case(n)
        r, f1, w1 = _timed(run, mdl, yy, tol9, repeat=1)
        scaling[n] = {
            "compile_plus_first_s": f1,
            "warm_s": w1,
            "num_steps": int(r.num_steps),
            "s_per_rhs": w1 / (int(r.num_steps) * 12 + 1),
        }
    out["scaling"] = scaling
    if not args.no_scipy:
        from scipy.integrate import solve_ivp

        rhs = _numpy_rhs(model)
        y0n = np.concatenate([np.asarray(y0.position).ravel(), np.asarray(y0.velocity).ravel()])
        # the NumPy field equals the JAX one (same state): a check that the baseline is fair
        f_np = rhs(0.0, y0n)[3 * args.n :].reshape(args.n, 3)
        f_jax = np.asarray(model.vector_field(0.0, y0, model.initial_config()).velocity)
        out["numpy_vs_jax_rhs_max_rel_diff"] = float(
            np.max(np.abs(f_np - f_jax)) / np.max(np.abs(f_jax))
        )
        sladder = []
        for tol in [float(x) for x in args.scipy_tols.split(",") if x]:
            t = time.perf_counter()
            sol = solve_ivp(rhs, (0.0, T_ORBIT), y0n, method="DOP853", rtol=tol, atol=tol)
            el = time.perf_counter() - t
            pf = sol.y[: 3 * args.n, -1].reshape(args.n, 3)
            sladder.append(
                {
                    "tol": tol,
                    "wall_s": el,
                    "nfev": int(sol.nfev),
                    "us_per_rhs": 1e6 * el / int(sol.nfev),
                    "final_position_error_m": err(pf),
                }
            )
        out["scipy_dop853_ladder"] = sladder
        out["scipy_wall_s_at_target_error"] = _at_error(
            [(x["final_position_error_m"], x["wall_s"]) for x in sladder], args.target_error
        )
        if out["jax_wall_s_at_target_error"] and out["scipy_wall_s_at_target_error"]:
            out["speedup_at_target_error"] = (
                out["scipy_wall_s_at_target_error"] / out["jax_wall_s_at_target_error"]
            )
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return out


if __name__ == "__main__":
    main()
