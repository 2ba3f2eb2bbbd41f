"""Searches around an optimum: the product grid and the restarted optimisation.

- :func:`grid_search`: the design evaluated (``vmap``, or one by one) on a product grid
  around a point.
- :func:`optimise_with_restarts`: :func:`~tether_jax.design.optimise`, the grid around its
  best iterate, and a restart from the grid's best point while the grid finds a lower
  feasible one.
"""

import time
from collections.abc import Callable, Sequence
from typing import Any

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._box import Box
from ._optimise import optimise
from ._problem import Evaluation, _evaluate_batch, evaluate_design


def _strictly_inside(box: Box, x, rel: float = 1e-6) -> np.ndarray:
    """``x`` moved ``rel`` of each bound range inside the box (a grid point may sit on a
    bound, where :meth:`Box.to_unconstrained` is infinite)."""
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    pad = rel * (hi - lo)
    return np.clip(np.asarray(x, float), lo + pad, hi - pad)


def optimise_with_restarts(
    evaluate: Callable[[Float[Array, " vars"]], Evaluation],
    box: Box,
    x0,
    *,
    steps: int = 100,
    restarts: int = 0,
    grid_points: int = 3,
    grid_half_width: float | Sequence[float] = 0.05,
    grid_vmap: bool = True,
    callback: Callable[[int, dict], None] | None = None,
    **optimise_kw,
) -> dict[str, Any]:
    """:func:`optimise` from ``x0``, then :func:`grid_search` around the best feasible
    iterate; while the grid finds a feasible point lower than that iterate, and at most
    ``restarts`` times, :func:`optimise` again (``steps`` steps, a fresh Adam state and
    multipliers) from that grid point (moved ``1e-6`` of the bound range inside the box
    when it sits on a bound) and search the grid around the new best.

    The optimum is the lowest feasible iterate over all runs (a restart's first row is its
    grid point, so a restart never ends above it unless the optimiser's own evaluation
    finds that point infeasible; then the restarts stop, ``"no_progress"``).
    ``grid_points = 0``: no grid and no restart.

    Args:
        evaluate, box, x0, steps, callback: as :func:`optimise` (``callback`` gets the
            step index within its run); ``optimise_kw`` go to it too.
        restarts: most restarts (``>= 0``; 0: one run, the grid only reports).
        grid_points, grid_half_width, grid_vmap: as :func:`grid_search`.

    Returns:
        ``{"x_best", "objective" (of ``x_best`` in the optimiser's evaluation), "best_step"
        (its row of ``history``), "best_restart" (its run, 0: the first), "feasible",
        "history" (the runs' rows concatenated, with ``"restart"``: the run of each row),
        "grid" (the last grid, around ``x_best``; ``None`` without a grid), "restarts"}``:
        one record per run, ``{"restart", "first_row", "steps", "start_x",
        "start_objective" (row 0 of the run), "best_step" (within the run), "objective"
        (the run's best feasible objective, ``inf`` when none), "feasible",
        "optimum_objective" (best over the runs so far), "grid_best_objective",
        "grid_centre_objective", "grid_best_x", "confirmed" (of its grid; ``None`` when
        the run had none), "stop" (``"confirmed"``; ``"restarts"``: the budget is spent
        with a lower grid point left; ``"no_progress"``: the restart found nothing below
        the previous optimum, whose grid stands; ``"no_lower_point"``: not confirmed only
        because the grid finds the centre infeasible; ``"no_grid"``; ``None`` when it
        restarted), "wall_s" (the run and its grid)}``.

    Raises:
        ValueError: ``restarts`` negative or not an int.
    """
    if not isinstance(restarts, int) or isinstance(restarts, bool) or restarts < 0:
        raise ValueError(f"`restarts` must be an int >= 0, got {restarts!r}.")
    start = np.asarray(x0, float)
    runs, records = [], []
    best = None  # (objective, run index, row within the run)
    grid = None
    for r in range(restarts + 1):
        t0 = time.perf_counter()
        res = optimise(evaluate, box, start, steps=steps, callback=callback, **optimise_kw)
        runs.append(res)
        obj = float(res.history["objective"][res.best_step]) if res.feasible else np.inf
        previous = best
        if best is None or (res.feasible and obj < best[0]) or not np.isfinite(best[0]):
            best = (obj, r, res.best_step)
        x_best = runs[best[1]].x_best
        rec = {"restart": r, "first_row": sum(len(q.history["objective"]) for q in runs[:-1]),
               "steps": steps, "start_x": np.asarray(start),
               "start_objective": float(res.history["objective"][0]),
               "best_step": res.best_step, "objective": obj, "feasible": res.feasible,
               "optimum_objective": best[0]}
        if not grid_points or (previous is not None and best == previous):
            # no grid; or the restart found nothing lower: the last grid stands
            records.append(rec | {"grid_best_objective": None, "grid_centre_objective": None,
                                  "grid_best_x": None, "confirmed": None,
                                  "stop": "no_progress" if grid_points else "no_grid",
                                  "wall_s": time.perf_counter() - t0})
            break
        grid = grid_search(evaluate, box, x_best, half_width=grid_half_width,
                           points=grid_points, vmap=grid_vmap)
        stop = None
        if grid["confirmed"]:
            stop = "confirmed"
        elif not grid["best_objective"] < grid["centre_objective"]:
            stop = "no_lower_point"  # not confirmed: the centre itself is infeasible there
        elif r == restarts:
            stop = "restarts"
        records.append(rec | {"grid_best_objective": grid["best_objective"],
                              "grid_best_x": np.asarray(grid["best_x"]),
                              "grid_centre_objective": grid["centre_objective"],
                              "confirmed": grid["confirmed"], "stop": stop,
                              "wall_s": time.perf_counter() - t0})
        if stop is not None:
            break
        start = _strictly_inside(box, grid["best_x"])
    history = {k: np.concatenate([q.history[k] for q in runs]) for k in runs[0].history}
    history["restart"] = np.concatenate(
        [np.full(len(q.history["objective"]), i) for i, q in enumerate(runs)])
    _, r_best, row = best
    return {"x_best": np.asarray(runs[r_best].x_best), "objective": best[0],
            "best_step": records[r_best]["first_row"] + row, "best_restart": r_best,
            "feasible": bool(runs[r_best].feasible), "history": history, "grid": grid,
            "restarts": records}


