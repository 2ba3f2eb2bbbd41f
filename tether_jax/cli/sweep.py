"""``tether-jax sweep CONFIG.toml [--out DIR] [--format netcdf|zarr]``: run a TOML sweep.

Prints one JSON object (members, failures, chunks resumed, timings, the dataset path);
errors in the config are one line naming the key, exit code 2. Across processes:
``--distributed`` (``jax.distributed.initialize()`` with its cluster auto-detection:
SLURM, Open MPI, ...) or ``--coordinator HOST:PORT --num-processes N --process-id I``;
every process runs the same command on one shared ``--out`` and process 0 writes.
"""

import re
from pathlib import Path

from ._common import CliError, check_size, emit_json, prepare_out, show_progress

MAX_FAILED_LISTED = 20

# memory estimates of the size checks [bytes]: the batch values and the dataset per member,
# and the trajectory of one member of a compiled chunk per output time
_MEMBER_BYTES = 1024
_CHUNK_MEMBER_BYTES_PER_OUTPUT = 512


def _init_distributed(args) -> None:
    """``jax.distributed.initialize`` from the flags, before anything touches a device."""
    explicit = (args.coordinator, args.num_processes, args.process_id)
    if args.distributed and any(v is not None for v in explicit):
        raise CliError("--distributed auto-detects the cluster; do not combine it with "
                       "--coordinator/--num-processes/--process-id")
    if not args.distributed and all(v is None for v in explicit):
        return
    import jax

    if args.distributed:
        try:
            jax.distributed.initialize()
        except (ValueError, RuntimeError) as e:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise CliError(f"--distributed: no cluster detected or it failed ({msg}); "
                           "use --coordinator HOST:PORT --num-processes N --process-id I") from None
        return
    if any(v is None for v in explicit):
        raise CliError("--coordinator, --num-processes and --process-id go together")
    if not re.fullmatch(r"\[?[\w.:-]+\]?:\d{1,5}", args.coordinator):
        raise CliError(f"--coordinator must be HOST:PORT, got {args.coordinator!r}")
    if args.num_processes < 1:
        raise CliError(f"--num-processes must be >= 1, got {args.num_processes}")
    if not 0 <= args.process_id < args.num_processes:
        raise CliError(f"--process-id must be in [0, {args.num_processes - 1}], "
                       f"got {args.process_id}")
    jax.distributed.initialize(args.coordinator, num_processes=args.num_processes,
                               process_id=args.process_id)


def _check_sizes(cfg) -> None:
    """The member count and the chunk size against memory, before anything is drawn."""
    n_out = int(cfg.options.get("n_out", 1001))
    if cfg.samples is not None:
        name = "sweep.samples"
    else:
        name = "the grid's member count (" + " x ".join(
            f"{k} {len(v)}" for k, v in cfg.grid.items()) + ")"
    check_size(name, cfg.n_members, 1, lambda n: _MEMBER_BYTES * n)
    check_size("sweep.chunk_size", cfg.chunk_size, 1,
               lambda c: _CHUNK_MEMBER_BYTES_PER_OUTPUT * n_out * c)


def _process_count() -> int:
    import jax

    return jax.process_count()


def _sweep(args) -> int:
    _init_distributed(args)
    from ..studies import SweepConfigError, SweepMismatchError, load_config, run_config

    try:
        cfg = load_config(args.config)
    except SweepConfigError as e:
        raise CliError(str(e)) from None
    _check_sizes(cfg)
    if args.member_batch is not None and args.member_batch < 0:
        raise CliError(f"--member-batch must be >= 0 (0: all of a device's members at once), "
                       f"got {args.member_batch}")
    out = (
        Path(args.out) if args.out is not None else Path("out") / "sweeps" / Path(args.config).stem
    )
    prepare_out(str(out))  # a folder (or exit 2 naming --out) before anything runs
    try:
        res = run_config(cfg, out_dir=out, progress=show_progress(args), format=args.format,
                         member_batch=args.member_batch)
    except SweepMismatchError as e:
        raise CliError(str(e)) from None
    except ValueError as e:  # a parameter value the model rejects
        raise CliError(f"{args.config}: {str(e).splitlines()[0]}") from None
    emit_json(
        {
            "config": str(args.config),
            "model": cfg.model.name,
            "out": str(out),
            "dataset": str(res.path),
            "n_members": res.n_members,
            "n_failed": res.n_failed,
            "failed": res.failed[:MAX_FAILED_LISTED],
            "n_chunks": res.n_chunks,
            "n_resumed_chunks": res.n_resumed,
            "n_devices": res.n_devices,
            "n_processes": _process_count(),
            "compile_s": round(res.compile_s, 4),
            "run_s": round(res.run_s, 4),
            "members_per_s": res.members_per_s,
        }
    )
    return 0


def register(subparsers) -> None:
    """Add the ``sweep`` command."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter grid or Monte-Carlo sweep described by a TOML file",
        description=(
            "Run the grid or Monte-Carlo sweep described by CONFIG.toml (schema: "
            "docs/sweeps.md). Finished chunks are written to DIR/chunks/ as they complete; "
            "rerunning the same command resumes. The dataset is DIR/sweep.nc (netCDF) or, "
            "with --format zarr, DIR/sweep.zarr (a Zarr v3 store). Prints one JSON summary."
        ),
    )
    p.add_argument("config", metavar="CONFIG.toml", help="sweep configuration (TOML)")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="output folder (default: out/sweeps/<config name>)",
    )
    p.add_argument(
        "--format",
        choices=("netcdf", "zarr"),
        default="netcdf",
        help="file format of the final dataset (default: netcdf; chunk files are netCDF "
        "either way, so a sweep can be resumed or finished in the other format)",
    )
    p.add_argument(
        "--member-batch",
        type=int,
        metavar="K",
        default=None,
        help="members each device solves at once: 0 all of its slice (vmap); K >= 1: K at "
        "a time (jax.lax.map), 1 one by one (default: the model's, 1 for the spatial tow "
        "and the deployment, 0 otherwise; docs/sweeps.md)",
    )
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (it is shown only on a terminal anyway)")
    p.add_argument("--progress", action="store_true",
                   help="show the progress bar (stderr) even when the output is captured")
    d = p.add_argument_group("across processes (docs/cluster.md)")
    d.add_argument("--distributed", action="store_true",
                   help="jax.distributed.initialize() with cluster auto-detection "
                        "(SLURM, Open MPI, ...)")
    d.add_argument("--coordinator", metavar="HOST:PORT", default=None,
                   help="address of process 0's coordinator (a plain multi-process launch)")
    d.add_argument("--num-processes", type=int, metavar="N", default=None,
                   help="number of processes (with --coordinator)")
    d.add_argument("--process-id", type=int, metavar="I", default=None,
                   help="this process's index in [0, N) (with --coordinator)")
    p.add_argument(
        "--json",
        action="store_true",
        help="accepted as for the other commands; the summary is always one JSON object",
    )
    p.set_defaults(func=_sweep)
