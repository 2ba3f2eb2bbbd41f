"""The optimisation of one burn problem: :func:`design_burn` (the best start, Adam with a
decaying step, then the BFGS :func:`~tether_jax.design.polish`), :func:`star_grid` (the
check of an optimum against its ``2 n`` neighbours) and :func:`refine_burn` (polish
restarts from a lower neighbour, a bounded number of times)."""

import math

import jax.numpy as jnp
import numpy as np
import optax

from .._box import Box
from .._optimise import optimise
from .._polish import polish
from .._problem import _SOLVE_ERRORS, _evaluate_batch, evaluate_with_jacobian
from .._search import _strictly_inside
from ._problem import BurnDesignProblem


def design_burn(problem: "BurnDesignProblem", box: Box, starts: dict, *, steps: int = 60,
                learning_rate: float = 0.05, decay: float = 0.1, polish_iterations: int = 15,
                polish_rounds: int = 4, restarts: int = 0, grid_half_width: float = 0.02,
                callback=None) -> dict:
    """Optimise one burn problem: the best feasible of the ``starts`` (``{name: x}``;
    else the least infeasible), Adam on the augmented Lagrangian
    (:func:`tether_jax.design.optimise`) with the step decaying exponentially from
    ``learning_rate`` to ``decay * learning_rate`` over ``steps``, then :func:`polish`
    from Adam's best feasible iterate with the final multipliers; with ``restarts > 0``
    then :func:`refine_burn` (the star grid, and polish restarts from its best neighbour
    while the grid finds a lower feasible one, at most ``restarts`` times).

    A start whose Jacobian solve fails counts as infeasible; when a solve fails inside an
    Adam step (``adam_error``), the polish starts from the start design instead.

    Returns:
        ``{"x", "objective", "feasible", "start", "start_objectives", "adam":
        OptimisationResult or None, "adam_error", "polish": polish dict, "from_polish",
        "multipliers", "scale"}``, with ``restarts > 0`` also ``"grid"`` (the final
        :func:`star_grid`) and ``"restarts"`` (:func:`refine_burn`'s records).
    """
    scored = {}
    for name, x in starts.items():
        try:
            ev, _ = evaluate_with_jacobian(problem, jnp.asarray(x, float))
            scored[name] = (float(ev.objective), float(jnp.max(ev.constraints)),
                            bool(ev.success))
        except _SOLVE_ERRORS:  # the Jacobian's solve failed there (see polish)
            scored[name] = (math.inf, math.inf, False)
    ok = {k: v for k, v in scored.items() if v[2] and v[1] <= 0 and math.isfinite(v[0])}
    start = (min(ok, key=lambda k: ok[k][0]) if ok else
             min(scored, key=lambda k: scored[k][1] if scored[k][2] else math.inf))
    if not scored[start][2]:
        raise RuntimeError(f"design_burn: every start design failed to solve: {scored}")
    scale = abs(scored[start][0]) or 1.0
    schedule = optax.exponential_decay(learning_rate, steps, decay)
    try:
        res, adam_error = optimise(problem, box, starts[start], steps=steps,
                                   learning_rate=schedule, objective_scale=scale,
                                   callback=callback), None
    except _SOLVE_ERRORS as e:  # a failed solve inside an Adam step: polish from the start
        res, adam_error = None, f"{type(e).__name__}: {str(e).splitlines()[0]}"
    x_adam = res.x_best if res is not None else np.asarray(starts[start], float)
    lam = res.history["multipliers"][-1] if res is not None else np.zeros(3)
    pol = (polish(problem, box, x_adam, lam, scale=scale, iterations=polish_iterations,
                  rounds=polish_rounds) if polish_iterations > 0 else None)
    adam_ok = res is not None and res.feasible
    adam_J = float(res.history["objective"][res.best_step]) if res is not None else math.inf
    use_pol = pol is not None and pol["feasible"] and (not adam_ok or
                                                      pol["objective_best"] < adam_J)
    x = pol["x_best"] if use_pol else x_adam
    d = {"x": np.asarray(x), "objective": pol["objective_best"] if use_pol else adam_J,
         "feasible": bool(adam_ok or use_pol), "start": start,
         "start_objectives": {k: v[0] for k, v in scored.items()}, "adam": res,
         "adam_error": adam_error, "polish": pol, "from_polish": bool(use_pol),
         "multipliers": np.asarray(pol["multipliers"] if pol is not None else lam),
         "scale": scale}
    if restarts > 0:
        d = refine_burn(problem, box, d, restarts=restarts, half_width=grid_half_width,
                        polish_iterations=max(polish_iterations, 1), polish_rounds=polish_rounds)
    return d


