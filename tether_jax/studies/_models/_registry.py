"""Models a TOML sweep can name: parameters, options and per-member summaries.

A :class:`SweepModel` tells the config layer (:func:`tether_jax.studies.run_config`) which
scalar parameters a sweep may fix, grid or disperse (with their defaults), which static
options it takes (integration horizon, tolerances ...), and how to turn one member's
parameters into summaries (a mapping of scalars with a boolean ``"success"``).

Built in:

- ``oscillator``: a damped harmonic oscillator, the toy model used by the tests and the
  benchmark (cheap, with an exact solution);
- ``tow``: the slosh tow (:mod:`tether_jax.tow`), see :mod:`tether_jax.studies.tow`;
- ``deploy``: tether deployment, scenario 1 (:mod:`tether_jax.tether`), see
  :mod:`tether_jax.studies.deploy`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import jax.numpy as jnp
from jaxtyping import Array, Float

from ...solve import SOLVERS, integrate


@dataclasses.dataclass(frozen=True)
class Option:
    """A static model option: its default, type and allowed values.

    Attributes:
        default: value when the config does not set it.
        kind: ``float``, ``int``, ``str`` or ``bool``.
        choices: allowed values (strings), or ``None``.
        lo: smallest allowed value (numbers), or ``None``.
        lo_open: whether ``lo`` itself is excluded.
        hi: largest allowed value (numbers), or ``None``.
        doc: one-line meaning with its unit.
        parse: for a table-valued option (``kind`` ``dict``): ``(value, where) -> value``,
            validating the TOML table and returning its plain-JSON form, or raising
            ``ValueError`` naming ``where``.
    """

    default: Any
    kind: type
    doc: str
    choices: tuple[str, ...] | None = None
    lo: float | None = None
    lo_open: bool = False
    hi: float | None = None
    parse: Callable[[Any, str], Any] | None = None

    def check(self, value: Any, where: str) -> Any:
        """``value`` converted to ``kind``, or ``ValueError`` naming ``where``."""
        if self.kind is dict:
            if not isinstance(value, Mapping):
                raise ValueError(f"{where} must be a table, got {value!r}")
            return self.parse(value, where) if self.parse is not None else dict(value)
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ValueError(f"{where} must be true or false, got {value!r}")
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise ValueError(
                    f"{where} must be one of {list(self.choices or [])}, got {value!r}"
                )
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where} must be a number, got {value!r}")
        if self.kind is int:
            if not isinstance(value, int):
                raise ValueError(f"{where} must be an integer, got {value!r}")
        value = self.kind(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"{where} must be finite, got {value!r}")
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            raise ValueError(
                f"{where} must be {'>' if self.lo_open else '>='} {self.lo:g}, got {value!r}"
            )
        if self.hi is not None and value > self.hi:
            raise ValueError(f"{where} must be <= {self.hi:g}, got {value!r}")
        return value


@dataclasses.dataclass(frozen=True)
class SweepModel:
    """What a TOML sweep needs to know about one model.

    Attributes:
        name: the ``sweep.model`` value that selects it.
        parameters: ``{name: default}`` of every scalar parameter the sweep may fix,
            grid or disperse.
        options: ``{name: Option}`` of the static settings (the ``[model]`` table).
        summarise: ``(params, options) -> {name: scalar}``; ``params`` maps every
            parameter name to a scalar (traced, one member), ``options`` the validated
            option values. Must include a boolean ``"success"``; solve with ``throw=False``.
        check: ``(params) -> None`` raising ``ValueError`` naming a parameter whose
            (concrete, 1-D) values are out of range; run before any solve.
        description: one line for the docs and ``--help``.
        unused_parameters: ``(options) -> {name: reason}``: the parameters that the given
            option values leave without effect (a config fixing, gridding or dispersing one
            is rejected with the reason); it may also raise ``ValueError`` for option
            values that do not go together. ``None``: every parameter always acts.
        member_batch: ``(options) -> int``: the members a device solves at once when
            :func:`~tether_jax.studies.run_config` is not told (``run_sweep``'s
            ``member_batch``: 0 vmaps them all, ``k`` maps them ``k`` at a time).
            ``None``: 0.
        compiler_options: ``(options) -> dict | None``: XLA options for the sweep's
            program (``run_sweep``'s ``compiler_options``); ``None``: XLA's defaults.
    """

    name: str
    parameters: Mapping[str, float]
    options: Mapping[str, Option]
    summarise: Callable[[Mapping[str, Any], Mapping[str, Any]], Mapping[str, Any]]
    check: Callable[[Mapping[str, Any]], None]
    description: str
    unused_parameters: Callable[[Mapping[str, Any]], Mapping[str, str]] | None = None
    member_batch: Callable[[Mapping[str, Any]], int] | None = None
    compiler_options: Callable[[Mapping[str, Any]], Mapping[str, Any] | None] | None = None


_REGISTRY: dict[str, Callable[[], SweepModel]] = {}


def register_model(name: str, factory: Callable[[], SweepModel]) -> None:
    """Make ``sweep.model = name`` build its model with ``factory()`` (called lazily)."""
    _REGISTRY[name] = factory


def model_names() -> list[str]:
    """Names accepted by ``sweep.model``."""
    return sorted(_REGISTRY)


def get_model(name: str) -> SweepModel:
    """The registered :class:`SweepModel` called ``name``.

    Raises:
        ValueError: unknown name (the message lists the known ones).
    """
    if name not in _REGISTRY:
        raise ValueError(f"sweep.model must be one of {model_names()}, got {name!r}")
    return _REGISTRY[name]()


# --------------------------------------------------------------------------- oscillator


def oscillator_vector_field(t, y: Float[Array, " 2"], args) -> Float[Array, " 2"]:
    """``x'' + 2 zeta omega x' + omega^2 x = 0`` as a first-order system ``(x, v)``."""
    omega, zeta = args
    x, v = y[0], y[1]
    return jnp.stack([v, -2.0 * zeta * omega * v - omega**2 * x])


def oscillator_exact(t, omega, zeta, x0, v0):
    """Closed-form position of the underdamped (``zeta < 1``) oscillator at time ``t``."""
    wd = omega * jnp.sqrt(1.0 - zeta**2)
    decay = jnp.exp(-zeta * omega * t)
    return decay * (x0 * jnp.cos(wd * t) + (v0 + zeta * omega * x0) / wd * jnp.sin(wd * t))


def _oscillator_summarise(p: Mapping[str, Any], o: Mapping[str, Any]) -> dict[str, Any]:
    ts = jnp.linspace(0.0, o["t_end"], o["n_out"])
    y0 = jnp.stack([jnp.asarray(p["x0"], float), jnp.asarray(p["v0"], float)])
    sol = integrate(
        oscillator_vector_field,
        y0,
        ts,
        (p["omega"], p["zeta"]),
        rtol=o["rtol"],
        atol=o["atol"],
        solver=o["solver"],
        max_steps=o["max_steps"],
        throw=False,
    )
    x, v = sol.ys[:, 0], sol.ys[:, 1]
    return {
        "max_abs_x": jnp.max(jnp.abs(x)),
        "x_final": x[-1],
        "energy_final": 0.5 * v[-1] ** 2 + 0.5 * p["omega"] ** 2 * x[-1] ** 2,
        "num_steps": sol.num_steps,
        "success": sol.success,
    }


def _oscillator_check(p: Mapping[str, Any]) -> None:
    import numpy as np

    for name in ("omega",):
        if name in p and np.any(~(np.asarray(p[name]) > 0)):
            raise ValueError(f"`{name}` must be > 0 [rad/s].")
    if "zeta" in p and np.any(~(np.asarray(p["zeta"]) >= 0)):
        raise ValueError("`zeta` must be >= 0.")


def oscillator_model() -> SweepModel:
    """The damped oscillator ``x'' + 2 zeta omega x' + omega^2 x = 0`` (toy model)."""
    return SweepModel(
        name="oscillator",
        parameters={"omega": 1.0, "zeta": 0.05, "x0": 1.0, "v0": 0.0},
        options={
            "t_end": Option(20.0, float, "integration horizon [s]", lo=0.0, lo_open=True),
            "n_out": Option(201, int, "save points, t = 0 included", lo=2),
            "rtol": Option(1e-8, float, "relative tolerance", lo=0.0, lo_open=True),
            "atol": Option(1e-10, float, "absolute tolerance", lo=0.0, lo_open=True),
            "max_steps": Option(10_000, int, "step budget; exceeding it fails the member", lo=1),
            "solver": Option("tsit5", str, "diffrax solver", choices=tuple(sorted(SOLVERS))),
        },
        summarise=_oscillator_summarise,
        check=_oscillator_check,
        description="damped harmonic oscillator (toy; max |x|, final x and energy)",
    )


register_model("oscillator", oscillator_model)
