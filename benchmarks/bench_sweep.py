"""Sweep throughput (members per second), unsharded and sharded over forced host devices.

With several devices both partitions are measured (``shard_map``: independent per-device
solves; ``gspmd``: one sharded jit). Each measurement runs in a fresh subprocess, because
the number of host devices is fixed by ``XLA_FLAGS=--xla_force_host_platform_device_count=N``
before JAX starts. Compilation is timed separately and excluded from the throughput.

    python benchmarks/bench_sweep.py [--model oscillator|tow] [--members 512]
                                     [--chunk 128] [--devices 1 4] [--json]

On a machine with accelerators, ``--devices 0`` means "the real devices, no forcing".
"""

import argparse
import json
import os
import subprocess
import sys

CONFIGS = {
    # ~ 32 periods at rtol 1e-10: a few hundred steps per member
    "oscillator": lambda n: {
        "sweep": {"model": "oscillator", "samples": n, "seed": 0},
        "model": {"t_end": 200.0, "n_out": 101, "rtol": 1e-10, "atol": 1e-12},
        "dispersions": {
            "omega": {"dist": "uniform", "low": 0.5, "high": 1.5},
            "zeta": {"dist": "uniform", "low": 0.0, "high": 0.05},
        },
    },
    # the Monte-Carlo of study (b), short horizon
    "tow": lambda n: {
        "sweep": {"model": "tow", "samples": n, "seed": 0},
        "model": {"t_end": 500.0, "n_out": 101},
        "dispersions": {
            "m3": {"dist": "uniform", "low": 0.0, "high": 1000.0},
            "phi0": {"dist": "normal", "mean": 0.0, "std": 0.1},
        },
    },
}

CHILD = """
import json, sys
import jax
from tether_jax.studies import parse_config, run_config
cfg = json.loads(sys.argv[1])
cfg["sweep"]["chunk_size"] = int(sys.argv[2])
res = run_config(parse_config(cfg), progress=False, partition=sys.argv[3])
print(json.dumps({"devices": res.n_devices, "partition": res.partition,
                  "platform": jax.devices()[0].platform,
                  "members": res.n_members, "chunks": res.n_chunks, "failed": res.n_failed,
                  "compile_s": res.compile_s, "run_s": res.run_s,
                  "members_per_s": res.members_per_s}))
"""


def measure(model: str, members: int, chunk: int, devices: int, partition: str) -> dict:
    env = dict(os.environ)
    if devices > 0:
        env["XLA_FLAGS"] = (
            env.get("XLA_FLAGS", "") + f" --xla_force_host_platform_device_count={devices}"
        ).strip()
        env["JAX_PLATFORMS"] = "cpu"
    cfg = json.dumps(CONFIGS[model](members))
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, cfg, str(chunk), partition],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark child failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=sorted(CONFIGS), default="oscillator")
    ap.add_argument("--members", type=int, default=512)
    ap.add_argument("--chunk", type=int, default=128)
    ap.add_argument("--devices", type=int, nargs="+", default=[1, 4])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    # one device: a plain jit; several: both ways of partitioning the chunk
    plan = [
        (d, p) for d in args.devices for p in (("gspmd",) if d == 1 else ("shard_map", "gspmd"))
    ]
    runs = [measure(args.model, args.members, args.chunk, d, p) for d, p in plan]
    report = {
        "model": args.model,
        "members": args.members,
        "chunk_size": args.chunk,
        "cpu_count": os.cpu_count(),
        "runs": runs,
    }
    if args.json:
        print(json.dumps(report))
    else:
        print(
            f"{args.model}: {args.members} members, chunks of {args.chunk}, "
            f"{os.cpu_count()} CPU cores"
        )
        for r in runs:
            print(
                f"  {r['devices']} {r['platform']} device(s), {r['partition']:9s}: "
                f"{r['members_per_s']:9.1f} "
                f"members/s  (compile {r['compile_s']:.2f} s, run {r['run_s']:.2f} s, "
                f"{r['failed']} failed)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