def grid_search(
    evaluate: Callable[[Float[Array, " vars"]], Evaluation],
    box: Box,
    centre: Sequence[float] | Float[Array, " vars"],
    *,
    half_width: float | Sequence[float] = 0.1,
    points: int = 5,
    chunk: int = 256,
    feasibility_tol: float = 0.0,
    vmap: bool = True,
) -> dict[str, Any]:
    """Evaluate the design on a product grid around ``centre`` (vmapped, chunked).

    With ``vmap=False`` the members are evaluated one by one with the already compiled
    single-design program (:func:`evaluate_design`): no extra compilation, which on a few
    CPU cores beats the vmapped program for grids of up to a few hundred members.

    Each axis holds ``points`` values ``centre_i + w_i (upper_i - lower_i) * linspace(-1,
    1)`` clipped into the bounds (``w_i = half_width``, a fraction of the bound range).
    The grid is built with :func:`tether_jax.studies.grid`.

    Returns:
        ``{"x": (members, vars), "objective": (members,), "feasible": (members,),
        "max_constraint": (members,), "best_x", "best_objective", "centre_objective",
        "centre_feasible", "confirmed"}``: ``confirmed`` when no feasible grid point has a
        lower objective than the centre by more than ``1e-9`` relative.
    """
    from ..studies import grid as product_grid

    centre = np.asarray(centre, float)
    w = np.broadcast_to(np.asarray(half_width, float), centre.shape)
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    axes = {}
    for i, name in enumerate(box.names):
        vals = np.clip(centre[i] + w[i] * (hi[i] - lo[i]) * np.linspace(-1.0, 1.0, points),
                       lo[i], hi[i])
        axes[name] = np.unique(np.append(vals, centre[i]))
    cols = product_grid(axes)
    X = np.stack([np.asarray(cols[k]) for k in box.names], axis=1)
    if vmap:
        run = lambda X: _evaluate_batch(evaluate, X)
    else:
        def run(X):
            evs = [evaluate_design(evaluate, x) for x in X]
            return Evaluation(jnp.stack([e.objective for e in evs]),
                              jnp.stack([e.constraints for e in evs]),
                              jnp.stack([e.success for e in evs]))
    objs, cons, oks = [], [], []
    for s in range(0, X.shape[0], chunk):
        part = X[s : s + chunk]
        pad = chunk - part.shape[0] if X.shape[0] > chunk else 0
        full = np.concatenate([part, np.repeat(part[-1:], pad, axis=0)]) if pad else part
        ev = run(jnp.asarray(full))
        n = part.shape[0]
        objs.append(np.asarray(ev.objective)[:n])
        cons.append(np.asarray(ev.constraints)[:n])
        oks.append(np.asarray(ev.success)[:n])
    obj, con, ok = np.concatenate(objs), np.concatenate(cons), np.concatenate(oks)
    max_con = np.max(con, axis=1)
    feas = ok & (max_con <= feasibility_tol) & np.isfinite(obj)
    ic = int(np.argmin(np.sum((X - centre) ** 2, axis=1)))
    masked = np.where(feas, obj, np.inf)
    ib = int(np.argmin(masked))
    confirmed = bool(feas[ic]) and bool(masked[ib] >= obj[ic] - 1e-9 * abs(obj[ic]))
    return {"names": box.names, "x": X, "objective": obj, "feasible": feas,
            "max_constraint": max_con, "best_x": X[ib], "best_objective": float(masked[ib]),
            "centre_objective": float(obj[ic]), "centre_feasible": bool(feas[ic]),
            "confirmed": confirmed}
