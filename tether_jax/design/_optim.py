"""The optimisation machinery shared by the tow and deployment designs.

- :class:`Box`: bounds on the physical design variables, enforced by reparametrisation
  (``x = lo + (hi - lo) sigmoid(z)``, or the same on ``log x`` for variables that span
  decades), so the optimiser works on an unconstrained ``z``.
- :func:`soft_min`: a smooth lower bound of ``min(x)`` for the tension constraints.
- :func:`optimise`: Adam (optax) on an augmented Lagrangian of an objective ``J(x)`` and
  inequality constraints ``g(x) <= 0``; each step (merit, its gradient, the optax update
  and the multiplier update) is one ``eqx.filter_jit`` program.
- :func:`check_gradient`: autodiff against central finite differences.
- :func:`grid_search`: the design evaluated (``vmap``) on a product grid around a point.
- :func:`optimise_with_restarts`: :func:`optimise`, the grid around its best iterate, and
  a restart from the grid's best point while the grid finds a lower feasible one.
"""

import copy
import time
from collections.abc import Callable, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jaxtyping import Array, Bool, Float

from .._xla import options_jit


class Box(eqx.Module):
    """Bounds ``lower <= x <= upper`` on named design variables, by reparametrisation.

    Attributes:
        names: variable names (static).
        lower, upper: bounds in physical units, shape ``(vars,)``.
        log: per variable, whether the sigmoid acts on ``log x`` (static; needs
            ``lower > 0``).

    Example:
        >>> box = Box(("l1", "F"), [10.0, 0.1], [200.0, 3.0], (False, True))
        >>> x = box.to_physical(box.to_unconstrained(jnp.array([30.0, 2.0])))
        >>> [round(float(v), 6) for v in x]
        [30.0, 2.0]
    """

    names: tuple[str, ...] = eqx.field(static=True)
    lower: Float[Array, " vars"] = eqx.field(converter=lambda x: jnp.asarray(x, float))
    upper: Float[Array, " vars"] = eqx.field(converter=lambda x: jnp.asarray(x, float))
    log: tuple[bool, ...] = eqx.field(static=True)

    def __check_init__(self):
        n = len(self.names)
        if self.lower.shape != (n,) or self.upper.shape != (n,) or len(self.log) != n:
            raise ValueError(f"`lower`, `upper` and `log` need one entry per name {self.names}.")
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        if not np.all(lo < hi):
            raise ValueError(f"every lower bound must be < its upper bound, got {lo} and {hi}.")
        if any(lg and lv <= 0 for lg, lv in zip(self.log, lo, strict=True)):
            raise ValueError("log-scaled variables need a positive lower bound.")

    def _ends(self):
        lg = jnp.asarray(self.log)
        return (jnp.where(lg, jnp.log(jnp.where(lg, self.lower, 1.0)), self.lower),
                jnp.where(lg, jnp.log(jnp.where(lg, self.upper, 1.0)), self.upper), lg)

    def to_physical(self, z: Float[Array, " vars"]) -> Float[Array, " vars"]:
        """Physical design ``x`` (inside the bounds) from unconstrained ``z``."""
        a, b, lg = self._ends()
        s = a + (b - a) * jax.nn.sigmoid(z)
        return jnp.clip(jnp.where(lg, jnp.exp(s), s), self.lower, self.upper)

    def to_unconstrained(self, x: Float[Array, " vars"]) -> Float[Array, " vars"]:
        """Inverse of :meth:`to_physical`; ``x`` must lie strictly inside the bounds."""
        a, b, lg = self._ends()
        x = jnp.asarray(x, float)
        s = jnp.where(lg, jnp.log(jnp.where(lg, x, 1.0)), x)
        u = (s - a) / (b - a)
        return jnp.log(u) - jnp.log1p(-u)

    def clip(self, x: Float[Array, "... vars"]) -> Float[Array, "... vars"]:
        """``x`` clipped into the bounds."""
        return jnp.clip(x, self.lower, self.upper)

    def as_dict(self, x) -> dict[str, float]:
        """``{name: value}`` of a concrete design."""
        return {k: float(v) for k, v in zip(self.names, np.asarray(x), strict=True)}


