"""Shared command-line plumbing: one-line errors with exit code 2, JSON output."""

import argparse
import json
import math
import sys
from typing import Any, NoReturn

from .._validation import format_range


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
