"""Sweep summaries of the slosh tow (:mod:`tether_jax.tow`) and its sweep model ``tow``.

Per member: the peak swings ``max_abs_theta``, ``max_abs_alpha``, ``max_abs_phi`` and of the
debris attitude ``max_abs_attitude`` (``theta + alpha``, orbital frame) [rad],
the minimum tension ``min_tension`` [N], the ``slack`` flag (tension ``<= 0`` at some save
time), the minimum tug-debris distance ``min_tug_debris_distance`` [m] (tug to the
debris' centre of mass, orbital frame), the solver's ``num_steps`` and ``success``; with
the option ``critical_length = true`` also the critical length ``l1_critical`` [m] of the
straight configuration and ``beyond_critical`` (``l1 > l1*``, where a second, tilted
equilibrium exists).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ...solve import SOLVERS
from ._registry import Option, SweepModel, register_model

INITIAL = {
    "theta0": 0.1,
    "alpha0": 0.3,
    "phi0": 0.0,
    "theta_rate0": 0.0,
    "alpha_rate0": 0.0,
    "phi_rate0": 0.0,
}
"""Initial attitude [rad] and rates [rad/s]: the paper's case (0.1, 0.3, 0) rad."""

THRUST = {"thrust_scale": 1.0, "thrust_time_scale": 1.0}
"""With ``model.thrust_profile`` only: the member's thrust is
``thrust_scale * profile(t / thrust_time_scale)`` [N] (a thrust-level error and a stretched
or compressed burn, both > 0), replacing the constant ``F``."""

SPATIAL_INITIAL = {"beta0": 0.0, "beta_rate0": 0.0, "chi0": 0.0}
"""``variant = "spatial"`` only: tether out of the plane [rad] and its rate [rad/s], fuel
out of the debris' plane [rad] (:func:`tether_jax.tow.simulate_spatial`)."""


def tow_summaries(result, params) -> dict[str, Any]:
    """Per-member summaries of one :class:`tether_jax.tow.TowResult`.

    Args:
        result: a trajectory (no batch axis).
        params: its :class:`tether_jax.tow.TowParams`.

    Returns:
        ``{"max_abs_theta", "max_abs_alpha", "max_abs_phi"``, ``"max_abs_attitude"`` (the
        debris attitude ``theta + alpha`` in the orbital frame) [rad], ``"min_tension"`` [N],
        ``"slack"``, ``"min_tug_debris_distance"`` [m], ``"num_steps"``, ``"success"}``.
    """
    from ...tow import relative_positions

    peak = jnp.max(jnp.abs(result.q), axis=0)
    pos = jax.vmap(lambda q: relative_positions(params, q, params.l1))(result.q)
    dist = jnp.linalg.norm(pos[:, 0] - pos[:, 1], axis=-1)
    return {
        "max_abs_theta": peak[0],
        "max_abs_alpha": peak[1],
        "max_abs_phi": peak[2],
        "max_abs_attitude": jnp.max(jnp.abs(result.q[:, 0] + result.q[:, 1])),
        "min_tension": result.min_tension,
        "slack": result.slack,
        "min_tug_debris_distance": jnp.min(dist),
        "num_steps": result.num_steps,
        "success": result.success,
    }


def _thrust_profile(p: Mapping[str, Any], o: Mapping[str, Any]):
    """The member's :class:`~tether_jax.tow.ThrustProfile`, or ``None`` (constant ``F``)."""
    from ...tow import ThrustProfile

    if o["thrust_profile"] is None:
        return None
    prof = o["thrust_profile"]
    return ThrustProfile(jnp.asarray(prof["t"]) * p["thrust_time_scale"],
                         jnp.asarray(prof["F"]) * p["thrust_scale"])


def _parse_profile(value: Mapping[str, Any], where: str) -> dict[str, list[float]]:
    from ...tow import ThrustProfile

    return ThrustProfile.from_json(dict(value), name=where).as_dict()


def _unused(o: Mapping[str, Any]) -> dict[str, str]:
    if o["thrust_profile"] is None:
        return dict.fromkeys(THRUST, "it scales model.thrust_profile, which is not set")
    if o["variant"] == "linear":
        raise ValueError("model.thrust_profile needs a nonlinear variant (paper, exact, orbit, "
                         "spatial), got variant = 'linear'")
    if o["critical_length"]:
        raise ValueError("model.critical_length is the straight tow's l1* at the constant "
                         "thrust F; it does not apply with model.thrust_profile")
    return {"F": "model.thrust_profile gives the thrust"}


def _summarise_spatial(params, p: Mapping[str, Any], o: Mapping[str, Any]) -> dict[str, Any]:
    """``variant = "spatial"``: the planar summaries plus ``max_tension`` [N] and
    ``collision``, extrema located on the solution (:class:`tether_jax.tow.SpatialTowResult`)."""
    from ...tow.spatial import LINE_BOUNDS, TetherLine, simulate_spatial

    line = TetherLine(**{k: jnp.asarray(p[k], float) for k in LINE_BOUNDS}, beads=o["beads"])
    f = lambda *ks: jnp.stack([jnp.asarray(p[k], float) for k in ks])
    res = simulate_spatial(
        params, f("theta0", "alpha0", "phi0", "beta0", "chi0"),
        f("theta_rate0", "alpha_rate0", "phi_rate0", "beta_rate0"), line=line,
        tether=o["tether"], t_end=o["t_end"], n_out=o["n_out"], rtol=o["rtol"],
        atol=o["atol"], max_steps=o["max_steps"], thrust_profile=_thrust_profile(p, o),
    )
    peak = jnp.max(jnp.abs(res.angles), axis=0)
    return {
        "max_abs_theta": peak[0],
        "max_abs_alpha": peak[1],
        "max_abs_phi": peak[2],
        "max_abs_attitude": jnp.max(jnp.abs(res.angles[:, 0] + res.angles[:, 1])),
        "max_abs_beta": peak[3],
        "min_tension": jnp.min(res.tension),
        "max_tension": res.max_tension,
        "slack": res.slack,
        "min_tug_debris_distance": res.min_distance,
        "collision": res.collision,
        "num_steps": res.num_steps,
        "success": res.success,
    }


