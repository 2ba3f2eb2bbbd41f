"""Benchmark: slosh tow case 1 (l1 = 30 m, F = 2 N) over 3000 s: tether_jax vs heyoka.py and SciPy.

Compared at equal *measured* final-state error (against a Dopri8 solution at rtol 1e-14),
never at equal nominal tolerance: each integrator runs a ladder of tolerances and, for
each target error, the cheapest setting whose final error is <= the target is reported.

    python benchmarks/bench_tow.py [--json] [--batch 1024] [--target 5e-11]
        [--targets 1e-6 1e-8] [--repeats 5] [--cpu-devices N] [--cpu-threads N] [--no-heyoka]
        [--no-scipy]
        [--single-solver dopri8_unrolled] [--no-gradient] [--gradient-reverse]
        [--gradient-only]

tether_jax runs :func:`tether_jax.tow.simulate` (the generated lean equations, one array
state, diffrax Dopri8) for one trajectory, and the same function vmapped over a batch of
dispersed initial attitudes, the batch axis sharded over every JAX device with
``shard_map`` (as the sweeps do; on CPU one XLA host device per core unless
``--cpu-devices``; on a GPU the batch runs there unchanged). heyoka.py (optional, ``pip install ".[bench]"``)
integrates the *same* equations: the generated module evaluated on heyoka expressions;
its batch runs ``taylor_adaptive_batch`` (SIMD width lanes) in an ensemble over threads
(``--heyoka-threads``, default the CPU count). SciPy DOP853 calls the jitted lean field.

Printed (medians of warm runs): at ``--target`` ``single_ms``, ``single_ms_min``,
``batch_trajectories_per_s``, ``final_error``, ``batch_final_error_first8``, ``compile_s``,
``steps``, ``rtol``; the same under ``at[<target>]`` for every target; ``heyoka_*`` and
``scipy_*`` likewise; the ratios ``ratio_single_ms_over_heyoka`` (time, lower is better)
and ``ratio_batch_throughput_over_heyoka`` (higher is better), per target too.

Gradient (unless ``--no-gradient``): the tow design problem's objective and constraint
(:class:`tether_jax.design.TowDesignProblem`, nominal, 3000 s, 301 saves) evaluated
(``gradient_forward_ms``) and with the optimiser's Jacobian
(:func:`tether_jax.design.evaluate_with_jacobian`, forward mode: ``gradient_ms``),
medians of interleaved runs, ``ratio_gradient_over_forward``; the reverse-mode gradient
of the optimiser's scalar loss (the augmented-Lagrangian merit: ``J^T w``, one forward and
one reverse pass, ``jax.vjp``): ``gradient_merit_reverse_ms``,
``ratio_gradient_merit_reverse_over_forward``; the same merit gradient and the Jacobian
(``jax.jacrev``) with the replay adjoint (``TowDesignProblem(adjoint="replay")``,
:class:`tether_jax.solve.ReplayAdjoint`): ``gradient_merit_replay_ms``,
``gradient_jacobian_replay_ms`` and their ratios; ``--gradient-reverse`` adds
``jax.jacrev`` of the objective and constraint (``gradient_reverse_ms``). Compile times:
``gradient_<kind>_first_call_s``. ``--gradient-only``: just these.
"""

import argparse
import json
import math
import os
import statistics
import time
import types

import numpy as np

T_END = 3000.0
Q0 = np.array([0.1, 0.3, 0.0])
LADDER = (1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11,
          3e-12, 1e-12)
HEYOKA_LADDER = (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13)


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)


def _pick(ladder, target):
    """The loosest rung (ladders run loose to tight) whose final error is <= target."""
    return next((x for x in ladder if x["final_error"] <= target), None)


