"""``tether-jax sweep CONFIG.toml [--out DIR] [--format netcdf|zarr]``: run a TOML sweep.

Prints one JSON object (members, failures, chunks resumed, timings, the dataset path);
errors in the config are one line naming the key, exit code 2.
"""

from pathlib import Path

from ._common import CliError, emit_json

MAX_FAILED_LISTED = 20


def _sweep(args) -> int:
    from ..studies.config import SweepConfigError, load_config, run_config
    from ..studies.sweep import SweepMismatchError

    try:
        cfg = load_config(args.config)
    except SweepConfigError as e:
        raise CliError(str(e)) from None
    out = (
        Path(args.out) if args.out is not None else Path("out") / "sweeps" / Path(args.config).stem
    )
    if out.exists() and not out.is_dir():
        raise CliError(f"--out: {str(out)!r} exists and is not a folder")
    try:
        res = run_config(cfg, out_dir=out, progress=not args.quiet, format=args.format)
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
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--json",
        action="store_true",
        help="accepted as for the other commands; the summary is always one JSON object",
    )
    p.set_defaults(func=_sweep)
