"""Benchmark: deployed chain (Sec. 4), N = 40, J2 + exponential drag, one orbit.

Measured at equal final-position error (``--target-error``, default 1 cm, plus the looser
``--loose-errors``), each solver over a ladder of tolerances; every run's error is taken
against a rtol 1e-13 JAX solution of the same initial state and the wall time at a given
error is read off by log-log interpolation along the ladder. Same process, in order:

- JAX (diffrax, ``--solver``) single orbit, compile time, steps;
- JAX batch: ``--batch`` members, each with one common velocity change for all points
  (it keeps every segment's stretching rate zero, so the velocity constraints hold),
  sharded over all local devices (``shard_map`` over a 1-D mesh, as
  :func:`tether_jax.studies.run_sweep` does; on CPU one XLA host device per core, set here
  through ``XLA_FLAGS`` unless given), each device mapping its members ``MAP_BATCH`` at
  a time (``jax.lax.map``; 0: all at once, i.e. ``vmap``) with the solvers of
  ``--batch-configs`` (``dopri8_unrolled`` is the vmap-friendly Dopri8); at the loosest
  ladder tolerance whose single-orbit error is within the target; the first 8 members'
  errors are measured against their own tight solutions;
- heyoka.py (when installed): the same equations as expressions (J2 in ECI, which equals
  the ECEF form for an axisymmetric field; the same algebraic Bowring geodetic height and
  co-rotating exponential drag; the tensions by an unrolled Thomas algorithm), one orbit
  over its own tolerance ladder, and its batch mode (SIMD width batches over a thread
  ensemble, one thread per core) on the same members;
- SciPy ``solve_ivp`` DOP853 with a NumPy vector field of the same model (unless
  ``--no-scipy``).

``--json`` prints one JSON object.
"""

import argparse
import json
import math
import os
import time

if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "")
        + f" --xla_force_host_platform_device_count={os.cpu_count() or 1}"
    )

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax.sharding import Mesh, PartitionSpec  # noqa: E402

import tether_jax  # noqa: F401, E402
from tether_jax.environment import (  # noqa: E402
    EARTH_ROTATION_RATE,
    WGS84_A,
    WGS84_F,
    ExponentialAtmosphere,
    J2Gravity,
)
from tether_jax.tether import (  # noqa: E402
    ChainState,
    OrbitParams,
    default_environment,
    paper_deployed,
)
from tether_jax.tether import simulate_chain  # noqa: E402

T_ORBIT = 5410.0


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


