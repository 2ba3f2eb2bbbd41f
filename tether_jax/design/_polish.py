"""BFGS with multiplier updates on the augmented-Lagrangian merit (:func:`polish`): the
quasi-Newton phase that follows Adam when a design needs converging."""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._box import Box
from ._problem import _SOLVE_ERRORS, evaluate_with_jacobian


@eqx.filter_jit
def _dx_dz(box: Box, z):
    return jax.jacfwd(box.to_physical)(z)


def polish(problem, box: Box, x0, multipliers, *, scale: float, penalty: float = 20.0,
           iterations: int = 15, rounds: int = 4, first_step: float = 0.05,
           max_step: float = 0.5) -> dict:
    """The quasi-Newton phase after Adam (of :func:`~tether_jax.design.design_burn`):
    ``rounds`` of BFGS (``iterations`` each, Armijo backtracking) on the
    augmented-Lagrangian merit of :func:`tether_jax.design.optimise` (objective ``scale``,
    ``penalty`` ``mu``) in the unconstrained variables of ``box``, starting from
    ``multipliers``; after each round the multipliers are updated (``lam <- max(0, lam + mu
    g)``) and ``mu`` is raised 5x when the largest violation did not fall to a quarter (the
    method of multipliers). Steps are at most ``max_step`` long in the unconstrained
    variables; a trial whose solve fails is rejected (the line search backtracks).
    Every trial point is one call of the already compiled
    :func:`~tether_jax.design.evaluate_with_jacobian` (value and Jacobian): the polish
    adds one small compiled program (``_dx_dz``, the box map's derivative).

    Returns:
        ``{"x_best", "objective_best", "feasible", "history": [{"x", "objective",
        "constraints", "merit", "success"}, ...], "grad_norm", "multipliers"}``: the
        lowest-objective feasible point among those evaluated (``x0`` included), else
        ``x0``.
    """
    lam = np.asarray(multipliers, float)
    mu = float(penalty)
    hist = []
    z = np.asarray(box.to_unconstrained(jnp.asarray(x0, float)))
    viol_prev = np.inf
    for _round in range(rounds):
        merit = functools.partial(_merit, problem, box, lam=lam, mu=mu, scale=scale,
                                  history=hist)
        z, gr, g = _bfgs_round(merit, z, iterations, first_step, max_step)
        viol = float(np.max(np.maximum(g, 0.0)))
        lam = np.maximum(0.0, lam + mu * g)
        if viol > 0.25 * viol_prev:
            mu = min(5.0 * mu, 1e5)
        viol_prev = viol
    feas = [h for h in hist if h["success"] and np.all(h["constraints"] <= 0)]
    if feas:
        best = min(feas, key=lambda h: h["objective"])
    elif hist:
        best = hist[0]
    else:  # every trial solve failed: nothing evaluated, x0 stands
        best = {"x": np.asarray(x0, float), "objective": np.inf}
    return {"x_best": best["x"], "objective_best": best["objective"], "feasible": bool(feas),
            "history": hist, "grad_norm": float(np.linalg.norm(gr)), "multipliers": lam}


def _merit(problem, box: Box, z, *, lam, mu: float, scale: float, history: list):
    """``(merit, its gradient in z, g)`` of the unconstrained point ``z`` (the merit of
    :func:`tether_jax.design.optimise` with multipliers ``lam`` and penalty ``mu``), the
    point appended to ``history``; a failed solve or a non-finite merit gives merit
    ``inf`` (the line search rejects the point)."""
    x = box.to_physical(jnp.asarray(z))
    try:
        ev, jac = evaluate_with_jacobian(problem, x)
    except _SOLVE_ERRORS:
        # a failed solve inside the Jacobian (e.g. a degenerate event): reject the point
        return np.inf, np.zeros(z.size), np.full(len(lam), np.inf)
    g, jac = np.asarray(ev.constraints), np.asarray(jac)
    J = float(ev.objective)
    sh = np.maximum(0.0, lam / mu + g)
    m = J / scale + 0.5 * mu * float(np.sum(sh**2 - (lam / mu) ** 2))
    grad = (jac[0] / scale + (mu * sh) @ jac[1:]) @ np.asarray(_dx_dz(box, jnp.asarray(z)))
    ok = bool(ev.success) and np.isfinite(m) and np.all(np.isfinite(grad))
    history.append({"x": np.asarray(x), "objective": J, "constraints": g, "merit": m,
                    "success": bool(ev.success)})
    return (m if ok else np.inf), np.where(np.isfinite(grad), grad, 0.0), g


def _bfgs_round(merit, z, iterations: int, first_step: float, max_step: float):
    """Up to ``iterations`` BFGS steps from ``z`` on ``merit`` (``z -> (m, gradient, g)``),
    Armijo backtracking (6 trials, factor 0.3), steps at most ``max_step`` long, the first
    one ``first_step`` along the normalised gradient; stops at the first rejected line
    search. Returns ``(z, gradient, g)`` at the last accepted point."""

    def identity(gr):
        return np.eye(gr.size) * first_step / max(np.linalg.norm(gr), 1e-300)

    m, gr, g = merit(z)
    H, first = identity(gr), True
    for _ in range(iterations):
        d = -H @ gr
        if gr @ d >= 0:  # not a descent direction: restart from the scaled gradient
            H, first = identity(gr), True
            d = -H @ gr
        d *= min(1.0, max_step / max(np.linalg.norm(d), 1e-300))
        step, accepted = 1.0, False
        for _ in range(6):
            zt = z + step * d
            mt, gt, g_t = merit(zt)
            if mt <= m + 1e-4 * step * (gr @ d):
                accepted = True
                break
            step *= 0.3
        if not accepted:
            break
        sk, yk = zt - z, gt - gr
        z, m, gr, g = zt, mt, gt, g_t
        sy = sk @ yk
        if sy > 1e-12 * np.linalg.norm(sk) * np.linalg.norm(yk):
            if first:  # scale the identity before the first update (Shanno-Phua)
                H, first = np.eye(z.size) * sy / (yk @ yk), False
            rho = 1.0 / sy
            V = np.eye(z.size) - rho * np.outer(sk, yk)
            H = V @ H @ V.T + rho * np.outer(sk, sk)
    return z, gr, g
