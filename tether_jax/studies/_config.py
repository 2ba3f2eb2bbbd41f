"""TOML sweep configurations: schema, validation and execution.

The schema is documented in ``docs/sweeps.md``. In short::

    [sweep]
    model = "tow"          # a registered model (tether_jax.studies.model_names())
    chunk_size = 256       # members per compiled call (default 256)
    samples = 1000         # Monte-Carlo members; required with [dispersions]
    seed = 0               # PRNG seed of the dispersions (default 0)
    name = "free text"     # optional label, stored in the dataset

    [model]                # static options of the model (defaults in docs/sweeps.md)
    [fixed]                # parameter = number
    [grid]                 # parameter = [v1, ...] | {start, stop, num[, scale]} | {values = [...]}
    [dispersions]          # parameter = {dist = "uniform", low = ..., high = ...} ...

A sweep has a ``[grid]`` (cartesian product, first key slowest) or ``[dispersions]``
(``samples`` independent draws), not both. Every error names the offending key.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.random as jr
import numpy as np

from ._dispersions import distribution_from_dict, draw, grid
from ._models._registry import SweepModel, get_model
from ._sweep import SweepResult, run_sweep

TABLES = ("sweep", "model", "fixed", "grid", "dispersions")
SWEEP_KEYS = ("model", "chunk_size", "samples", "seed", "name")
MAX_MEMBERS = 50_000_000


class SweepConfigError(ValueError):
    """A sweep configuration that does not follow the schema; the message names the key."""


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    """A validated sweep configuration.

    Attributes:
        model: the :class:`~tether_jax.studies.SweepModel` named by ``sweep.model``.
        chunk_size: members per compiled call.
        options: every model option, defaults filled in.
        fixed: parameters set to one value (the others keep the model defaults).
        grid: ``{parameter: values}``, or ``None``.
        dispersions: ``{parameter: {"dist": ..., ...}}`` as written, or ``None``.
        samples: Monte-Carlo members (``None`` for a grid).
        seed: PRNG seed of the dispersions.
        name: free-text label.
        source: where the config came from (for messages).
    """

    model: SweepModel
    chunk_size: int
    options: dict[str, Any]
    fixed: dict[str, float]
    grid: dict[str, list[float]] | None
    dispersions: dict[str, dict[str, Any]] | None
    samples: int | None
    seed: int
    name: str
    source: str = "config"

    @property
    def n_members(self) -> int:
        if self.grid is not None:
            return math.prod(len(v) for v in self.grid.values())
        assert self.samples is not None
        return self.samples

    def canonical(self) -> dict[str, Any]:
        """Everything that determines the results, as plain JSON (the sweep identity)."""
        return {
            "model": self.model.name,
            "options": self.options,
            "fixed": self.fixed,
            "grid": self.grid,
            "dispersions": self.dispersions,
            "samples": self.samples,
            "seed": self.seed,
        }

    def columns(self) -> dict[str, np.ndarray]:
        """The varied parameters, ``{name: (n_members,) float64}``."""
        if self.grid is not None:
            cols = grid(self.grid)
        else:
            assert self.dispersions is not None and self.samples is not None
            dists = {
                k: distribution_from_dict(v, where=f"dispersions.{k}")
                for k, v in self.dispersions.items()
            }
            cols = draw(dists, self.samples, key=jr.key(self.seed))
        return {k: np.asarray(v, dtype=np.float64) for k, v in cols.items()}

    def parameters(self) -> dict[str, Any]:
        """Model defaults overridden by ``fixed`` (scalars)."""
        return {**self.model.parameters, **self.fixed}


def _err(msg: str) -> SweepConfigError:
    return SweepConfigError(msg)


def _int(value: Any, where: str, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _err(f"{where} must be an integer, got {value!r}")
    if value < lo:
        raise _err(f"{where} must be >= {lo}, got {value}")
    return value


def _float(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _err(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _param(name: str, model: SweepModel, table: str) -> None:
    if name not in model.parameters:
        raise _err(
            f"{table}.{name}: unknown parameter of model {model.name!r} "
            f"(known: {', '.join(model.parameters)})"
        )


def _grid_axis(value: Any, where: str) -> list[float]:
    if isinstance(value, Mapping):
        keys = set(value)
        if keys == {"values"}:
            value = value["values"]
        elif keys in ({"start", "stop", "num"}, {"start", "stop", "num", "scale"}):
            num = _int(value["num"], f"{where}.num", 1)
            start, stop = (
                _float(value["start"], f"{where}.start"),
                _float(value["stop"], f"{where}.stop"),
            )
            scale = value.get("scale", "linear")
            if scale == "linear":
                return [float(v) for v in np.linspace(start, stop, num)]
            if scale != "log":
                raise _err(f"{where}.scale must be 'linear' or 'log', got {scale!r}")
            if start <= 0 or stop <= 0:
                raise _err(f"{where}: a log-scaled axis needs start > 0 and stop > 0")
            return [float(v) for v in np.geomspace(start, stop, num)]
        else:
            raise _err(
                f"{where} must be a list of numbers, {{values = [...]}} or "
                f"{{start = a, stop = b, num = n[, scale = 'log']}}; got keys {sorted(keys)}"
            )
    if not isinstance(value, list) or not value:
        raise _err(f"{where} must be a non-empty list of numbers, got {value!r}")
    return [_float(v, f"{where}[{i}]") for i, v in enumerate(value)]


def parse_config(data: Mapping[str, Any], *, source: str = "config") -> SweepConfig:
    """Validate a parsed TOML document against the sweep schema.

    Args:
        data: the document (e.g. from :func:`tomllib.load`).
        source: a label for messages (the file name).

    Returns:
        :class:`SweepConfig`.

    Raises:
        SweepConfigError: the first violation, naming its key (``grid.l1[2]``,
            ``dispersions.m3.dist``, ``model.t_end`` ...).
    """
    if not isinstance(data, Mapping):
        raise _err("the config must be a TOML document of tables")
    for k in data:
        if k not in TABLES:
            raise _err(f"{k}: unknown table (allowed: {', '.join(f'[{t}]' for t in TABLES)})")
        if not isinstance(data[k], Mapping):
            raise _err(f"{k} must be a table ([{k}])")
    sweep = data.get("sweep")
    if sweep is None:
        raise _err('[sweep] table is missing (it needs at least `model = "..."`)')
    for k in sweep:
        if k not in SWEEP_KEYS:
            raise _err(f"sweep.{k}: unknown key (allowed: {', '.join(SWEEP_KEYS)})")
    if "model" not in sweep:
        raise _err("sweep.model is missing")
    if not isinstance(sweep["model"], str):
        raise _err(f"sweep.model must be a string, got {sweep['model']!r}")
    try:
        model = get_model(sweep["model"])
    except ValueError as e:
        raise _err(str(e)) from None
    chunk_size = _int(sweep.get("chunk_size", 256), "sweep.chunk_size", 1)
    seed = _int(sweep.get("seed", 0), "sweep.seed", 0)
    name = sweep.get("name", "")
    if not isinstance(name, str):
        raise _err(f"sweep.name must be a string, got {name!r}")

    opts_in = data.get("model", {})
    options = {}
    for k in opts_in:
        if k not in model.options:
            raise _err(
                f"model.{k}: unknown option of model {model.name!r} "
                f"(known: {', '.join(model.options)})"
            )
    for k, opt in model.options.items():
        try:
            options[k] = opt.check(opts_in[k], f"model.{k}") if k in opts_in else opt.default
        except ValueError as e:
            raise _err(str(e)) from None

    fixed = {}
    for k, v in data.get("fixed", {}).items():
        _param(k, model, "fixed")
        fixed[k] = _float(v, f"fixed.{k}")

    has_grid, has_disp = "grid" in data, "dispersions" in data
    if has_grid and has_disp:
        raise _err("[grid] and [dispersions] are both given; a sweep has one or the other")
    if not has_grid and not has_disp:
        raise _err("nothing to sweep: give a [grid] or a [dispersions] table")
    grid_axes = dispersions = None
    samples = None
    if has_grid:
        if "samples" in sweep:
            raise _err(
                "sweep.samples only applies to [dispersions]; a grid's size is the "
                "product of its axes"
            )
        if not data["grid"]:
            raise _err("[grid] is empty")
        grid_axes = {}
        for k, v in data["grid"].items():
            _param(k, model, "grid")
            grid_axes[k] = _grid_axis(v, f"grid.{k}")
    else:
        if "samples" not in sweep:
            raise _err("sweep.samples is missing (the number of Monte-Carlo members)")
        samples = _int(sweep["samples"], "sweep.samples", 1)
        if not data["dispersions"]:
            raise _err("[dispersions] is empty")
        dispersions = {}
        for k, v in data["dispersions"].items():
            _param(k, model, "dispersions")
            try:
                distribution_from_dict(v, where=f"dispersions.{k}")
            except ValueError as e:
                raise _err(str(e)) from None
            dispersions[k] = {
                kk: (vv if isinstance(vv, str) else float(vv)) for kk, vv in v.items()
            }
    unused = {}
    if model.unused_parameters is not None:
        try:
            unused = model.unused_parameters(options)
        except ValueError as e:
            raise _err(str(e)) from None
    for table, names in (("fixed", fixed), ("grid", grid_axes), ("dispersions", dispersions)):
        for k in names or ():
            if k in unused:
                raise _err(f"{table}.{k}: has no effect here ({unused[k]})")
    for k in fixed:
        for table, varied in (("grid", grid_axes), ("dispersions", dispersions)):
            if varied and k in varied:
                raise _err(
                    f"fixed.{k}: also in [{table}]; a parameter is fixed or varied, not both"
                )

    cfg = SweepConfig(
        model=model,
        chunk_size=chunk_size,
        options=options,
        fixed=fixed,
        grid=grid_axes,
        dispersions=dispersions,
        samples=samples,
        seed=seed,
        name=name,
        source=source,
    )
    if cfg.n_members > MAX_MEMBERS:
        raise _err(f"the sweep has {cfg.n_members} members, more than {MAX_MEMBERS}")
    return cfg


def load_config(path: str | os.PathLike) -> SweepConfig:
    """Read and validate a TOML sweep config (with :mod:`tomllib`, a safe parser).

    Raises:
        SweepConfigError: unreadable file, invalid TOML, or a schema violation; the
            message starts with the file name.
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as e:
        raise _err(f"{p}: cannot read: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise _err(f"{p}: invalid TOML: {e}") from None
    try:
        return parse_config(data, source=str(p))
    except SweepConfigError as e:
        raise _err(f"{p}: {e}") from None


def sweep_function(cfg: SweepConfig):
    """The per-member function of ``cfg``: varied parameters in, summaries out."""
    base = cfg.parameters()
    options = dict(cfg.options)
    summarise = cfg.model.summarise

    def member_summaries(varied):
        return summarise({**base, **varied}, options)

    member_summaries.__qualname__ = f"sweep[{cfg.model.name}]"
    return member_summaries


def run_config(
    cfg: SweepConfig,
    *,
    out_dir: str | os.PathLike | None = None,
    progress: bool = True,
    devices: Sequence[jax.Device] | None = None,
    partition: str = "auto",
    member_batch: int | None = None,
    format: str = "netcdf",
) -> SweepResult:
    """Run the sweep described by ``cfg`` with :func:`tether_jax.studies.run_sweep`.

    The varied parameters are the coordinates of the dataset; the fixed ones and the
    options are stored as attributes (``fixed``, ``options``, JSON). Parameter values
    are checked by the model before anything is compiled. ``out_dir``, ``progress``,
    ``devices``, ``partition``, ``member_batch`` and ``format`` (``"netcdf"`` or
    ``"zarr"``, the final dataset's file format) are passed to
    :func:`~tether_jax.studies.run_sweep`; where and how the results are computed and
    stored is not part of the config. ``member_batch=None`` takes the model's
    (``SweepModel.member_batch``: 1 for the spatial tow and the deployment, else 0).

    Raises:
        ValueError: a parameter value the model rejects (the message names it).
        SweepMismatchError: ``out_dir`` holds a different sweep.
    """
    cols = cfg.columns()
    n = cfg.n_members
    cfg.model.check({**{k: np.full(n, v) for k, v in cfg.parameters().items()}, **cols})
    attrs = {
        "model": cfg.model.name,
        "name": cfg.name,
        "options": cfg.options,
        "fixed": cfg.fixed,
        "kind": "grid" if cfg.grid is not None else "montecarlo",
    }
    if cfg.grid is not None:
        attrs["grid_axes"] = list(cfg.grid)
    return run_sweep(
        sweep_function(cfg),
        cols,
        chunk_size=cfg.chunk_size,
        out_dir=out_dir,
        identity=cfg.canonical(),
        attrs=attrs,
        progress=progress,
        devices=devices,
        partition=partition,
        member_batch=member_batch if member_batch is not None
        else (cfg.model.member_batch(cfg.options) if cfg.model.member_batch else 0),
        compiler_options=(cfg.model.compiler_options(cfg.options)
                          if cfg.model.compiler_options else None),
        format=format,
    )
