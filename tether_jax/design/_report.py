"""The full record of one design optimisation (:func:`design_report`)."""

from collections.abc import Callable
from typing import Any

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._box import Box
from ._optimise import check_design_gradient
from ._problem import Evaluation, evaluate_design
from ._search import optimise_with_restarts


def design_report(
    problem: Callable[[Float[Array, " vars"]], Evaluation],
    box: Box,
    x0,
    baseline,
    *,
    steps: int = 100,
    learning_rate: float = 0.05,
    penalty: float = 20.0,
    update_every: int = 10,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    check: bool = True,
    rel_step: float = 1e-4,
    grid_vmap: bool = True,
    grid_restarts: int = 0,
    callback: Callable[[int, dict], None] | None = None,
) -> dict[str, Any]:
    """The full record of one design optimisation.

    Gradient check of ``(objective, constraint)`` at ``x0``; :func:`optimise` from
    ``x0`` and :func:`grid_search` around the optimum, restarted from a lower feasible
    grid point up to ``grid_restarts`` times (:func:`optimise_with_restarts`); the
    baseline design evaluated.

    Returns:
        a dict of NumPy values and floats: ``names``, ``x0``, ``baseline`` (design,
        objective, constraints), ``start``, ``optimum`` (design, objective, constraints,
        ``step``: its row of ``history``, ``restart``: its run), ``improvement`` (baseline
        objective / optimum objective), ``gradient_check`` (or ``None``), ``history`` (see
        :class:`OptimisationResult`; all runs, ``"restart"`` per row), ``grid`` (around the
        optimum), ``restarts`` (one record per run, :func:`optimise_with_restarts`),
        ``feasible``.
    """
    x0 = jnp.asarray(x0, float)
    run = lambda x: evaluate_design(problem, x)

    def ev(x):
        e = run(jnp.asarray(x, float))
        return {"x": np.asarray(x, float), "objective": float(e.objective),
                "constraints": np.asarray(e.constraints), "success": bool(e.success)}

    gc = None
    if check:
        gc = check_design_gradient(problem, x0, rel_step)
    out = optimise_with_restarts(problem, box, x0, steps=steps, restarts=grid_restarts,
                                 grid_points=grid_points, grid_half_width=grid_half_width,
                                 grid_vmap=grid_vmap, callback=callback,
                                 learning_rate=learning_rate, penalty=penalty,
                                 update_every=update_every)
    base, start, opt = ev(baseline), ev(x0), ev(out["x_best"])
    return {"names": box.names, "bounds": {"lower": np.asarray(box.lower),
                                           "upper": np.asarray(box.upper)},
            "baseline": base, "start": start,
            "optimum": opt | {"step": out["best_step"], "restart": out["best_restart"]},
            "improvement": base["objective"] / opt["objective"], "feasible": out["feasible"],
            "gradient_check": gc, "history": out["history"], "grid": out["grid"],
            "restarts": out["restarts"]}
