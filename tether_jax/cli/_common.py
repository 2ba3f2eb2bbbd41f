"""Shared command-line plumbing: one-line errors with exit code 2, JSON output, size
checks before allocation, progress only on a terminal."""

import argparse
import json
import math
import os
import sys
from typing import Any, NoReturn

from .._misc import format_range


class CliError(Exception):
    """A user error: printed as one line on stderr, exit code 2."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors (``tether-jax: error: ...``) and exit code 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def finite_float(
    name: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False
):
    """argparse ``type=`` that accepts a finite float inside ``[lo, hi]`` (or ``(lo, hi]``)."""

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        check_range(name, value, lo, hi, lo_open=lo_open, exc=argparse.ArgumentTypeError)
        return value

    return convert


def check_range(
    name: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    exc: type[Exception] = CliError,
) -> float:
    """Raise ``exc`` naming ``name`` unless ``value`` is finite and inside the range."""
    rng = format_range(lo, lo_open, hi)
    if not math.isfinite(value):
        raise exc(f"{name} must be finite, in {rng}; got {value}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise exc(f"{name} must be in {rng}; got {value}")
    if hi is not None and value > hi:
        raise exc(f"{name} must be in {rng}; got {value}")
    return value


def load_json_object(path: str, what: str = "--params") -> dict[str, Any]:
    """Read a JSON object from ``path`` (safe parser only)."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except OSError as e:
        raise CliError(f"{what}: cannot read {path!r}: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise CliError(f"{what}: {path!r} is not valid JSON: {e.msg} (line {e.lineno})") from None
    if not isinstance(data, dict):
        raise CliError(f"{what}: {path!r} must hold a JSON object of key: value pairs")
    return data


def prepare_out(path: str | None, flag: str = "--out") -> str | None:
    """Create the output folder ``path`` (with its parents) before a run, or raise
    :class:`CliError` naming ``flag`` when it cannot be a writable folder (``None``: no
    output asked for)."""
    if path is None:
        return None
    if os.path.exists(path) and not os.path.isdir(path):
        raise CliError(f"{flag}: {path!r} exists and is not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise CliError(f"{flag}: cannot create {path!r}: {e.strerror or e}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise CliError(f"{flag}: the folder {path!r} is not writable")
    return path


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "shape") or isinstance(obj, np.generic):
        arr = np.asarray(obj)
        if arr.dtype == bool:
            return arr.tolist()
        return _jsonable(arr.tolist()) if arr.ndim else _jsonable(arr.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None  # JSON has no NaN/inf; callers report non-finite values separately
    return obj


def emit_json(obj: dict[str, Any]) -> None:
    """Print ``obj`` as one JSON object on stdout (arrays become lists, non-finite -> null)."""
    sys.stdout.write(json.dumps(_jsonable(obj)) + "\n")
    sys.stdout.flush()


# Fraction of the available memory a command may plan to use: the estimates below count
# the arrays a command keeps (outputs, solver stages, JSON copies), not every temporary.
MEMORY_FRACTION = 0.5


def available_bytes() -> int:
    """Memory a command may allocate [bytes]: ``MEMORY_FRACTION`` of the host's available
    memory (``MemAvailable`` of ``/proc/meminfo``, else physical pages), and of the free
    memory of the default JAX device when it reports one (GPUs)."""
    host = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    host = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if host is None:
        try:
            host = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            host = 8 * 2**30
    limit = host
    if "jax" in sys.modules:  # the device only if JAX is already in use (no backend start)
        try:
            stats = sys.modules["jax"].devices()[0].memory_stats() or {}
            if "bytes_limit" in stats:
                limit = min(limit, int(stats["bytes_limit"]) - int(stats.get("bytes_in_use", 0)))
        except Exception:  # noqa: BLE001  (no device statistics: host memory only)
            pass
    return int(MEMORY_FRACTION * limit)


def check_size(name: str, value: int, lo: int, bytes_for) -> int:
    """Check an integer size argument before anything is allocated.

    ``bytes_for(v)`` estimates the memory the command needs with ``name = v`` (increasing
    in ``v``). Raises :class:`CliError` naming ``name`` and the largest value that fits in
    :func:`available_bytes` when ``value`` does not fit (or is below ``lo``).
    """
    if value < lo:
        raise CliError(f"{name} must be >= {lo}, got {value}")
    budget = available_bytes()
    if bytes_for(value) <= budget:
        return value
    hi_ok, hi_bad = lo, value  # bisection for the largest value that fits
    if bytes_for(lo) > budget:
        raise CliError(
            f"{name} = {value} does not fit in memory ({budget / 2**30:.3g} GiB usable) "
            f"even at its smallest value {lo}; reduce the other sizes"
        )
    while hi_bad - hi_ok > 1:
        mid = (hi_ok + hi_bad) // 2
        if bytes_for(mid) <= budget:
            hi_ok = mid
        else:
            hi_bad = mid
    raise CliError(
        f"{name} = {value} does not fit in memory (needs about {bytes_for(value) / 2**30:.3g} "
        f"GiB, {budget / 2**30:.3g} GiB usable); the largest value that fits is {hi_ok}"
    )


def show_progress(args) -> bool:
    """Progress bars only on a terminal: stdout and stderr both TTYs, no ``--quiet``
    (``--progress`` forces them)."""
    if getattr(args, "quiet", False):
        return False
    if getattr(args, "progress", False):
        return True
    try:
        return sys.stdout.isatty() and sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def progress_callback(args, total: int, desc: str):
    """A ``callback(step, info)`` for the optimisers that drives a tqdm bar on stderr
    (``None`` off a terminal, see :func:`show_progress`), and a ``close()``."""
    if not show_progress(args):
        return None, lambda: None
    try:
        from tqdm.auto import tqdm
    except ModuleNotFoundError:
        return None, lambda: None
    bar = tqdm(total=total, desc=desc, unit="step", file=sys.stderr, dynamic_ncols=True)

    def callback(step, info):
        bar.update(1)
        obj = info.get("objective") if isinstance(info, dict) else None
        if obj is not None:
            bar.set_postfix(objective=f"{float(obj):.4g}")

    return callback, bar.close


def chain_bytes(n_out: int, n_points: int) -> int:
    """Memory estimate [bytes] of a bead-chain run with ``n_out`` output times and
    ``n_points`` points: the saved states (6 float64 per point, about 8 copies on the device,
    the host and in the diagnostics), 4 KiB of diagnostics and JSON text per output time,
    and 4 KiB per point of solver stages and tension-solve workspace."""
    return n_out * (384 * n_points + 4096) + 4096 * n_points