def heyoka_chain(model):
    """The deployed chain (no law, first = 1) as a heyoka system ``[(var, rhs)]``, state
    order ``x0 y0 z0 x1 ... vz_{N-1}`` (the flattened ``ChainState``); point for point the
    equations of :meth:`BeadChain.vector_field` (see the module docstring)."""
    import heyoka as hy

    s = model.system
    n = s.num_points
    cfg = model.initial_config()
    m = [float(x) for x in np.asarray(model.masses(cfg))]
    cb = [float(x) for x in np.asarray(model.ballistic(0.0, None, cfg))]
    g = model.environment.gravity
    mu, R, j2 = float(g.mu), float(g.radius), float(g.j2)
    atm = model.environment.atmosphere
    rho0, h0, H = float(atm.rho0), float(atm.h0), float(atm.scale_height)
    om = float(model.environment.earth_rotation_rate)
    a_e, f = WGS84_A, WGS84_F
    b_e, e2 = a_e * (1 - f), f * (2 - f)
    ep2 = e2 / (1 - e2)
    X = hy.make_vars(*[f"{q}{i}" for i in range(n) for q in "xyz"])
    W = hy.make_vars(*[f"v{q}{i}" for i in range(n) for q in "xyz"])
    P = [X[3 * i : 3 * i + 3] for i in range(n)]
    V = [W[3 * i : 3 * i + 3] for i in range(n)]
    sqrt, exp = hy.sqrt, hy.exp
    dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    acc = []
    for i in range(n):
        x, y, z = P[i]
        r2 = x * x + y * y + z * z
        rn = sqrt(r2)
        z2 = z * z / r2
        k = 1.5 * j2 * mu * R**2 / (r2 * r2 * rn)
        grav = [-mu * q / (r2 * rn) + k * q * (5.0 * z2 - w) for q, w in zip(P[i], (1.0, 1.0, 3.0))]
        # geodetic height: Bowring + two refinements, (sin, cos) as normalised pairs
        p = sqrt(x * x + y * y)
        u, w = z, (1.0 - f) * p
        for _ in range(3):
            hb = sqrt(u * u + w * w)
            sb, cbt = u / hb, w / hb
            # cubes as products: heyoka's pow recursion divides by the base (0 on the equator)
            nu, nw = z + ep2 * b_e * (sb * sb * sb), p - e2 * a_e * (cbt * cbt * cbt)
            hl = sqrt(nu * nu + nw * nw)
            sl, cl = nu / hl, nw / hl
            u, w = (1.0 - f) * sl, cl
        h = p * cl + z * sl - a_e * sqrt(1.0 - e2 * sl * sl)
        rho = rho0 * exp(-(h - h0) / H)
        vr = [V[i][0] + om * y, V[i][1] - om * x, V[i][2]]
        dk = cb[i] * rho * sqrt(dot(vr, vr))
        acc.append([gq - dk * vq for gq, vq in zip(grav, vr)])
    ns = n - 1
    e, rhs = [], []
    for j in range(1, n):
        dr = [P[j][q] - P[j - 1][q] for q in range(3)]
        dv = [V[j][q] - V[j - 1][q] for q in range(3)]
        da = [acc[j][q] - acc[j - 1][q] for q in range(3)]
        L = sqrt(dot(dr, dr))
        ej = [d / L for d in dr]
        e.append(ej)
        rhs.append(dot(ej, da) + dot(dv, dv) / L)
    diag = [1.0 / m[j] + 1.0 / m[j - 1] for j in range(1, n)]
    cosn = [dot(e[s_], e[s_ + 1]) for s_ in range(ns - 1)]
    lower = [None] + [-cosn[s_ - 1] / m[s_] for s_ in range(1, ns)]  # segment s_+1's tail is slot s_
    upper = [-cosn[s_] / m[s_ + 1] for s_ in range(ns - 1)] + [None]
    cp, dp = [], []
    for s_ in range(ns):
        if s_ == 0:
            den = diag[0]
            dp.append(rhs[0] / den)
        else:
            den = diag[s_] - lower[s_] * cp[s_ - 1]
            dp.append((rhs[s_] - lower[s_] * dp[s_ - 1]) / den)
        cp.append(upper[s_] / den if s_ < ns - 1 else None)
    T = [None] * ns
    T[-1] = dp[-1]
    for s_ in range(ns - 2, -1, -1):
        T[s_] = dp[s_] - cp[s_] * T[s_ + 1]
    sysl = []
    for i in range(n):
        for q in range(3):
            fq = 0.0
            if i >= 1:
                fq = fq - T[i - 1] * e[i - 1][q]
            if i < n - 1:
                fq = fq + T[i] * e[i][q]
            sysl.append((W[3 * i + q], acc[i][q] + fq / m[i]))
    sysx = [(X[k], W[k]) for k in range(3 * n)]
    return sysx + sysl



def _at_error(pairs, target):
    """Wall time at ``target`` error by log-log interpolation along (error, wall) pairs."""
    pairs = sorted((e, w) for e, w in pairs if e > 0)
    le = np.log([e for e, _ in pairs])
    lw = np.log([w for _, w in pairs])
    lt = math.log(target)
    if not le[0] <= lt <= le[-1]:
        return None  # outside the ladder: no extrapolation
    return float(np.exp(np.interp(lt, le, lw)))



def _tol_for(ladder, target):
    """Loosest ladder tolerance whose measured error is within ``target`` (None: none)."""
    ok = [x["tol"] for x in ladder if x["final_position_error_m"] <= target]
    return max(ok) if ok else None


