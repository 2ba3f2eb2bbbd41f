"""Benchmark: the spatial tow (:func:`tether_jax.tow.simulate_spatial`), single and batch.

Case 1 of the paper (Table 1 debris, ``l1 = 30 m``, ``F = 2 N``, from ``(theta, alpha) =
(0.1, 0.3)`` rad at rest) with the ``--tether`` line (default elastic, ``EA = 1e5`` N, no
damping), ``--t-end`` seconds. Same process, in order:

- one trajectory over a ladder of tolerances (``--rtols``): median wall time of
  ``--repeats`` warm calls, solver steps, and the final error (largest difference of the
  five angles at ``t_end`` [rad] from a rtol 1e-13 solution), compile time (first call
  minus a warm one; the tolerances are traced, so only the first rung compiles);
- the planar ``paper`` model (rigid, :func:`tether_jax.tow.simulate`) on the same case at
  the same tolerances, as the cost reference (``ratio_spatial_over_planar``);
- a ``--batch``-member ``vmap`` at ``--batch-rtol`` (``theta0`` dispersed by 0.02 rad),
  trajectories/s and compile time.

No peer is run: heyoka.py would need the spatial equations as expressions, which the
autodiff-derived spatial model does not export. ``--json`` prints one JSON object.
"""

import argparse
import json
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

import tether_jax  # noqa: F401  (float64)
from tether_jax.tow import TowParams, simulate
from tether_jax.tow.spatial import COMPILER_OPTIONS, TetherLine, simulate_spatial


def _timed(fn, repeats):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        walls.append(time.perf_counter() - t0)
    warm = statistics.median(walls)
    return out, warm, max(first - warm, 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tether", choices=("rigid", "elastic", "beads"), default="elastic")
    ap.add_argument("--EA", type=float, default=1e5, help="axial stiffness [N]")
    ap.add_argument("--t-end", type=float, default=600.0, help="horizon [s]")
    ap.add_argument("--rtols", type=float, nargs="+", default=[1e-6, 1e-8, 1e-10])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--batch-rtol", type=float, default=1e-8)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)

    params = TowParams(l1=30.0, F=2.0)
    line = TetherLine(EA=a.EA, tether_damping=0.0)
    angles0 = jnp.array([0.1, 0.3, 0.0, 0.0, 0.0])

    def spatial(rtol, ang=angles0):
        return simulate_spatial(params, ang, line=line, tether=a.tether, t_end=a.t_end,
                                n_out=3, rtol=rtol, atol=rtol * 1e-1, throw=False)

    runs = {}
    for rtol in a.rtols:  # first: the first call compiles (tolerances are traced)
        runs[rtol] = (_timed(lambda r=rtol: spatial(r), a.repeats),
                      _timed(lambda r=rtol: simulate(params, angles0[:3], t_end=a.t_end,
                                                     n_out=3, rtol=r, atol=r * 1e-1),
                             a.repeats))
    ref = spatial(1e-13)
    ref_final = np.asarray(ref.angles[-1])
    ref_planar = simulate(params, angles0[:3], t_end=a.t_end, n_out=3, rtol=1e-13,
                          atol=1e-14)
    out = {"case": f"l1=30 m, F=2 N, theta0=0.1, alpha0=0.3, {a.t_end:g} s",
           "tether": a.tether, "EA": a.EA, "device": str(jax.devices()[0].platform),
           "reference_steps": int(ref.num_steps), "at": {}}
    for rtol, ((res, warm, compile_s), (pl, pwarm, _)) in runs.items():
        out["at"][f"{rtol:g}"] = {
            "single_ms": 1e3 * warm, "compile_s": compile_s, "steps": int(res.num_steps),
            "segments": int(res.num_segments), "success": bool(res.success),
            "final_error": float(np.max(np.abs(np.asarray(res.angles[-1]) - ref_final))),
            "planar_single_ms": 1e3 * pwarm, "planar_steps": int(pl.num_steps),
            "planar_final_error": float(np.max(np.abs(np.asarray(pl.q[-1])
                                                      - np.asarray(ref_planar.q[-1])))),
            "ratio_spatial_over_planar": warm / pwarm,
        }
    thetas = 0.1 + 0.02 * jax.random.normal(jax.random.key(0), (a.batch,))
    batched = jax.jit(jax.vmap(lambda th: spatial(a.batch_rtol, angles0.at[0].set(th))),
                      compiler_options=COMPILER_OPTIONS)
    res, warm, compile_s = _timed(lambda: batched(thetas), max(1, a.repeats // 2))
    out |= {"batch": a.batch, "batch_rtol": a.batch_rtol, "batch_wall_s": warm,
            "batch_trajectories_per_s": a.batch / warm, "batch_compile_s": compile_s,
            "batch_all_success": bool(np.all(np.asarray(res.success))),
            "batch_steps_max": int(np.max(np.asarray(res.num_steps)))}
    if a.json:
        print(json.dumps(out))
    else:
        for k, v in out["at"].items():
            print(f"rtol {k}: {v['single_ms']:.1f} ms ({v['steps']} steps, error "
                  f"{v['final_error']:.2g} rad, compile {v['compile_s']:.1f} s); planar "
                  f"{v['planar_single_ms']:.2f} ms: x{v['ratio_spatial_over_planar']:.1f}")
        print(f"batch {a.batch} at rtol {a.batch_rtol:g}: "
              f"{out['batch_trajectories_per_s']:.1f} trajectories/s "
              f"(compile {out['batch_compile_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
