"""The optimiser and the gradient checks.

- :func:`optimise`: Adam (optax) on an augmented Lagrangian of an objective ``J(x)`` and
  inequality constraints ``g(x) <= 0``; each step runs the problem's compiled
  value-and-Jacobian program and one small ``eqx.filter_jit`` program (merit, its
  gradient, the optax update and the multiplier update).
- :func:`check_gradient`: autodiff against central finite differences.
- :func:`check_design_gradient`: the same through the optimiser's own compiled programs.
"""

from collections.abc import Callable, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jaxtyping import Array, Float

from ._box import Box
from ._problem import (
    Evaluation,
    _as_vector,
    evaluate_design,
    evaluate_shape,
    evaluate_with_jacobian,
)


class _ALState(eqx.Module):
    multipliers: Float[Array, " constraints"]
    penalty: Float[Array, ""]
    count: Any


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
        evaluate: design ``x`` (physical units, inside ``box``) -> :class:`Evaluation`
            (an :class:`AbstractDesignProblem` or any callable); must be differentiable
            and traceable.
        box: bounds (:class:`Box`).
        x0: start design, strictly inside the bounds.
        steps: optimiser steps.
        learning_rate: Adam step size in ``z`` (a float or an optax schedule).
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


FD_AGREEMENT = 0.1
"""The largest relative disagreement of the central differences at ``h`` and ``4 h`` for
which :func:`check_design_gradient` counts its comparison as conclusive."""


def check_design_gradient(
    problem: Callable[[Float[Array, " vars"]], Evaluation],
    x: Float[Array, " vars"],
    rel_step: float = 1e-4,
) -> dict[str, Any]:
    """:func:`check_gradient` of ``(objective, *constraints)`` of ``problem`` through the
    compiled programs the optimiser itself uses (:func:`evaluate_with_jacobian` for the
    autodiff Jacobian, :func:`evaluate_design` for the central differences), so the check
    adds no compilation and tests exactly the gradient that drives the optimisation.

    The central differences are taken at the steps ``h`` and ``4 h``: where the two
    disagree by more than :data:`FD_AGREEMENT` (relative, an output's largest entry) the
    solver's noise or the function's kinks dominate them, and the check says nothing about
    the gradient: ``"conclusive"`` is then False (``"fd_disagreement"`` per output).
    """
    x = jnp.asarray(x, float)
    _, ad = evaluate_with_jacobian(problem, x)
    ad = np.asarray(ad)

    def central(scale):
        fd = np.zeros_like(ad)
        for i in range(x.shape[0]):
            h = scale * rel_step * max(abs(float(x[i])), 1e-3)
            e = jnp.zeros_like(x).at[i].set(h)
            plus = np.asarray(_as_vector(evaluate_design(problem, x + e)))
            minus = np.asarray(_as_vector(evaluate_design(problem, x - e)))
            fd[:, i] = (plus - minus) / (2.0 * h)
        return fd

    fd, fd4 = central(1.0), central(4.0)
    scale = np.maximum(np.max(np.abs(fd), axis=1), 1e-300)
    err = np.max(np.abs(ad - fd), axis=1) / scale
    spread = np.max(np.abs(fd - fd4), axis=1) / scale
    return {"autodiff": ad, "finite_difference": fd, "rel_error": err,
            "max_rel_error": float(np.max(err)), "rel_step": rel_step,
            "fd_disagreement": spread, "conclusive": bool(np.all(spread <= FD_AGREEMENT))}