def soft_min(x: Float[Array, " n"], scale: float | Float[Array, ""]) -> Float[Array, ""]:
    """Smooth lower bound of ``min(x)``: ``-scale * log(sum(exp(-x / scale)))``.

    It never exceeds ``min(x)`` and is within ``scale * log(n)`` of it, so a constraint
    ``soft_min(T) >= T_min`` is conservative.
    """
    x = jnp.ravel(x)
    return -scale * jax.nn.logsumexp(-x / scale)


class Evaluation(eqx.Module):
    """Objective and constraints of one design.

    Attributes:
        objective: the quantity minimised (dimensionless or as documented by the problem).
        constraints: ``g(x)``, shape ``(constraints,)``; feasible where all are ``<= 0``.
        success: every solve behind the evaluation reached its end.
    """

    objective: Float[Array, ""]
    constraints: Float[Array, " constraints"]
    success: Bool[Array, ""]


class _ALState(eqx.Module):
    multipliers: Float[Array, " constraints"]
    penalty: Float[Array, ""]
    count: Any


def _as_vector(ev: Evaluation) -> Float[Array, " outputs"]:
    return jnp.concatenate([ev.objective[None], ev.constraints])


def forward_twin(problem):
    """``problem`` (a frozen Equinox module with a static ``adjoint`` field) with
    ``adjoint="forward"``: the twin a problem's ``forward_mode()`` returns."""
    twin = copy.copy(problem)
    object.__setattr__(twin, "adjoint", "forward")  # a frozen module: set on the copy
    return twin


@options_jit
def evaluate_with_jacobian(evaluate, x: Float[Array, " vars"]):
    """``(evaluate(x), J)`` with ``J = d(objective, *constraints)/dx`` of shape
    ``(1 + constraints, vars)``: one compiled program, shared by the optimiser steps and
    the gradient check (so the check tests what the optimiser uses).

    By ``jax.jacrev``, or by ``jax.jacfwd`` when ``evaluate`` offers a forward-mode twin:
    a method ``forward_mode()`` returning the same problem with a solve that supports
    ``jax.jvp`` (or ``None`` when it has none). With a few design variables forward mode
    is the cheaper one (the tow design, 4 variables: 7.6x its forward evaluation against
    9.8x by ``jacrev`` in one run, and half the compile time; docs/performance.md)."""
    twin = getattr(evaluate, "forward_mode", None)
    twin = twin() if callable(twin) else None
    problem = evaluate if twin is None else twin

    def f(x):
        ev = problem(x)
        return _as_vector(ev), ev

    jac, ev = (jax.jacrev if twin is None else jax.jacfwd)(f, has_aux=True)(x)
    return ev, jac


@eqx.filter_jit
def _update(z, ev: Evaluation, jac, opt_state, al: _ALState, box, scale, optimiser,
            update_every):
    """The augmented-Lagrangian merit, its gradient in ``z`` (chain rule through
    ``box.to_physical``), the optax update and the multiplier update."""
    mu, lam = al.penalty, al.multipliers
    shifted = jnp.maximum(0.0, lam / mu + ev.constraints)
    merit = ev.objective / scale + 0.5 * mu * jnp.sum(shifted**2 - (lam / mu) ** 2)
    dmerit_dx = jac[0] / scale + (mu * shifted) @ jac[1:]
    _, pullback = jax.vjp(box.to_physical, z)
    (grad,) = pullback(dmerit_dx)
    grad = jnp.where(jnp.isfinite(grad), grad, 0.0)
    updates, opt_state = optimiser.update(grad, opt_state, z)
    z_new = optax.apply_updates(z, updates)
    count = al.count + 1
    new_lam = jnp.maximum(0.0, al.multipliers + al.penalty * ev.constraints)
    lam = jnp.where(count % update_every == 0, new_lam, al.multipliers)
    info = dict(merit=merit, objective=ev.objective, constraints=ev.constraints,
                success=ev.success, grad_norm=jnp.linalg.norm(grad), multipliers=al.multipliers)
    return z_new, opt_state, _ALState(lam, al.penalty, count), info