def _summarise(p: Mapping[str, Any], o: Mapping[str, Any]) -> dict[str, Any]:
    from ...tow import PARAM_NAMES, TowParams, critical_length

    params = TowParams(**{k: jnp.asarray(p[k], float) for k in PARAM_NAMES})
    if o["variant"] == "spatial":
        out = _summarise_spatial(params, p, o)
    else:
        out = _summarise_planar(params, p, o)
    if o["critical_length"]:
        circular = o["variant"] if o["variant"] in ("paper", "exact") else "paper"
        lstar = critical_length(params, circular)
        out["l1_critical"] = lstar
        out["beyond_critical"] = params.l1 > lstar
    return out


def _summarise_planar(params, p: Mapping[str, Any], o: Mapping[str, Any]) -> dict[str, Any]:
    from ...tow import simulate

    angles0 = jnp.stack([jnp.asarray(p[k], float) for k in ("theta0", "alpha0", "phi0")])
    rates0 = jnp.stack(
        [jnp.asarray(p[k], float) for k in ("theta_rate0", "alpha_rate0", "phi_rate0")]
    )
    res = simulate(
        params,
        angles0,
        rates0,
        t_end=o["t_end"],
        n_out=o["n_out"],
        model=o["variant"],
        rtol=o["rtol"],
        atol=o["atol"],
        solver=o["solver"],
        max_steps=o["max_steps"],
        throw=False,
        batched=True,  # the sweep vmaps this function: the state layout XLA vectorises
        thrust_profile=_thrust_profile(p, o),
    )
    return tow_summaries(res, params)


def _check(p: Mapping[str, Any]) -> None:
    from ...tow import check_param
    from ...tow.spatial import LINE_BOUNDS, TetherLine

    for k, v in p.items():
        if k in LINE_BOUNDS:
            TetherLine(**{k: np.asarray(v)})  # ValueError naming the parameter
        elif k in THRUST:
            if not np.all(np.asarray(v) > 0) or not np.all(np.isfinite(np.asarray(v))):
                raise ValueError(f"`{k}` must be finite and > 0.")
        elif k in INITIAL or k in SPATIAL_INITIAL:
            if not np.all(np.isfinite(np.asarray(v))):
                raise ValueError(f"`{k}` must be finite.")
        else:
            check_param(k, np.asarray(v))


def _compiler_options(o: Mapping[str, Any]) -> dict[str, Any] | None:
    """The spatial tow's XLA options for its sweeps (:mod:`tether_jax._xla`)."""
    from ...tow.spatial import COMPILER_OPTIONS

    return COMPILER_OPTIONS if o["variant"] == "spatial" else None


def tow_model() -> SweepModel:
    """The ``tow`` sweep model: every :class:`~tether_jax.tow.TowParams` field plus the
    initial attitude ``theta0, alpha0, phi0`` [rad] and rates ``*_rate0`` [rad/s]."""
    from ...tow import MODEL_NAMES, PARAM_NAMES, TowParams
    from ...tow.spatial import LINE_BOUNDS, TETHERS, TetherLine

    defaults, line = TowParams(), TetherLine()
    parameters = {k: float(getattr(defaults, k)) for k in PARAM_NAMES} | INITIAL
    parameters |= {k: float(getattr(line, k)) for k in LINE_BOUNDS} | SPATIAL_INITIAL | THRUST
    return SweepModel(
        name="tow",
        parameters=parameters,
        options={
            "variant": Option(
                "paper",
                str,
                "tow model: paper | exact | orbit | linear | spatial",
                choices=(*MODEL_NAMES, "spatial"),
            ),
            "tether": Option(
                "elastic", str, "spatial variant: rigid | elastic | beads", choices=TETHERS
            ),
            "beads": Option(4, int, "spatial variant, bead tether: number of beads", lo=1),
            "t_end": Option(3000.0, float, "horizon [s]", lo=0.0, lo_open=True),
            "n_out": Option(301, int, "save times over [0, t_end] (slack/peaks use them)", lo=2),
            "rtol": Option(1e-9, float, "relative tolerance", lo=0.0, lo_open=True),
            "atol": Option(1e-10, float, "absolute tolerance", lo=0.0, lo_open=True),
            "solver": Option("dopri8", str, "diffrax solver", choices=tuple(sorted(SOLVERS))),
            "max_steps": Option(100_000, int, "step budget; exceeding it fails the member", lo=1),
            "critical_length": Option(
                False, bool, "also compute l1* and l1 > l1* (paper gravity for spatial)"
            ),
            "thrust_profile": Option(
                None, dict, "thrust F(t): a table {t = [s...], F = [N...]} (piecewise linear, "
                "the last value held) replacing F, scaled by thrust_scale and "
                "thrust_time_scale", parse=_parse_profile,
            ),
        },
        summarise=_summarise,
        check=_check,
        unused_parameters=_unused,
        description="slosh tow (peak swings, min tension, slack, min tug-debris distance)",
        # the spatial solve's segments, events and monitor are selects under vmap: one
        # member at a time runs faster (docs/sweeps.md); the planar batch vmaps best
        member_batch=lambda o: 1 if o["variant"] == "spatial" else 0,
        compiler_options=_compiler_options,
    )


register_model("tow", tow_model)