def refine_burn(problem: "BurnDesignProblem", box: Box, design: dict, *, restarts: int,
                candidates: dict | None = None, half_width: float = 0.02,
                polish_iterations: int = 15, polish_rounds: int = 4) -> dict:
    """Converge a design of :func:`design_burn` by restarts: first from each feasible
    ``candidates`` design (``{name: x}``, e.g. another problem's optimum) that is lower
    here, then while the :func:`star_grid` around the design finds a feasible neighbour
    with a lower objective, from that neighbour; each restart is a :func:`polish` (with
    the design's last multipliers) whose best point replaces the design when lower. At
    most ``restarts`` restarts in all: the objective never rises, and the design ends
    *confirmed* when its star grid finds no lower neighbour.

    Returns:
        ``design`` updated (``x``, ``objective``, ``multipliers``), with ``"grid"`` (the
        final star grid) and ``"restarts"``: one record per restart ``{"from",
        "start_objective", "objective", "polish_evaluations", "improved"}``.
    """
    d = dict(design)
    recs = list(d.get("restarts", []))
    try:  # compare on one program: the design's objective as the polish and the grid see it
        ev = evaluate_with_jacobian(problem, jnp.asarray(d["x"], float))[0]
        if bool(ev.success) and math.isfinite(float(ev.objective)):
            d["objective"] = float(ev.objective)
    except _SOLVE_ERRORS:
        pass

    def restart(name, x0, J0):
        x0 = _strictly_inside(box, x0)
        pol = polish(problem, box, x0, d["multipliers"], scale=d["scale"],
                     iterations=polish_iterations, rounds=polish_rounds)
        J = pol["objective_best"] if pol["feasible"] else J0
        better = J < d["objective"]
        recs.append({"from": name, "start_objective": float(J0), "objective": float(J),
                     "polish_evaluations": len(pol["history"]), "improved": bool(better)})
        if better:
            d.update(x=np.asarray(pol["x_best"] if pol["feasible"] else x0), objective=float(J),
                     multipliers=np.asarray(pol["multipliers"]), feasible=True)

    for name, x in (candidates or {}).items():
        if len(recs) >= restarts:
            break
        try:
            ev, _ = evaluate_with_jacobian(problem, jnp.asarray(x, float))
        except _SOLVE_ERRORS:
            continue
        J = float(ev.objective)
        if bool(ev.success) and float(jnp.max(ev.constraints)) <= 0 and J < d["objective"]:
            restart(name, x, J)
    g = star_grid(problem, box, d["x"], half_width)
    while not g["confirmed"] and g["centre_feasible"] and len(recs) < restarts:
        i = int(np.argmin(np.where(g["feasible"][1:], g["objective"][1:], np.inf))) + 1
        restart("grid_neighbour", g["x"][i], g["objective"][i])
        g = star_grid(problem, box, d["x"], half_width)
    d["grid"], d["restarts"] = g, recs
    return d


def star_grid(problem: BurnDesignProblem, box: Box, centre, half_width: float = 0.02,
              vmap: bool = False) -> dict:
    """The design and its ``2 n`` neighbours ``x +- w (upper - lower) e_i`` (clipped):
    *confirmed* when no feasible neighbour has a lower objective (a product grid, ``3^n``,
    is too large for ``n = 2 knots`` variables). ``vmap=False`` (default): evaluated one
    by one with the optimiser's own compiled value-and-Jacobian program (the numbers the
    optimum was chosen on, no new compilation); ``vmap=True``: one vmapped program."""
    c = np.asarray(centre, float)
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    X = [c]
    for i in range(c.size):
        for sgn in (-1.0, 1.0):
            x = c.copy()
            x[i] = np.clip(c[i] + sgn * half_width * (hi[i] - lo[i]), lo[i], hi[i])
            X.append(x)
    X = np.stack(X)
    if vmap:
        ev = _evaluate_batch(problem, jnp.asarray(X))
        obj, con, ok = (np.asarray(ev.objective), np.asarray(ev.constraints),
                        np.asarray(ev.success))
    else:
        obj, con, ok = [], [], []
        for x in X:
            try:
                e = evaluate_with_jacobian(problem, jnp.asarray(x))[0]
                obj.append(float(e.objective))
                con.append(np.asarray(e.constraints))
                ok.append(bool(e.success))
            except _SOLVE_ERRORS:  # a failed solve inside the Jacobian: a failed member
                obj.append(np.inf)
                con.append(np.full(3, np.inf))
                ok.append(False)
        obj, con, ok = np.array(obj), np.stack(con), np.array(ok)
    feas = ok & np.all(con <= 0, axis=1) & np.isfinite(obj)
    better = feas[1:] & (obj[1:] < obj[0] - 1e-9 * abs(obj[0]))
    return {"x": X, "objective": obj, "feasible": feas, "centre_objective": float(obj[0]),
            "centre_feasible": bool(feas[0]), "best_neighbour_objective":
            float(np.min(np.where(feas[1:], obj[1:], np.inf))),
            "confirmed": bool(feas[0]) and not bool(np.any(better)), "members": int(len(X)),
            "failed_members": int(np.sum(~ok)), "vmapped": vmap}