class OptimisationResult(eqx.Module):
    """Output of :func:`optimise` (NumPy arrays, one row per step).

    Attributes:
        names: design variable names.
        x0: start design, ``(vars,)``.
        x_best: best feasible iterate (lowest objective with every ``g <= tol``), or the
            last iterate when none is feasible.
        best_step: its step index.
        history: ``{"x": (steps, vars), "objective": (steps,), "constraints":
            (steps, constraints), "merit", "grad_norm", "multipliers", "success"}``; row
            ``k`` is evaluated at the design *before* update ``k``.
        feasible: whether ``x_best`` satisfied the constraints during the run.
    """

    names: tuple[str, ...] = eqx.field(static=True)
    x0: np.ndarray
    x_best: np.ndarray
    best_step: int = eqx.field(static=True)
    history: dict
    feasible: bool = eqx.field(static=True)


def optimise(
    evaluate: Callable[[Float[Array, " vars"]], Evaluation],
    box: Box,
    x0: Sequence[float] | Float[Array, " vars"],
    *,
    steps: int = 100,
    learning_rate: float = 0.05,
    penalty: float = 20.0,
    update_every: int = 10,
    objective_scale: float | None = None,
    feasibility_tol: float = 0.0,
    callback: Callable[[int, dict], None] | None = None,
) -> OptimisationResult:
    """Minimise ``evaluate(x).objective`` subject to ``evaluate(x).constraints <= 0``.

    Augmented Lagrangian (Powell-Hestenes-Rockafellar form for inequalities):
    ``J(x)/s + mu/2 sum(max(0, lam/mu + g)^2 - (lam/mu)^2)`` minimised by Adam over the
    unconstrained ``z`` of ``box``; the multipliers are updated ``lam <- max(0, lam + mu
    g)`` every ``update_every`` steps. Each step runs two compiled programs:
    :func:`evaluate_with_jacobian` (the solve and the Jacobian of objective and constraints,
    the same program the gradient check of :func:`design_report` uses) and a small one
    (merit, chain rule through the bounds, optax and multiplier updates).

    Args:
        evaluate: design ``x`` (physical units, inside ``box``) -> :class:`Evaluation`;
            must be differentiable and traceable.
        box: bounds (:class:`Box`).
        x0: start design, strictly inside the bounds.
        steps: optimiser steps.
        learning_rate: Adam step size in ``z``.
        penalty: ``mu`` (constraints should be scaled to O(1)).
        update_every: steps between multiplier updates.
        objective_scale: ``s``; default ``|J(x0)|``.
        feasibility_tol: constraint tolerance for the best-iterate selection.
        callback: called as ``callback(step, info)`` with the step's NumPy values.

    Returns:
        :class:`OptimisationResult`.
    """
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"`steps` must be a positive int, got {steps!r}.")
    x0 = jnp.asarray(x0, float)
    z = box.to_unconstrained(x0)
    if not bool(jnp.all(jnp.isfinite(z))):
        raise ValueError(f"`x0` = {np.asarray(x0)} must lie strictly inside the bounds "
                         f"[{np.asarray(box.lower)}, {np.asarray(box.upper)}].")
    if objective_scale is None:
        objective_scale = float(jnp.abs(evaluate_design(evaluate, x0).objective))
        objective_scale = objective_scale if objective_scale > 0 else 1.0
    optimiser = optax.adam(learning_rate)
    opt_state = optimiser.init(z)
    n_con = evaluate_shape(evaluate, x0)
    al = _ALState(jnp.zeros(n_con), jnp.asarray(float(penalty)), jnp.asarray(0))
    scale = jnp.asarray(objective_scale)
    rows: list[dict] = []
    for k in range(steps):
        x_k = np.asarray(box.to_physical(z))
        ev, jac = evaluate_with_jacobian(evaluate, jnp.asarray(x_k))
        z, opt_state, al, info = _update(z, ev, jac, opt_state, al, box, scale, optimiser,
                                         update_every)
        info = {key: np.asarray(v) for key, v in info.items()} | {"x": x_k}
        rows.append(info)
        if callback is not None:
            callback(k, info)
    history = {key: np.stack([r[key] for r in rows]) for key in rows[0]}
    ok = history["success"] & np.all(history["constraints"] <= feasibility_tol, axis=1)
    obj = np.where(ok, history["objective"], np.inf)
    feasible = bool(np.any(ok))
    best = int(np.argmin(obj)) if feasible else steps - 1
    return OptimisationResult(box.names, np.asarray(x0), history["x"][best], best, history,
                              feasible)