def _members(y0, batch, seed=0):
    """``batch`` copies of ``y0``, each with one common velocity change [m/s] (~1 mm/s)."""
    dv = np.random.default_rng(seed).normal(size=(batch, 1, 3)) * 1e-3
    vel = np.asarray(y0.velocity)[None] + dv
    pos = np.broadcast_to(np.asarray(y0.position)[None], vel.shape)
    return ChainState(jnp.asarray(pos), jnp.asarray(vel))


def _sharded_batch(model, ts, tol, solver, map_batch, devices):
    """Final positions of a batch of members, sharded over ``devices`` (a 1-D mesh, each
    device solving its slice with ``lax.map`` ``map_batch`` members at a time)."""

    def one(y):
        r = simulate_chain(model, y, ts, rtol=tol, atol=tol, solver=solver, throw=False)
        return r.states.position[-1], r.num_steps, r.success

    def local(ys):
        n_local = ys.position.shape[0]
        bs = n_local if map_batch in (0, None) else min(map_batch, n_local)
        return jax.lax.map(one, ys, batch_size=bs)

    mesh = Mesh(np.asarray(devices, dtype=object), ("batch",))
    spec = PartitionSpec("batch")
    fn = jax.shard_map(local, mesh=mesh, in_specs=spec, out_specs=spec, check_vma=False)
    return jax.jit(fn)