class Jax:
    """tether_jax: single solve and sharded batch through ``tow.simulate``."""

    def __init__(self, params, model, batch_layout="scalars", single_solver="dopri8"):
        import equinox as eqx
        import jax
        import jax.numpy as jnp
        from jax.sharding import Mesh, PartitionSpec

        import tether_jax as tj

        self.jax, self.jnp = jax, jnp

        def final(q0, rtol, batched=False):
            r = tj.tow.simulate(params, q0, t_end=T_END, n_out=2, model=model, rtol=rtol,
                                atol=0.1 * rtol, throw=False, batched=batched,
                                solver="dopri8" if batched else single_solver)
            return jnp.concatenate([r.q[-1], r.qd[-1]]), r.num_steps

        self.single = eqx.filter_jit(final)
        devices = jax.devices()
        self.n_devices = len(devices)
        mesh = Mesh(np.asarray(devices, dtype=object), ("batch",))
        spec = PartitionSpec("batch")
        vm = jax.vmap(lambda q0, rtol: final(q0, rtol, batch_layout == "scalars"),
                      in_axes=(0, None))
        if self.n_devices > 1:
            vm = jax.shard_map(vm, mesh=mesh, in_specs=(spec, PartitionSpec()),
                               out_specs=spec, check_vma=False)
        self.batch = jax.jit(vm)
        self.sharding = jax.sharding.NamedSharding(mesh, spec)

    def place(self, q0s):
        n = q0s.shape[0]
        pad = (-n) % self.n_devices
        q0s = np.concatenate([q0s, np.repeat(q0s[-1:], pad, axis=0)]) if pad else q0s
        return self.jax.device_put(self.jnp.asarray(q0s), self.sharding), n

    def run_single(self, rtol):
        y, s = self.single(self.jnp.asarray(Q0), self.jnp.asarray(rtol))
        return np.asarray(self.jax.block_until_ready(y)), int(s)

    def run_batch(self, placed, rtol):
        q0s, n = placed
        y, s = self.jax.block_until_ready(self.batch(q0s, self.jnp.asarray(rtol)))
        return np.asarray(y)[:n], np.asarray(s)[:n]


def heyoka_system(params, model="paper"):
    """The lean equations of ``model`` as a heyoka system (list of ``(var, rhs)``)."""
    import heyoka as hy

    from tether_jax.tow.planar import _lean
    from tether_jax.tow import PARAM_NAMES

    def fn(h, m):  # numbers (parameter-only subexpressions) stay numbers
        return lambda a: m(a) if isinstance(a, (int, float)) else h(a)

    ns: dict = {}
    exec(open(_lean.__file__).read(), ns)
    ns["jnp"] = types.SimpleNamespace(sin=fn(hy.sin, math.sin), cos=fn(hy.cos, math.cos),
                                      sqrt=fn(hy.sqrt, math.sqrt), exp=fn(hy.exp, math.exp),
                                      log=fn(hy.log, math.log))
    if model != "paper":
        raise ValueError("the heyoka comparison uses the paper model (no expm1/log1p there)")
    pf = types.SimpleNamespace(**{k: float(getattr(params, k)) for k in PARAM_NAMES})
    x = hy.make_vars("q0", "q1", "q2", "v0", "v1", "v2")
    acc = ns["paper_accelerations"](x[:3], x[3:], pf)
    return list(zip(x, [*x[3:], *acc]))


class Heyoka:
    def __init__(self, sys_, threads):
        import heyoka as hy

        self.hy, self.sys, self.threads = hy, sys_, threads
        self.simd = hy.recommended_simd_size()
        self.cache = {}

    def integrator(self, tol, batch):
        key = (tol, batch)
        if key not in self.cache:
            t = time.perf_counter()
            if batch:
                y0 = np.repeat(np.concatenate([Q0, np.zeros(3)])[:, None], self.simd, axis=1)
                ta = self.hy.taylor_adaptive_batch(self.sys, y0, tol=tol)
            else:
                ta = self.hy.taylor_adaptive(self.sys, np.concatenate([Q0, np.zeros(3)]),
                                             tol=tol)
            self.cache[key] = (ta, time.perf_counter() - t)
        return self.cache[key]

    def run_single(self, tol):
        ta, _ = self.integrator(tol, False)
        ta.time = 0.0
        ta.state[:] = np.concatenate([Q0, np.zeros(3)])
        r = ta.propagate_until(T_END)
        return ta.state.copy(), int(r[3])

    def run_batch(self, q0s, tol):
        ta, _ = self.integrator(tol, True)
        n, w = q0s.shape[0], self.simd
        chunks = math.ceil(n / w)
        padded = np.concatenate([q0s, np.repeat(q0s[-1:], chunks * w - n, axis=0)])

        def gen(t, i):
            t.set_time(0.0)
            t.state[:3] = padded[i * w : (i + 1) * w].T
            t.state[3:] = 0.0
            return t

        res = self.hy.ensemble_propagate_until_batch(ta, T_END, chunks, gen,
                                                     max_workers=self.threads)
        return np.concatenate([r[0].state.T for r in res])[:n]


