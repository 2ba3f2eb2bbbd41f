"""``tether-jax`` command line: a thin shell over the public API.

Each command lives in its own module (``tow``, ``env``, ``deploy`` (``deploy`` and
``deployed``), ``sweep``, ``optimise``) exposing ``register(subparsers)``; the handler it
sets as ``func`` returns an exit code.
"""

import argparse
import importlib
import sys

from .._config import Float64Required
from ._common import ArgumentParser, CliError

# Command modules, in the order their commands appear in ``--help``.
_GROUPS = ("tow", "env", "deploy", "sweep", "optimise")


def build_parser() -> ArgumentParser:
    from .. import __version__

    parser = ArgumentParser(prog="tether-jax", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"tether-jax {__version__}")
    parser.add_argument(
        "--cpu-threads", type=int, metavar="N",
        help="start JAX's CPU runtime with N threads (tether_jax.set_cpu_threads), given "
             "before the command. One thread can run small scalar programs faster and "
             "compiles slower (docs/performance.md, section \"CPU threads and host "
             "devices\"): worth it where running, not compiling, dominates (long "
             "optimisations)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    for name in _GROUPS:  # every group must import: a missing one is an error, not skipped
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tether-jax`` console script."""
    # --cpu-threads acts before the command modules are imported: importing them starts
    # JAX's CPU runtime, whose thread pool is sized when it starts
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--cpu-threads")
    known, _ = pre.parse_known_args(argv)
    if known.cpu_threads is not None and known.cpu_threads.lstrip("-").isdigit():
        from .._config import set_cpu_threads  # (a non-integer: the full parser reports it)

        try:
            set_cpu_threads(int(known.cpu_threads))
        except (ValueError, RuntimeError) as e:
            sys.stderr.write(f"tether-jax: error: --cpu-threads: {e}\n")
            return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CliError, Float64Required) as e:
        sys.stderr.write(f"tether-jax: error: {e}\n")
        return 2
    except ValueError as e:  # parameter validation from the public API
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        sys.stderr.write(f"tether-jax: error: {msg}\n")
        return 2