def _heyoka(model, y0, ys, ref_final, target, loose, tols, threads, compact):
    import heyoka as hy

    out = {"heyoka_version": hy.__version__, "heyoka_compact_mode": compact}
    n = model.num_points
    t = time.perf_counter()
    sys_ = heyoka_chain(model)
    st0 = np.concatenate([np.asarray(y0.position).ravel(), np.asarray(y0.velocity).ravel()])
    ladder = []
    compile_s = []
    for tol in tols:
        t = time.perf_counter()
        ta = hy.taylor_adaptive(sys_, st0, tol=tol, compact_mode=compact)
        compile_s.append(time.perf_counter() - t)
        walls = []
        for _ in range(2):
            ta.time = 0.0
            ta.state[:] = st0
            t = time.perf_counter()
            res = ta.propagate_until(T_ORBIT)
            walls.append(time.perf_counter() - t)
        pf = ta.state[: 3 * n].reshape(n, 3)
        ladder.append(
            {
                "tol": tol,
                "wall_s": min(walls),
                "num_steps": int(res[3]),
                "order": int(ta.order),
                "final_position_error_m": float(np.max(np.linalg.norm(pf - ref_final, axis=-1))),
            }
        )
    out["heyoka_compile_s"] = compile_s
    out["heyoka_ladder"] = ladder
    pairs = [(x["final_position_error_m"], x["wall_s"]) for x in ladder]
    out["heyoka_wall_s_at_target_error"] = _at_error(pairs, target)
    out["heyoka_wall_s_at_loose_errors"] = {str(e): _at_error(pairs, e) for e in loose}
    tol = _tol_for(ladder, target)
    out["heyoka_batch_tol"] = tol
    if tol is None:
        return out
    simd = hy.recommended_simd_size()
    states = np.concatenate(
        [np.asarray(ys.position).reshape(len(ys.position), -1),
         np.asarray(ys.velocity).reshape(len(ys.velocity), -1)],
        axis=1,
    )  # (members, 6n)
    nb = states.shape[0]
    n_iter = -(-nb // simd)
    pad = np.concatenate([states, np.repeat(states[-1:], n_iter * simd - nb, axis=0)])
    t = time.perf_counter()
    tab = hy.taylor_adaptive_batch(sys_, pad[:simd].T.copy(), tol=tol, compact_mode=compact)
    out["heyoka_batch_compile_s"] = time.perf_counter() - t

    def gen(ta_copy, i):
        ta_copy.set_time(0.0)
        ta_copy.state[:] = pad[i * simd : (i + 1) * simd].T
        return ta_copy

    t = time.perf_counter()
    res = hy.ensemble_propagate_until_batch(
        tab, T_ORBIT, n_iter, gen, algorithm="thread", max_workers=threads
    )
    wall = time.perf_counter() - t
    finals = np.concatenate([r[0].state[: 3 * n].T for r in res])[:nb]
    out.update(
        heyoka_batch_simd=simd,
        heyoka_batch_threads=threads,
        heyoka_batch_wall_s=wall,
        heyoka_batch_orbits_per_s=nb / wall,
        heyoka_batch_final_positions=finals.reshape(nb, n, 3),
    )
    return out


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
    ap.add_argument("--loose-errors", default="0.1,1.0", help="looser errors [m] also reported")
    ap.add_argument("--solver", default="dopri8", help="a name in tether_jax.solve.SOLVERS")
    ap.add_argument("--jax-tols", default="1e-7,1e-8,5e-9,2e-9,1e-9,5e-10,2e-10,1e-10,1e-11")
    ap.add_argument(
        "--batch-configs",
        default=None,
        help="comma list of SOLVER:MAP_BATCH for the batch, the first one reported as "
        "batch_orbits_per_s; MAP_BATCH: members each device solves at once (lax.map "
        "batch_size), 0: all of its members at once (vmap). Default on CPU "
        "'dopri8:1,dopri8_unrolled:0' (one member at a time per core; then vmap per core), "
        "on an accelerator 'dopri8_unrolled:0'",
    )
    ap.add_argument("--scipy-tols", default="1e-8,1e-9,1e-10,1e-11,1e-12")
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--no-heyoka", action="store_true")
    ap.add_argument("--heyoka-tols", default="1e-9,1e-10,1e-11,3e-12,1e-12")
    ap.add_argument(
        "--heyoka-full",
        action="store_true",
        help="heyoka without compact mode (for N = 40 its LLVM compilation did not finish "
        "in 20 min on 2 cores; the default is compact mode)",
    )
    args = ap.parse_args(argv)
    loose = [float(x) for x in args.loose_errors.split(",") if x]
    devices = jax.devices()
    if args.batch_configs is None:
        cpu = devices[0].platform == "cpu"
        # on CPU, with XLA's loops in one kernel (tether_jax._config), one member at a time
        # per core beat the vmapped unrolled solver: 100 against 96 orbits/s, compile and
        # first run 3.7 against 5.8 s (docs/performance.md)
        args.batch_configs = "dopri8:1,dopri8_unrolled:0" if cpu else "dopri8_unrolled:0"
    out = {
        "n": args.n,
        "t_end_s": T_ORBIT,
        "solver": args.solver,
        "device": str(devices[0]),
        "n_devices": len(devices),
        "target_error_m": args.target_error,
    }
    model, y0 = _case(args.n)
    ts = jnp.array([0.0, T_ORBIT])
    # tolerances as traced arrays: one compilation serves the whole ladder
    run = eqx.filter_jit(
        lambda m, y, tol: simulate_chain(m, y, ts, rtol=tol, atol=tol, solver=args.solver)
    )
    tol9 = jnp.asarray(1e-9)
    res, first, warm = _timed(run, model, y0, tol9)
    out.update({"compile_plus_first_s": first, "warm_s_at_tol_1e-9": warm, "num_steps": int(res.num_steps)})
    tight_run = eqx.filter_jit(
        lambda y: simulate_chain(model, y, ts, rtol=1e-13, atol=1e-12, max_steps=400_000)
    )
    ref_final = np.asarray(tight_run(y0).states.position[-1])

    def err(pos, ref=ref_final):
        return float(np.max(np.linalg.norm(np.asarray(pos) - ref, axis=-1)))

    ladder = []
    for tol in [float(x) for x in args.jax_tols.split(",") if x]:
        r, _, w = _timed(run, model, y0, jnp.asarray(tol), repeat=3)
        ladder.append(
            {
                "tol": tol,
                "wall_s": w,
                "num_steps": int(r.num_steps),
                "final_position_error_m": err(r.states.position[-1]),
            }
        )
    out["jax_ladder"] = ladder
    pairs = [(x["final_position_error_m"], x["wall_s"]) for x in ladder]
    out["jax_wall_s_at_target_error"] = _at_error(pairs, args.target_error)
    out["jax_wall_s_at_loose_errors"] = {str(e): _at_error(pairs, e) for e in loose}
    # batch: members within the target error, sharded over all devices
    tol_b = _tol_for(ladder, args.target_error) or min(x["tol"] for x in ladder)
    ys = _members(y0, args.batch)
    nd = len(devices)
    padded = -(-args.batch // nd) * nd
    ys_p = jax.tree.map(
        lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], padded - args.batch, axis=0)]), ys
    )
    k = min(8, args.batch)
    refs = [np.asarray(tight_run(jax.tree.map(lambda x: x[i], ys)).states.position[-1])
            for i in range(k)]
    configs = []
    for item in args.batch_configs.split(","):
        solver_b, mb = item.split(":")
        brun = _sharded_batch(model, ts, tol_b, solver_b, int(mb), devices)
        t = time.perf_counter()
        bpos, bsteps, bok = jax.block_until_ready(brun(ys_p))
        bfirst = time.perf_counter() - t
        bwarm = math.inf
        for _ in range(2):
            t = time.perf_counter()
            jax.block_until_ready(brun(ys_p))
            bwarm = min(bwarm, time.perf_counter() - t)
        bpos = np.asarray(bpos)[: args.batch]
        configs.append(
            {
                "solver": solver_b,
                "map_batch": int(mb),
                "compile_plus_first_s": bfirst,
                "warm_s": bwarm,
                "orbits_per_s": args.batch / bwarm,
                "s_per_member": bwarm / args.batch,
                "steps_min_max": [int(np.min(bsteps)), int(np.max(bsteps))],
                "all_success": bool(np.all(bok)),
                "final_error_first8": [err(bpos[i], refs[i]) for i in range(k)],
            }
        )
    c0 = configs[0]
    out.update(
        batch=args.batch,
        batch_tol=tol_b,
        batch_solver=c0["solver"],
        batch_map_batch=c0["map_batch"],
        batch_compile_plus_first_s=c0["compile_plus_first_s"],
        batch_warm_s=c0["warm_s"],
        batch_orbits_per_s=c0["orbits_per_s"],
        batch_s_per_member=c0["s_per_member"],
        batch_final_error_first8=c0["final_error_first8"],
        batch_all_success=c0["all_success"],
        batch_configs=configs,
    )
    # O(N) scaling (one compilation per N)
    scaling = {}
    for n in [int(x) for x in args.scaling.split(",") if x]:
        mdl, yy = _case(n)
        r, f1, w1 = _timed(run, mdl, yy, tol9, repeat=1)
        nsteps = int(r.num_steps)
        scaling[n] = {
            "compile_plus_first_s": f1,
            "warm_s": w1,
            "num_steps": nsteps,
            "s_per_step": w1 / nsteps,
        }
    out["scaling_at_tol_1e-9"] = scaling
    if not args.no_heyoka:
        try:
            import heyoka  # noqa: F401

            have_heyoka = True
        except ImportError:
            have_heyoka = False
            out["heyoka"] = "not installed"
        if have_heyoka:
            h = _heyoka(
                model, y0, ys, ref_final, args.target_error, loose,
                [float(x) for x in args.heyoka_tols.split(",") if x],
                os.cpu_count() or 1, not args.heyoka_full,
            )
            hfin = h.pop("heyoka_batch_final_positions", None)
            if hfin is not None:
                h["heyoka_batch_final_error_first8"] = [err(hfin[i], refs[i]) for i in range(k)]
            out.update(h)
            if out["jax_wall_s_at_target_error"] and h.get("heyoka_wall_s_at_target_error"):
                out["single_ratio_jax_over_heyoka"] = (
                    out["jax_wall_s_at_target_error"] / h["heyoka_wall_s_at_target_error"]
                )
            if h.get("heyoka_batch_orbits_per_s"):
                out["batch_ratio_jax_over_heyoka"] = (
                    out["batch_orbits_per_s"] / h["heyoka_batch_orbits_per_s"]
                )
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
        for key, v in out.items():
            print(f"{key}: {v}")
    return out


if __name__ == "__main__":
    main()
