"""The burn report: the classical shapers and the gradient-designed burn on one scenario
(:func:`burn_setup`, :func:`burn_report`)."""

import math

import jax.numpy as jnp
import jax.random as jr
import numpy as np

from ...tow import TowParams
from ...tow.spatial import TetherLine
from .._optimise import check_design_gradient
from .._problem import _SOLVE_ERRORS, evaluate_with_jacobian
from ._design import design_burn, refine_burn, star_grid
from ._objective import ANGLE_SCALE, OBJECTIVE_DEFINITION, burn_end
from ._problem import BurnDesignProblem
from ._scenario import BurnScenario, evaluate_profile, fuel_fill_sample, sample_statistics
from ._shapers import classical_profiles
from ._starts import start_candidates


def _design_record(d: dict) -> dict:
    res, pol = d["adam"], d["polish"]
    out = {"start": d["start"], "start_objectives": d["start_objectives"],
           "feasible": d["feasible"], "adam_error": d["adam_error"]}
    if res is not None:
        out |= {"adam_steps": int(len(res.history["objective"])), "step": res.best_step,
                "adam_best_objective": float(res.history["objective"][res.best_step]),
                "history_objective": [float(v) for v in res.history["objective"]]}
    if pol is not None:
        out["polish"] = {"evaluations": len(pol["history"]), "objective": pol["objective_best"],
                         "used": d["from_polish"], "final_grad_norm": pol["grad_norm"]}
    if "restarts" in d:
        out["restarts"] = d["restarts"]
    if "grid" in d:
        out["grid"] = _grid_record(d["grid"])
    return out


def _grid_record(g: dict) -> dict:
    return {k: g[k] for k in ("members", "centre_objective", "best_neighbour_objective",
                              "confirmed", "failed_members", "vmapped")}


def _entry(scenario, name, profile, stats=None) -> dict:
    m = evaluate_profile(scenario, profile)
    e = {"name": name, "thrust_profile": profile.as_dict(), "objective": m["objective"],
         "min_tension": m["min_tension"], "min_tug_debris_distance": m["min_tug_debris_distance"],
         "closing_speed": m["closing_speed"], "burn_time": m["burn_end"],
         "coast_window": [m["burn_end"] + float(scenario.coast_gap),
                          m["burn_end"] + float(scenario.coast_gap + scenario.coast_horizon)],
         "success": m["success"]}
    if stats is not None:
        e["fresh_sample_mean"], e["fresh_sample_worst"] = stats["mean"], stats["worst"]
        e["fresh_sample_worst_min_tension"] = stats["worst_min_tension"]
        e["fresh_sample_worst_min_tug_debris_distance"] = stats["worst_min_tug_debris_distance"]
        e["fresh_sample_failed"] = stats["failed"]
        e["fresh_sample_retried_alone"] = stats["retried_alone"]
    return e


def burn_setup(delta_v: float, *, F_max: float = 10.0, coast_horizon: float = 100.0,
               coast_gap: float = 10.0, params: TowParams | None = None,
               line: TetherLine | None = None, shaper_ramp: float = 0.2,
               **kwargs) -> tuple[BurnScenario, dict]:
    """The scenario whose burn-time cap ``max_burn_time`` is 10 s after the longest
    classical burn (on a whole second), each profile's coast window ``coast_gap`` after
    its own burn end and ``coast_horizon`` long, 1 s saves to the common ``t_end``, and
    the classical profiles (:func:`tether_jax.design.classical_profiles`).
    ``kwargs``: the other :class:`BurnScenario` fields."""
    base = BurnScenario(params, line, delta_v=delta_v, F_max=F_max, coast_gap=coast_gap,
                        coast_horizon=coast_horizon, **kwargs)
    cl = classical_profiles(base.params, base.line, delta_v, F_max, ramp=shaper_ramp)
    end = max(float(burn_end(p)) for p in cl["profiles"].values())
    sc = BurnScenario(base.params, base.line, delta_v=delta_v, F_max=F_max,
                      max_burn_time=float(math.ceil(end + 10.0)), coast_gap=coast_gap,
                      coast_horizon=coast_horizon, **kwargs)
    return sc, cl


