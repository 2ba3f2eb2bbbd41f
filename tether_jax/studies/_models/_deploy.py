"""Sweep summaries of the tether deployment (:mod:`tether_jax.tether`), sweep model ``deploy``.

Scenario 1 of the paper (the kinematic law, :class:`tether_jax.tether.KinematicLaw`),
the paper's orbit and system, integrated from the push-off to the end of stage
``stage_end`` of the law (default 1: while the reel-out decelerates from ``v0`` to
``v1``). Per member: ``max_abs_phi`` [rad] (the in-plane angle atan(x/z) of the capsule
seen from the satellite, orbital frame), ``max_d`` [m] (chain deviation; 0 while the
chain has no inner bead, e.g. with ``n_max = 2``), ``min_tension`` [N] (over every
accepted solver step), ``slack`` (``min_tension <= 0``), ``stage_end_time`` [s],
``num_steps`` and ``success``.

The dispersed initial separation velocity is the law's ``v0`` (the push-off rate of
(22) and the start of stage 1); the law's conditions (23) then fix ``t1 = (v1 - v0)/w0``
and the rest, so every member is consistent by construction (``v0 > v1`` is needed with
the paper's ``w0 < 0``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import jax.numpy as jnp
import numpy as np

from ...solve import SOLVERS
from ._registry import Option, SweepModel, register_model

SYSTEM = ("satellite_mass", "capsule_mass", "c_satellite", "c_capsule", "c_capsule_initial")
LAW = ("l0", "v0", "w0", "v1", "w1", "l2", "l4")
ATMOSPHERE = {"rho0": 7.248e-11, "h0": 250e3, "scale_height": 45.546e3}
J2 = 1.08262668e-3


def _summarise(p: Mapping[str, Any], o: Mapping[str, Any]) -> dict[str, Any]:
    from ... import environment as envm
    from ... import tether as tt

    f = lambda k: jnp.asarray(p[k], float)
    orbit = tt.OrbitParams()
    if o["gravity"] == "j2":
        gravity = envm.J2Gravity(envm.MU_EARTH, envm.WGS84_A, J2)
    else:
        gravity = envm.PointMassGravity(envm.MU_EARTH)
    atmosphere = None
    if o["atmosphere"] == "exponential":
        atmosphere = envm.ExponentialAtmosphere(f("rho0"), f("h0"), f("scale_height"))
    environment = tt.default_environment(orbit, gravity=gravity, atmosphere=atmosphere)
    system = tt.TetherSystem(**{k: f(k) for k in SYSTEM})
    law = tt.KinematicLaw(**{k: f(k) for k in LAW})
    model, y0 = tt.paper_deployment(
        "1",
        o["n_max"],
        system=system,
        orbit=orbit,
        environment=environment,
        law=law,
        alpha_deg=f("alpha_deg"),
    )
    t_stage = law.stage_times(law.initial_phase())[o["stage_end"] - 1]
    ts = jnp.linspace(0.0, t_stage, o["n_out"])
    res = tt.deploy(
        model,
        y0,
        ts,
        rtol=o["rtol"],
        atol=o["atol"],
        solver=o["solver"],
        max_steps=o["max_steps"],
        throw=False,
    )
    diag = tt.chain_diagnostics(model, res, frame=o["frame"])
    return {
        "max_abs_phi": jnp.max(jnp.abs(diag.phi)),
        "max_d": jnp.max(jnp.abs(diag.d)),
        "min_tension": res.min_tension,
        "slack": res.min_tension <= 0.0,
        "stage_end_time": t_stage,
        "num_steps": res.num_steps,
        "success": res.success,
    }


def _check(p: Mapping[str, Any]) -> None:
    from ... import tether as tt

    for k, v in p.items():
        if not np.all(np.isfinite(np.asarray(v))):
            raise ValueError(f"`{k}` must be finite.")
    n = np.asarray(next(iter(p.values()))).shape[0]
    for i in range(n):  # concrete values: the constructors check (23) and the ranges
        row = {k: float(np.asarray(v)[i]) for k, v in p.items()}
        try:
            tt.TetherSystem(**{k: row[k] for k in SYSTEM})
            tt.KinematicLaw(**{k: row[k] for k in LAW})
        except ValueError as e:
            raise ValueError(f"member {i}: {str(e).splitlines()[0]}") from None
        for k in ("rho0", "scale_height"):
            if not row[k] >= 0 or (k == "scale_height" and row[k] == 0):
                raise ValueError(f"member {i}: `{k}` must be {'> 0' if k != 'rho0' else '>= 0'}")


def deploy_model() -> SweepModel:
    """The ``deploy`` sweep model: scenario 1 from the push-off (see the module docstring)."""
    from ... import tether as tt

    law, system = tt.KinematicLaw(), tt.TetherSystem()
    parameters = {k: float(getattr(system, k)) for k in SYSTEM}
    parameters |= {k: float(getattr(law, k)) for k in LAW}
    parameters |= {"alpha_deg": 120.0, **ATMOSPHERE}
    return SweepModel(
        name="deploy",
        parameters=parameters,
        options={
            "stage_end": Option(
                1, int, "integrate to the end of this stage of the law (1-4)", lo=1, hi=4
            ),
            "n_max": Option(2, int, "N_max: points of the chain (2: the two-body model)", lo=2),
            "n_out": Option(41, int, "output times (phi and d are taken over them)", lo=2),
            "gravity": Option("j2", str, "gravity model", choices=("point", "j2")),
            "atmosphere": Option(
                "exponential", str, "atmosphere (drag)", choices=("none", "exponential")
            ),
            "frame": Option(
                "inertial", str, "orbital frame of phi", choices=("inertial", "greenwich")
            ),
            "rtol": Option(1e-10, float, "relative tolerance", lo=0.0, lo_open=True),
            "atol": Option(1e-9, float, "absolute tolerance", lo=0.0, lo_open=True),
            "solver": Option("dopri8", str, "diffrax solver", choices=tuple(sorted(SOLVERS))),
            "max_steps": Option(20_000, int, "step budget of each piece", lo=1),
        },
        summarise=_summarise,
        check=_check,
        description="tether deployment, scenario 1 (max |phi|, max d, min tension, slack)",
        # one at a time beats a vmapped batch (docs/performance.md, section "Sweeps")
        member_batch=lambda o: 1,
    )


register_model("deploy", deploy_model)
