"""Environment throughput: evaluations per second for a batch of points, warm (jit compiled).

Measures, for ``--points`` random LEO points (default 1e5) in one jitted call each:
8x8 EGM96 gravity, J2 gravity, point-mass gravity, GOST R 25645.166-2004 density (with the
Sun direction and geodetic altitude) and Vallado density.
Compile time is reported separately; the throughput is the best of ``--repeat`` calls.

    python benchmarks/bench_environment.py [--points 100000] [--repeat 5] [--json]
"""

import argparse
import json
import platform
import time

import jax
import jax.numpy as jnp

import tether_jax.environment as env


def _points(n: int) -> jax.Array:
    k1, k2 = jax.random.split(jax.random.key(0))
    d = jax.random.normal(k1, (n, 3))
    d = d / jnp.linalg.norm(d, axis=-1, keepdims=True)
    return d * (env.WGS84_A + jax.random.uniform(k2, (n, 1), minval=150e3, maxval=1400e3))


def _time(fn, *args, repeat: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return compile_s, best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()

    r = _points(args.points)
    t = jnp.asarray(env.utc_to_j2000_seconds("1999-09-10T04:15:01.43+03:00"))
    sh8 = env.SphericalHarmonicGravity.from_field(env.egm96())
    gost = env.GOSTAtmosphere(f107=150.0, f81=150.0, kp=8 / 3)
    cases = {
        "gravity_egm96_8x8": (jax.jit(lambda m, x: m.acceleration(x)), (sh8, r)),
        "gravity_j2": (jax.jit(lambda m, x: m.acceleration(x)), (env.J2Gravity(), r)),
        "gravity_point": (jax.jit(lambda m, x: m.acceleration(x)), (env.PointMassGravity(), r)),
        "density_gost": (jax.jit(lambda m, x, s: m.density(x, s)), (gost, r, t)),
        "density_vallado": (jax.jit(lambda m, x, s: m.density(x, s)),
                            (env.vallado_atmosphere(), r, t)),
    }
    results = {}
    for name, (fn, fargs) in cases.items():
        compile_s, run_s = _time(fn, *fargs, repeat=args.repeat)
        results[name] = {"per_second": args.points / run_s, "run_s": run_s,
                         "compile_s": compile_s}
    out = {"points": args.points, "backend": jax.default_backend(),
           "device": str(jax.devices()[0]), "machine": platform.processor() or platform.machine(),
           "results": results}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.points} points on {out['device']}:")
        for name, v in results.items():
            print(f"  {name:30s} {v['per_second']:12.3e} /s   (run {v['run_s'] * 1e3:8.2f} ms, "
                  f"compile {v['compile_s']:.2f} s)")


if __name__ == "__main__":
    main()