@options_jit
def evaluate_design(evaluate, x: Float[Array, " vars"]) -> Evaluation:
    """``evaluate(x)``, compiled once per problem structure (``evaluate`` is an Equinox
    module: its arrays are traced)."""
    return evaluate(x)


@options_jit
def _evaluate_batch(evaluate, X):
    return jax.vmap(evaluate)(X)


def evaluate_shape(evaluate, x0) -> int:
    """Number of constraints of ``evaluate`` (from an abstract evaluation, no solve)."""
    out = eqx.filter_eval_shape(evaluate, jnp.asarray(x0, float))
    return int(out.constraints.shape[0])


def check_gradient(
    fn: Callable[[Float[Array, " vars"]], Float[Array, "..."]],
    x: Float[Array, " vars"],
    rel_step: float = 1e-4,
) -> dict[str, Any]:
    """Jacobian of ``fn`` (scalar or 1-D output) by autodiff and by central differences.

    Args:
        fn: function of a design vector, returning a scalar or a ``(outputs,)`` array.
        x: the point.
        rel_step: finite-difference step ``h_i = rel_step * max(|x_i|, 1e-3)``.

    Returns:
        ``{"autodiff": (outputs, vars), "finite_difference": (outputs, vars),
        "rel_error": (outputs,)}`` with ``rel_error[k] = max_i |ad - fd| / max_i |fd|``
        for output ``k``, and ``"max_rel_error"``.
    """
    x = jnp.asarray(x, float)
    vec = lambda x: jnp.atleast_1d(fn(x))
    f = eqx.filter_jit(vec)
    ad = np.asarray(eqx.filter_jit(jax.jacrev(vec))(x))
    fd = np.zeros_like(ad)
    for i in range(x.shape[0]):
        h = rel_step * max(abs(float(x[i])), 1e-3)
        e = jnp.zeros_like(x).at[i].set(h)
        fd[:, i] = (np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2.0 * h)
    err = np.max(np.abs(ad - fd), axis=1) / np.maximum(np.max(np.abs(fd), axis=1), 1e-300)
    return {"autodiff": ad, "finite_difference": fd, "rel_error": err,
            "max_rel_error": float(np.max(err))}


def check_design_gradient(
    problem: Callable[[Float[Array, " vars"]], Evaluation],
    x: Float[Array, " vars"],
    rel_step: float = 1e-4,
) -> dict[str, Any]:
    """:func:`check_gradient` of ``(objective, *constraints)`` of ``problem`` through the
    compiled programs the optimiser itself uses (:func:`evaluate_with_jacobian` for the
    autodiff Jacobian, :func:`evaluate_design` for the central differences), so the check
    adds no compilation and tests exactly the gradient that drives the optimisation."""
    x = jnp.asarray(x, float)
    _, ad = evaluate_with_jacobian(problem, x)
    ad = np.asarray(ad)
    fd = np.zeros_like(ad)
    for i in range(x.shape[0]):
        h = rel_step * max(abs(float(x[i])), 1e-3)
        e = jnp.zeros_like(x).at[i].set(h)
        plus = np.asarray(_as_vector(evaluate_design(problem, x + e)))
        minus = np.asarray(_as_vector(evaluate_design(problem, x - e)))
        fd[:, i] = (plus - minus) / (2.0 * h)
    err = np.max(np.abs(ad - fd), axis=1) / np.maximum(np.max(np.abs(fd), axis=1), 1e-300)
    return {"autodiff": ad, "finite_difference": fd, "rel_error": err,
            "max_rel_error": float(np.max(err)), "rel_step": rel_step}


def objective_and_constraints(problem, x) -> Float[Array, " outputs"]:
    """``(objective, *constraints)`` of ``problem(x)`` as one vector (one solve)."""
    e = problem(x)
    return jnp.concatenate([e.objective[None], e.constraints])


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