def burn_report(scenario: BurnScenario, classical: dict, *, knots: int = 4, steps: int = 60,
                learning_rate: float = 0.05, polish_iterations: int = 15, robust: int = 0,
                seed: int = 0, validation_members: int = 8, check: bool = True,
                grid: bool = True, restarts: int = 3, callback=None) -> dict:
    """Classical shapers and the gradient-designed burn on one scenario.

    The shapers (``classical``, from :func:`burn_setup`) and the nominal optimum of
    :class:`BurnDesignProblem` (:func:`design_burn`: the best of
    :func:`start_candidates`, Adam with a decaying step on the augmented Lagrangian of
    :func:`tether_jax.design.optimise`, BFGS :func:`~tether_jax.design.polish`), each
    re-simulated (:func:`evaluate_profile`); with ``robust >= 2`` also the robust optimum
    over ``robust`` fuel members (mass and fill, :func:`fuel_fill_sample` with ``seed``),
    started from the best of the nominal optimum and the start candidates, and every
    profile's mean / worst objective over ``validation_members`` fresh members.
    ``check``: autodiff vs central differences of ``(objective, constraints)`` at the
    start; ``grid``: :func:`star_grid` around each optimum, with at most ``restarts``
    restarts of :func:`refine_burn` from a lower neighbour per design, and for the
    nominal design once more from the robust optimum when that is lower on the nominal
    fuel (``optimum["robust_optimum_objective"]``; at most ``restarts`` more).

    Returns:
        the JSON-able dict of ``tether-jax optimise tow --manoeuvre burn --json`` (with
        ``robust >= 2``, ``problem`` lists the fresh members: ``fresh_m3`` [kg],
        ``fresh_l3`` [m]).
    """
    key = jr.key(seed)
    fresh = fuel_fill_sample(validation_members, key=jr.fold_in(key, 1)) if robust >= 2 else None

    def stats(p):
        return sample_statistics(scenario, p, *fresh) if fresh is not None else None

    shaper_rows = [_entry(scenario, k, p, stats(p)) for k, p in classical["profiles"].items()]
    problem = BurnDesignProblem(scenario, knots)
    box = problem.box
    starts = start_candidates(scenario, knots, _longitudinal_period(classical))
    rep = {"objective_definition": OBJECTIVE_DEFINITION, "shapers": shaper_rows}
    if check:
        rep["gradient_check"] = _gradient_check_record(problem, starts["trapezoid"])
    n_restarts = restarts if grid else 0
    kw = dict(steps=steps, learning_rate=learning_rate, polish_iterations=polish_iterations,
              restarts=n_restarts)
    d = _design_with_grid(problem, box, starts, grid, callback=callback, **kw)
    if robust >= 2:
        m3, l3 = fuel_fill_sample(robust, key=key)
        rob = BurnDesignProblem(scenario, knots, m3, l3)
        xr0 = np.clip(d["x"], np.asarray(box.lower) + 1e-3, np.asarray(box.upper) - 1e-3)
        dr = _design_with_grid(rob, box, {"nominal_optimum": xr0} | starts, grid, **kw)
        J_rob = _nominal_objective(problem, dr["x"])
        if grid and J_rob < d["objective"]:  # restart the nominal design there
            d = refine_burn(problem, box, d, restarts=len(d.get("restarts", [])) + max(
                n_restarts, 1), candidates={"robust_optimum": dr["x"]},
                polish_iterations=max(polish_iterations, 1))
    rep["optimum"] = _design_entry(scenario, "optimum", problem, d, stats)
    if robust >= 2:
        rep["optimum"]["robust_optimum_objective"] = J_rob
        rep["robust"] = _design_entry(scenario, "robust", rob, dr, stats, {
            "members": robust, "fuel_m3": [float(v) for v in m3],
            "fuel_l3": [float(v) for v in l3]})
    rep["modes"] = {"longitudinal": classical["longitudinal"], "swing": classical["swing"]}
    rep["problem"] = _problem_record(scenario, knots=knots, steps=steps,
                                     polish_iterations=polish_iterations, restarts=n_restarts,
                                     robust=robust, seed=seed,
                                     validation_members=validation_members, fresh=fresh)
    rep["simulate_args"] = scenario.simulate_args()
    return rep