def _gradient(repeats, reverse):
    """Cost of the tow design's Jacobian against its forward evaluation (one process)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from tether_jax.design import _problem, tow

    prob = tow.TowDesignProblem()
    x = jnp.asarray(tow.tow_start_design())

    def rev(p, x):
        def f(x):
            ev = p(x)  # one solve: the value and the aux
            return _problem._as_vector(ev), ev

        return jax.jacrev(f, has_aux=True)(x)

    @eqx.filter_jit
    def merit_vjp(p, x, w):
        def f(x):
            ev = p(x)
            return _problem._as_vector(ev), ev

        _, pull, ev = jax.vjp(f, x, has_aux=True)
        return ev, pull(w)[0]

    # the augmented-Lagrangian merit's gradient is J^T w with w = (1/s, mu max(0, lam/mu +
    # g)) (design._optimise._update): one forward and one reverse pass, whatever w is
    w = jnp.ones(2)
    replay = tow.TowDesignProblem(adjoint="replay")
    fns = {"forward": lambda: _problem.evaluate_design(prob, x),
           "jacobian": lambda: _problem.evaluate_with_jacobian(prob, x),
           "merit_reverse": lambda: merit_vjp(prob, x, w),
           "merit_replay": lambda: merit_vjp(replay, x, w)}
    rj = eqx.filter_jit(rev)
    fns["jacobian_replay"] = lambda: rj(replay, x)  # jacrev: two reverse passes
    if reverse:
        fns["reverse"] = lambda: rj(prob, x)
    out, times = {}, {k: [] for k in fns}
    for k, fn in fns.items():
        t = time.perf_counter()
        jax.block_until_ready(fn())
        out[f"gradient_{k}_first_call_s"] = time.perf_counter() - t
    for _ in range(max(5, repeats)):
        for k, fn in fns.items():
            t = time.perf_counter()
            jax.block_until_ready(fn())
            times[k].append(time.perf_counter() - t)
    med = {k: statistics.median(v) for k, v in times.items()}
    out |= {"gradient_forward_ms": 1e3 * med["forward"], "gradient_ms": 1e3 * med["jacobian"],
            "ratio_gradient_over_forward": med["jacobian"] / med["forward"],
            "ratio_gradient_over_forward_min": min(times["jacobian"]) / min(times["forward"]),
            "gradient_merit_reverse_ms": 1e3 * med["merit_reverse"],
            "ratio_gradient_merit_reverse_over_forward": med["merit_reverse"] / med["forward"],
            "gradient_merit_replay_ms": 1e3 * med["merit_replay"],
            "ratio_gradient_merit_replay_over_forward": med["merit_replay"] / med["forward"],
            "gradient_jacobian_replay_ms": 1e3 * med["jacobian_replay"],
            "ratio_gradient_jacobian_replay_over_forward":
                med["jacobian_replay"] / med["forward"]}
    if reverse:
        out |= {"gradient_reverse_ms": 1e3 * med["reverse"],
                "ratio_gradient_reverse_over_forward": med["reverse"] / med["forward"]}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--target", type=float, default=5e-11)
    ap.add_argument("--targets", type=float, nargs="*", default=[1e-6, 1e-8])
    ap.add_argument("--model", default="paper")
    ap.add_argument("--cpu-devices", type=int, default=os.cpu_count(),
                    help="XLA host devices to shard the batch over (default: one per core)")
    ap.add_argument("--cpu-threads", type=int, default=0,
                    help="threads of JAX's CPU runtime (tether_jax.set_cpu_threads; default: "
                    "XLA's, one per core)")
    ap.add_argument("--batch-layout", choices=("scalars", "array"), default="scalars",
                    help="solver state of the vmapped solve (tow.simulate's batched=)")
    ap.add_argument("--heyoka-threads", type=int, default=os.cpu_count())
    ap.add_argument("--no-heyoka", action="store_true")
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--single-solver", default="dopri8",
                    help="solver of the single trajectory (tether_jax.solve.SOLVERS), e.g. "
                    "dopri8_unrolled: faster, slower to compile")
    ap.add_argument("--no-gradient", action="store_true")
    ap.add_argument("--gradient-reverse", action="store_true")
    ap.add_argument("--gradient-only", action="store_true",
                    help="only the gradient figures (no single, batch or peer runs)")
    a = ap.parse_args(argv)

    import jax

    if a.cpu_devices:
        jax.config.update("jax_num_cpu_devices", a.cpu_devices)
    import tether_jax as tj

    if a.cpu_threads:
        tj.set_cpu_threads(a.cpu_threads)
    from tether_jax.tow import TowParams
    from tether_jax.tow.planar import _lean

    if a.gradient_only:
        out = _gradient(a.repeats, a.gradient_reverse)
        print(json.dumps(out) if a.json else "\n".join(f"{k:40s} {v}" for k, v in out.items()))
        return out
    p = TowParams(l1=30.0, F=2.0)
    J = Jax(p, a.model, a.batch_layout, a.single_solver)
    t = time.perf_counter()
    ref, ref_steps = J.run_single(1e-14)  # first call: compiles (rtol is traced)
    compile_s = time.perf_counter() - t - _median_time(lambda: J.run_single(1e-14), 3)[0]
    q0s = Q0 + 0.02 * np.asarray(jax.random.normal(jax.random.key(0), (a.batch, 3)))
    placed = J.place(q0s)
    refb, _ = J.run_batch(J.place(q0s[:8]), 1e-14)
    targets = sorted({a.target, *a.targets}, reverse=True)
    out: dict = {
        "case": "l1=30 m, F=2 N, theta0=0.1, alpha0=0.3, 3000 s",
        "model": a.model,
        "target": a.target,
        "targets": targets,
        "device": jax.devices()[0].device_kind,
        "n_devices": J.n_devices,
        "batch_layout": a.batch_layout,
        "single_solver": a.single_solver,
        "cpu_count": os.cpu_count(),
        "reference_steps": ref_steps,
        "ops_per_evaluation": _lean.COUNTS[a.model]["accelerations"]["ops"],
        "sin_cos_per_evaluation": _lean.COUNTS[a.model]["accelerations"]["sin_cos"],
        "at": {},
    }

    # --- tether_jax: single trajectory over the ladder (compile once: rtol is traced) --
    ladder = []
    for rtol in LADDER:
        y, steps = J.run_single(rtol)
        wall, wmin = _median_time(lambda r=rtol: J.run_single(r), a.repeats)
        ladder.append(dict(rtol=rtol, wall_s=wall, min_s=wmin, steps=steps,
                           final_error=float(np.max(np.abs(y - ref)))))
    out["jax_ladder"] = ladder
    batch_compile = None
    for target in targets:
        pick = _pick(ladder, target) or ladder[-1]
        rt = pick["rtol"]
        t = time.perf_counter()
        yb, sb = J.run_batch(placed, rt)
        first = time.perf_counter() - t
        wall, _ = _median_time(lambda: J.run_batch(placed, rt), max(2, a.repeats // 2))
        if batch_compile is None:  # the first full-batch call compiled it
            batch_compile = first - wall
        out["at"][f"{target:g}"] = {
            "rtol": rt,
            "single_ms": 1e3 * pick["wall_s"],
            "single_ms_min": 1e3 * pick["min_s"],
            "final_error": pick["final_error"],
            "steps": pick["steps"],
            "evaluations": 13 * pick["steps"] + 1,  # Dopri8: 13 new stages a step (FSAL)
            "compile_s": compile_s,
            "batch": a.batch,
            "batch_wall_s": wall,
            "batch_compile_s": batch_compile,
            "batch_trajectories_per_s": a.batch / wall,
            "batch_steps_max": int(np.max(sb)),
            "batch_final_error_first8": float(np.max(np.abs(yb[:8] - refb))),
        }

    # --- heyoka.py on the same equations --------------------------------------------
    hy_ok = False
    if not a.no_heyoka:
        try:
            import heyoka  # noqa: F401

            hy_ok = a.model == "paper"
        except ImportError:
            out["heyoka"] = None
    if hy_ok:
        H = Heyoka(heyoka_system(p, a.model), a.heyoka_threads)
        href, _ = H.run_single(1e-15)
        out["heyoka_reference_difference"] = float(np.max(np.abs(href - ref)))
        hladder = []
        for target in targets:  # walk loose to tight only as far as each target needs
            for tol in HEYOKA_LADDER:
                rung = next((x for x in hladder if x["tol"] == tol), None)
                if rung is None:
                    y, steps = H.run_single(tol)
                    wall, wmin = _median_time(lambda tl=tol: H.run_single(tl), a.repeats)
                    rung = dict(tol=tol, wall_s=wall, min_s=wmin, steps=steps,
                                compile_s=H.integrator(tol, False)[1],
                                final_error=float(np.max(np.abs(y - ref))))
                    hladder.append(rung)
                if rung["final_error"] <= target:
                    break
            yb8 = H.run_batch(q0s, rung["tol"])[:8]
            wall, _ = _median_time(lambda tl=rung["tol"]: H.run_batch(q0s, tl),
                                   max(2, a.repeats // 2))
            d = out["at"][f"{target:g}"]
            d |= {
                "heyoka_tol": rung["tol"],
                "heyoka_single_ms": 1e3 * rung["wall_s"],
                "heyoka_single_ms_min": 1e3 * rung["min_s"],
                "heyoka_final_error": rung["final_error"],
                "heyoka_steps": rung["steps"],
                "heyoka_compile_s": rung["compile_s"],
                "heyoka_batch_trajectories_per_s": a.batch / wall,
                "heyoka_batch_final_error_first8": float(np.max(np.abs(yb8 - refb))),
            }
            d["ratio_single_ms_over_heyoka"] = d["single_ms"] / d["heyoka_single_ms"]
            d["ratio_single_ms_min_over_heyoka"] = d["single_ms_min"] / d["heyoka_single_ms_min"]
            d["ratio_batch_throughput_over_heyoka"] = (
                d["batch_trajectories_per_s"] / d["heyoka_batch_trajectories_per_s"]
            )
        out["heyoka_ladder"] = hladder
        out["heyoka_threads"] = a.heyoka_threads
        out["heyoka_simd"] = H.simd

    # --- SciPy DOP853 on the jitted lean field ---------------------------------------
    if not a.no_scipy:
        import jax.numpy as jnp
        from scipy.integrate import solve_ivp

        m = tj.tow.make_model(p, a.model)
        f_jit = jax.jit(lambda y: m.flat_vector_field(0.0, y))
        f = lambda t, y: np.asarray(f_jit(jnp.asarray(y)))
        y0 = np.concatenate([Q0, np.zeros(3)])
        f(0.0, y0)
        sladder = []
        for target in targets:
            for rtol in LADDER:
                rung = next((x for x in sladder if x["rtol"] == rtol), None)
                if rung is None:
                    run = lambda r=rtol: solve_ivp(f, (0.0, T_END), y0, method="DOP853",
                                                   rtol=r, atol=r * 1e-1)
                    sol = run()
                    wall, _ = _median_time(run, max(1, a.repeats // 2))
                    rung = dict(rtol=rtol, wall_s=wall, steps=int(sol.t.size - 1),
                                nfev=int(sol.nfev),
                                final_error=float(np.max(np.abs(sol.y[:, -1] - ref))))
                    sladder.append(rung)
                if rung["final_error"] <= target:
                    break
            d = out["at"][f"{target:g}"]
            d |= {"scipy_rtol": rung["rtol"], "scipy_single_ms": 1e3 * rung["wall_s"],
                  "scipy_final_error": rung["final_error"], "scipy_steps": rung["steps"]}
        out["scipy_ladder"] = sladder

    if not a.no_gradient:
        out |= _gradient(a.repeats, a.gradient_reverse)

    out |= out["at"][f"{a.target:g}"]  # the headline figures at --target
    if a.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            if not k.endswith("ladder") and k != "at":
                print(f"{k:40s} {v}")
        for tg, d in out["at"].items():
            print(f"--- target {tg}")
            for k, v in d.items():
                print(f"    {k:36s} {v}")
    return out


if __name__ == "__main__":
    main()