def _longitudinal_period(classical: dict) -> float:
    """The damped period [s] of the longitudinal mode of :func:`burn_setup`'s modes."""
    lon = classical["longitudinal"]
    return 2 * math.pi / (lon["omega"] * math.sqrt(1 - lon["zeta"] ** 2))


def _gradient_check_record(problem: BurnDesignProblem, x) -> dict:
    """Autodiff vs central differences (relative step 1e-4) of ``(objective,
    constraints)`` at ``x``, the relative error per output."""
    gc = check_design_gradient(problem, jnp.asarray(x), 1e-4)
    return {"max_rel_error": gc["max_rel_error"], "conclusive": gc["conclusive"],
            "rel_error": [float(v) for v in gc["rel_error"]],
            "outputs": ["objective", "tension", "distance", "burn_end"]}


def _design_with_grid(problem: BurnDesignProblem, box, starts: dict, grid: bool,
                      **design_kw) -> dict:
    """:func:`design_burn`, with the :func:`star_grid` around its optimum when ``grid``
    and the design ran none."""
    d = design_burn(problem, box, starts, **design_kw)
    if grid and "grid" not in d:
        d["grid"] = star_grid(problem, box, d["x"])
    return d


def _nominal_objective(problem: BurnDesignProblem, x) -> float:
    """The objective of design ``x`` in ``problem``'s value-and-Jacobian program (the one
    the polish and the grid compare on); ``inf`` when its solve fails."""
    try:
        ev = evaluate_with_jacobian(problem, jnp.asarray(x))[0]
        return float(ev.objective) if bool(ev.success) else math.inf
    except _SOLVE_ERRORS:
        return math.inf


def _design_entry(scenario: BurnScenario, name: str, problem: BurnDesignProblem, d: dict,
                  stats, extra: dict | None = None) -> dict:
    """The report entry of the design ``d`` of ``problem``: its profile re-simulated
    (:func:`_entry`, ``stats``: the fresh-sample statistics of a profile or ``None``), the
    design by name, ``extra``, and the optimisation record."""
    prof = problem.profile(jnp.asarray(d["x"]))
    return (_entry(scenario, name, prof, stats(prof)) | {"x": problem.box.as_dict(d["x"])}
            | (extra or {}) | _design_record(d))


def _problem_record(scenario: BurnScenario, *, knots: int, steps: int, polish_iterations: int,
                    restarts: int, robust: int, seed: int, validation_members: int,
                    fresh) -> dict:
    """The report's ``problem``: the scenario's numbers (SI) and the design settings; with a
    fresh sample ``fresh = (m3, l3)`` its members."""
    out = {"delta_v": float(scenario.delta_v), "F_max": float(scenario.F_max),
           "impulse": float(scenario.impulse),
           "min_tension": float(scenario.min_tension),
           "thrusting_threshold": float(scenario.thrust_threshold),
           "min_distance": float(scenario.min_distance),
           "max_burn_time": float(scenario.max_burn_time),
           "coast_gap": float(scenario.coast_gap),
           "coast_horizon": float(scenario.coast_horizon),
           "t_end": float(scenario.t_end),
           "stretch_scale": float(scenario.stretch_scale),
           "speed_scale": float(scenario.speed_scale), "angle_scale": ANGLE_SCALE,
           "knots": knots, "steps": steps, "polish_iterations": polish_iterations,
           "restarts": restarts, "robust": robust, "seed": seed,
           "validation_members": validation_members if robust >= 2 else 0}
    if fresh is not None:
        out |= {"fresh_m3": [float(v) for v in fresh[0]],
                "fresh_l3": [float(v) for v in fresh[1]]}
    return out
