"""Reports of the deployment designs: the two-body design (:func:`deploy_report`) and the
chain-aware design on the N-mass chain with bead insertion and drag
(:func:`chain_deploy_report`), each optimum re-simulated with the paper's sharp law as
``tether-jax deploy`` runs it (:func:`resimulate`, :func:`chain_metrics`), so that
``tether-jax deploy --params`` reproduces the reported numbers.
"""

import math
import time

import jax.numpy as jnp
import numpy as np

from ... import tether as tt
from .._optimise import check_design_gradient, optimise
from .._problem import evaluate_design
from .._report import design_report
from .._search import optimise_with_restarts
from ._laws import (
    SCENARIOS,
    default_deploy_box,
    default_tension_box,
    law_from_design,
    paper_deploy_design,
    paper_tension_design,
    tension_law_from_design,
)
from ._problem import (
    DeployDesignProblem,
    deployment_summary,
    design_environment,
    run_design,
    verify_deployment,
)


def deploy_report(
    *,
    scenario: str = "1",
    steps: int = 300,
    min_tension: float = 0.02,
    window: float = 5400.0,
    learning_rate: float = 0.05,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    verify_n_max: int = 10,
    check: bool = True,
    x0=None,
    grid_vmap: bool = True,
    grid_restarts: int = 1,
    rel_step: float = 1e-3,
    callback=None,
) -> dict:
    """Optimise the scenario-1 (default) or scenario-2 law on the two-body model and
    record everything.

    See :func:`tether_jax.design.design_report`; the start is the paper's law of the
    scenario unless ``x0`` is given (a design vector; :func:`design_from_params` makes one
    of a law's ``--params`` keys; bounds :func:`default_deploy_box`,
    :func:`default_tension_box`). ``grid_restarts``: restarts of the optimiser from a
    lower feasible grid point (:func:`tether_jax.design.optimise_with_restarts`).
    Extras: ``laws`` (the law's parameters and stage times
    ``t1..t4`` [s] of the baseline and the optimum; scenario 2's from the two-body run's
    stage-1 event), ``two_body`` (:func:`deployment_summary` of both) and, when
    ``verify_n_max >= 3``, ``n_mass`` (the same on the ``verify_n_max``-point chain with
    bead insertion) and ``with_drag`` (two-body, the atmosphere on). ``grid_vmap``: as
    :func:`tether_jax.design.grid_search` (default: one vmapped program; ``False``: one
    by one, no extra compilation).
    ``rel_step``: finite-difference step of the gradient check (relative). With adaptive
    steps the objective is smooth only to about ``1e-5`` relative at rtol 1e-8 (step-size
    jitter), so smaller steps measure that noise, not the gradient (docs/design.md).

    Returns:
        a JSON-able dict (NumPy arrays) with the problem settings under ``"problem"``.

    Raises:
        ValueError: unknown ``scenario``.
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")
    base = paper_deploy_design() if scenario == "1" else paper_tension_design()
    x0 = base if x0 is None else np.asarray(x0, float)
    problem = DeployDesignProblem(min_tension=min_tension, window=window, scenario=scenario)
    rep = design_report(problem, problem.box, x0, base, steps=steps, learning_rate=learning_rate,
                        grid_points=grid_points, grid_half_width=grid_half_width, check=check,
                        grid_vmap=grid_vmap, grid_restarts=grid_restarts, rel_step=rel_step,
                        callback=callback)
    rep["laws"], rep["two_body"], rep["n_mass"], rep["with_drag"] = {}, {}, {}, {}
    drag_problem = DeployDesignProblem(min_tension=min_tension, window=window,
                                       environment=design_environment(drag=True),
                                       scenario=scenario)
    for name in ("baseline", "optimum"):
        x = jnp.asarray(rep[name]["x"])
        rep["two_body"][name] = deployment_summary(run_design(problem, x, 2))
        if scenario == "1":
            law = law_from_design(x)
            keys, phase = ("v0", "w0", "v1", "w1", "l0", "l2", "l4"), law.initial_phase()
        else:
            law = tension_law_from_design(x)
            keys = ("tension", "v0", "v1", "w1", "l0", "l2", "l4")
            phase = tt.LawPhase(rep["two_body"][name]["t1"], rep["two_body"][name]["l1"])
        rep["laws"][name] = {k: float(getattr(law, k)) for k in keys}
        rep["laws"][name]["stage_times_s"] = np.asarray(law.stage_times(phase))
        rep["with_drag"][name] = deployment_summary(run_design(drag_problem, x, 2))
        if verify_n_max >= 3:
            rep["n_mass"][name] = verify_deployment(problem, x, verify_n_max)
    rep["problem"] = {"scenario": scenario,
                      "objective": "time-mean of phi^2 over [t4, t4 + window] [rad^2]",
                      "window_s": window, "min_tension_N": min_tension,
                      "two_body_n_max": 2, "verify_n_max": verify_n_max,
                      "environment": "J2 gravity, no drag (with_drag: exponential "
                                     "atmosphere 7.248e-11 kg/m^3 at 250 km, H = 45.546 km)",
                      "smoothing_s": float(problem.smoothing), "rtol": problem.rtol}
    if scenario == "2":
        rep["problem"]["stage1_horizon_s"] = float(problem.stage1_horizon)
    return rep


KINEMATIC_PARAM_KEYS = ("v0", "w0", "v1", "w1", "l0", "l2", "l4")
"""``tether-jax deploy --params`` keys of a scenario-1 law."""

TENSION_PARAM_KEYS = ("T0", "v0_scenario2", "v1", "w1", "l0", "l2", "l4")
"""``tether-jax deploy --params`` keys of a scenario-2 law."""


def law_params(scenario: str, x) -> dict[str, float]:
    """The paper (sharp) law of design ``x`` as ``tether-jax deploy --params`` keys (SI)."""
    x = jnp.asarray(x, float)
    if scenario == "1":
        law = law_from_design(x)
        return {k: float(getattr(law, k)) for k in KINEMATIC_PARAM_KEYS}
    law = tension_law_from_design(x)
    out = {"T0": float(law.tension), "v0_scenario2": float(law.v0)}
    return out | {k: float(getattr(law, k)) for k in TENSION_PARAM_KEYS[2:]}


_FIXED_KEYS = {"1": {"l0": 1.0, "l2": 3000.0, "l4": 31000.0},
               "2": {"l0": 1.0, "v0_scenario2": 1.0, "v1": 1.0, "l2": 3000.0, "l4": 31000.0}}

_DESIGN_FORMULAS = {"v0": "v0", "cruise_ratio": "v1/v0",
                    "stage1_fraction": "(l1 - l0)/(l2 - l0), l1 = l0 + (v1^2 - v0^2)/(2 w0)",
                    "brake_fraction": "v1^2/(-2 w1)/(l4 - l2)", "T0": "T0"}


def design_from_params(scenario: str, params: dict) -> np.ndarray:
    """The design vector of a law given as :func:`law_params` keys (the inverse of
    :func:`law_params`; ``tether-jax optimise deploy --x0 FILE``), checked.

    Keys left out take the paper's law of the scenario (as ``tether-jax deploy --params``
    does). The design fixes ``l0 = 1``, ``l2 = 3000``, ``l4 = 31000`` m (scenario 2 also
    ``v0_scenario2 = v1 = 1`` m/s): those keys may be given only with these values (to
    1e-9 relative). The design must lie strictly inside the scenario's box
    (:func:`default_deploy_box`, :func:`default_tension_box`).

    Raises:
        ValueError: an unknown key, a value that is not a finite number, a fixed key with
            another value, ``w0 >= 0``, ``w1 >= 0``, ``v0 <= 0`` or ``T0 <= 0``, or a design
            variable outside its box (the message names the key or the variable, its
            formula in the law's keys and the allowed range).
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")
    keys = KINEMATIC_PARAM_KEYS if scenario == "1" else TENSION_PARAM_KEYS
    for k, v in params.items():
        if k not in keys:
            raise ValueError(f"unknown key {k!r} for a scenario-{scenario} law (allowed: "
                             f"{', '.join(keys)})")
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{k} must be a finite number, got {v!r}")
    p = law_params(scenario, paper_deploy_design() if scenario == "1"
                   else paper_tension_design()) | {k: float(v) for k, v in params.items()}
    for k, fixed in _FIXED_KEYS[scenario].items():
        if abs(p[k] - fixed) > 1e-9 * abs(fixed):
            raise ValueError(f"{k} must be {fixed:g} (the design fixes it), got {p[k]!r}")
    for k, sign in (("v0", 1.0), ("w0", -1.0), ("w1", -1.0), ("T0", 1.0)):
        if k in p and not sign * p[k] > 0:
            raise ValueError(f"{k} must be {'> 0' if sign > 0 else '< 0'}, got {p[k]!r}")
    if scenario == "1":
        v0, w0, v1, w1 = p["v0"], p["w0"], p["v1"], p["w1"]
        l0, l2, l4 = p["l0"], p["l2"], p["l4"]
        x = np.array([v0, v1 / v0, (v1 * v1 - v0 * v0) / (2.0 * w0) / (l2 - l0),
                      v1 * v1 / (-2.0 * w1) / (l4 - l2)])
        box = default_deploy_box()
    else:
        x = np.array([p["T0"], p["v1"] ** 2 / (-2.0 * p["w1"]) / (p["l4"] - p["l2"])])
        box = default_tension_box()
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    for name, v, a, b in zip(box.names, x, lo, hi, strict=True):
        if not a < v < b:
            formula = "" if _DESIGN_FORMULAS[name] == name else f" = {_DESIGN_FORMULAS[name]}"
            raise ValueError(f"design variable {name}{formula} = {v:.6g} must lie strictly "
                             f"inside ({a:g}, {b:g})")
    return x


def sharp_law(scenario: str, params: dict) -> tt.AbstractDeploymentLaw:
    """The :class:`tether_jax.tether.KinematicLaw` / :class:`~tether_jax.tether.TensionLaw`
    of :func:`law_params` keys, as ``tether-jax deploy`` builds it."""
    if scenario == "1":
        return tt.KinematicLaw(**{k: params[k] for k in KINEMATIC_PARAM_KEYS})
    return tt.TensionLaw(tension=params["T0"], v0=params["v0_scenario2"],
                         **{k: params[k] for k in TENSION_PARAM_KEYS[2:]})


def chain_metrics(series: dict) -> dict[str, float]:
    """The reported numbers of a deployment from its ``tether-jax deploy --json`` series.

    ``series`` needs ``t`` [s], ``phi`` [rad], ``d`` [m], ``min_tension`` [N] (the
    minimum over every accepted step and the output grid), ``stage_times`` (``t1..t4``
    [s]) and ``length`` [m]. Returns ``libration_rms`` (square root of the trapezoidal
    time-mean of ``phi^2`` over the outputs with ``t >= t4``) and ``libration_max`` [rad],
    ``bending_rms`` (the same of ``4 d / l``, ``l`` the final length) [rad], ``d_max``
    (largest ``d`` for ``t >= t4``) [m], ``T_min`` [N], ``t4`` [s].
    """
    t = np.asarray(series["t"], float)
    t4 = float(series["stage_times"][3])
    post = t >= t4
    if np.count_nonzero(post) < 2:
        raise ValueError(f"the series must extend past t4 = {t4:g} s by two outputs at least.")
    tp = t[post]

    def mean(v):
        v = np.asarray(v, float)[post]
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(tp)) / (tp[-1] - tp[0]))

    phi, d = np.asarray(series["phi"], float), np.asarray(series["d"], float)
    l_end = float(np.asarray(series["length"], float)[-1])
    return {"libration_rms": math.sqrt(mean(phi**2)),
            "libration_max": float(np.max(np.abs(phi[post]))),
            "bending_rms": math.sqrt(mean((4.0 * d / l_end) ** 2)),
            "d_max": float(np.max(d[post])), "T_min": float(series["min_tension"]), "t4": t4}


def resimulate(scenario: str, params: dict, n_max: int, t_end: float, n_out: int, *,
               rtol: float = 1e-10, atol: float = 1e-9, environment=None) -> dict:
    """Deploy the sharp law of ``params`` as ``tether-jax deploy --scenario S --n-max N
    --t-end T --n-out K --rtol R --atol A --params FILE`` does (its defaults otherwise: J2
    gravity, the exponential atmosphere, the paper's system and orbit) and return
    :func:`chain_metrics` of the run.

    Returns:
        :func:`chain_metrics` plus ``success`` and ``insertion_times`` [s].
    """
    law = sharp_law(scenario, params)
    env = design_environment(drag=True) if environment is None else environment
    model, y0 = tt.paper_deployment(scenario, n_max, environment=env, law=law)
    res = tt.deploy(model, y0, jnp.linspace(0.0, t_end, n_out), rtol=rtol, atol=atol,
                    throw=False)
    diag = tt.chain_diagnostics(model, res)
    stage = np.asarray(law.stage_times(res.phase))
    series = {"t": diag.t, "phi": diag.phi, "d": diag.d, "length": diag.length,
              "stage_times": stage,
              "min_tension": min(float(res.min_tension), float(np.min(diag.tension_min)))}
    ins = np.asarray(res.insertion_times)
    return chain_metrics(series) | {"success": bool(res.success),
                                    "insertion_times": ins[np.isfinite(ins)]}


def chain_problem(*, scenario: str = "1", n_max: int = 10, min_tension: float = 0.02,
                  window: float = 5400.0, bending_weight: float = 1.0,
                  inflation_width: float = 20.0, **kw) -> DeployDesignProblem:
    """The chain-aware deployment problem: ``n_max``-point chain with bead insertion, J2
    and the exponential atmosphere, the capsule's inflation smoothed over
    ``inflation_width`` [m], objective libration + ``bending_weight`` x bending
    (:class:`DeployDesignProblem`); ``kw`` go to it (grids, tolerances)."""
    if not isinstance(n_max, int) or n_max < 3:
        raise ValueError(f"`n_max` must be an int >= 3 for the chain design, got {n_max!r}.")
    return DeployDesignProblem(scenario=scenario, n_max=n_max, min_tension=min_tension,
                               window=window, environment=design_environment(drag=True),
                               bending_weight=bending_weight, inflation_width=inflation_width,
                               **kw)


def chain_deploy_report(
    *,
    scenario: str = "1",
    n_max: int = 10,
    steps: int = 300,
    two_body_steps: int = 300,
    two_body_x=None,
    x0=None,
    problem: DeployDesignProblem | None = None,
    min_tension: float = 0.02,
    tension_margin: float = 0.05,
    window: float = 5400.0,
    bending_weight: float = 1.0,
    learning_rate: float = 0.05,
    check: bool = True,
    rel_step: float = 1e-3,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    grid_vmap: bool = False,
    grid_restarts: int = 1,
    resim_rtol: float = 1e-10,
    resim_atol: float = 1e-9,
    resim_dt: float | None = None,
    callback=None,
) -> dict:
    """Optimise the scenario-1 or -2 law on the N-mass chain (:func:`chain_problem`) and
    compare it with the two-body optimum re-simulated on the same chain.

    The two-body optimum is ``two_body_x`` or, when ``None``, the best feasible iterate of
    ``two_body_steps`` Adam steps on the two-body problem of :func:`deploy_report` (no
    drag, the design floor, from the paper's law; run even when ``x0`` is given: it is
    the comparison). The chain design starts from it, or from ``x0`` (a design vector,
    :func:`design_from_params` of a law's keys), and is restarted up to
    ``grid_restarts`` times from a lower feasible point of the grid around its optimum
    (:func:`tether_jax.design.optimise_with_restarts`; each restart ``steps`` steps; the
    record per run under ``restarts``). Reported for the baseline (the
    paper's law), the two-body optimum and the chain optimum: the design vector, the law as
    ``tether-jax deploy --params`` keys (``params``), the chain objective and constraint,
    :func:`deployment_summary` on the design model, and :func:`resimulate` with the sharp
    law (``libration_rms``, ``bending_rms``, ``d_max``, ``T_min``) together with the
    ``tether-jax deploy`` arguments that reproduce it (``deploy_args``, the params file
    named ``PARAMS.json``). ``grid_points = 0`` skips the grid search.

    The design model smooths the law's jumps and the inflation, and its tension minimum
    sits about 3 % above the sharp law's at N = 10 (which then falls 2.5 % below
    ``min_tension`` without a margin, see docs/design.md): the design
    is held to a floor ``min_tension (1 + tension_margin)`` and each re-simulated design
    is checked against ``min_tension`` itself (``meets_min_tension``; ``sharp_feasible``
    for the optimum).

    Args:
        min_tension: the threshold ``T_min`` [N] of the sharp-law re-simulations.
        tension_margin: relative margin of the design floor over ``min_tension`` (>= 0);
            used when ``problem`` is ``None``.
        problem: the chain problem (default :func:`chain_problem` with ``scenario``,
            ``n_max``, floor ``min_tension (1 + tension_margin)``, ``window``,
            ``bending_weight``).
        resim_dt: output spacing of the re-simulation [s] (default ``window / 100``).

    Returns:
        a JSON-able dict (NumPy arrays).
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")
    base = paper_deploy_design() if scenario == "1" else paper_tension_design()
    if not tension_margin >= 0:
        raise ValueError(f"`tension_margin` must be >= 0, got {tension_margin}.")
    if problem is None:
        problem = chain_problem(scenario=scenario, n_max=n_max,
                                min_tension=min_tension * (1.0 + tension_margin),
                                window=window, bending_weight=bending_weight)
    if problem.n_max < 3 or problem.scenario != scenario:
        raise ValueError(f"`problem` must be a scenario-{scenario} chain problem "
                         f"(n_max >= 3), got scenario {problem.scenario}, n_max {problem.n_max}.")
    box = problem.box
    two_body = None
    if two_body_x is None:
        two_body_x, two_body = _two_body_optimum(problem, base, two_body_steps, learning_rate)
    two_body_x = np.asarray(two_body_x, float)
    x0 = two_body_x if x0 is None else np.asarray(x0, float)
    gc = check_design_gradient(problem, jnp.asarray(x0), rel_step) if check else None
    opt_run = optimise_with_restarts(problem, box, x0, steps=steps, restarts=grid_restarts,
                                     grid_points=grid_points, grid_half_width=grid_half_width,
                                     grid_vmap=grid_vmap, learning_rate=learning_rate,
                                     callback=callback)
    dt = float(problem.window) / 100.0 if resim_dt is None else float(resim_dt)
    designs = {"baseline": base, "two_body_optimum": two_body_x, "optimum": opt_run["x_best"]}
    entries, n_out = _chain_entries(problem, designs, dt, min_tension=min_tension,
                                    rtol=resim_rtol, atol=resim_atol)
    base_e, tb_e, opt_e = (entries[k] for k in designs)
    return {
        "names": box.names,
        "bounds": {"lower": np.asarray(box.lower), "upper": np.asarray(box.upper)},
        "baseline": base_e, "two_body_optimum": tb_e | ({"run": two_body} if two_body else {}),
        "start": {"x": x0},
        "optimum": opt_e | {"step": opt_run["best_step"], "restart": opt_run["best_restart"]},
        "improvement": base_e["objective"] / opt_e["objective"],
        "improvement_over_two_body": tb_e["objective"] / opt_e["objective"],
        "feasible": opt_run["feasible"], "sharp_feasible": opt_e["meets_min_tension"],
        "gradient_check": gc, "history": opt_run["history"], "grid": opt_run["grid"],
        "restarts": opt_run["restarts"],
        "problem": _chain_problem_record(problem, min_tension=min_tension, n_out=n_out,
                                         rtol=resim_rtol, atol=resim_atol),
    }


def _two_body_optimum(problem: DeployDesignProblem, base, steps: int,
                      learning_rate: float) -> tuple[np.ndarray, dict]:
    """The best feasible iterate of ``steps`` Adam steps from ``base`` on the two-body
    problem of :func:`deploy_report` (no drag) with ``problem``'s tension floor and window,
    and its record (``steps``, ``best_step``, ``feasible``, ``objective``, ``wall_s``)."""
    tb_problem = DeployDesignProblem(min_tension=float(problem.min_tension),
                                     window=float(problem.window), scenario=problem.scenario)
    t0 = time.perf_counter()
    tb = optimise(tb_problem, tb_problem.box, base, steps=steps, learning_rate=learning_rate)
    return tb.x_best, {"steps": steps, "best_step": tb.best_step, "feasible": tb.feasible,
                       "objective": float(tb.history["objective"][tb.best_step]),
                       "wall_s": time.perf_counter() - t0}


def _chain_entries(problem: DeployDesignProblem, designs: dict, dt: float, *,
                   min_tension: float, rtol: float, atol: float) -> tuple[dict, int]:
    """``({name: entry}, n_out)``: each design of ``designs`` (``{name: x}``) on the chain
    problem and re-simulated with its sharp law (:func:`_chain_entry`), every
    re-simulation ``window`` past its sharp law's ``t4`` on one output grid of step about
    ``dt`` [s] (one output count for all: one compiled re-simulation)."""
    n_max = problem.n_max
    summaries = {k: deployment_summary(run_design(problem, jnp.asarray(x, float), n_max))
                 for k, x in designs.items()}
    # the sharp law's t4 is the smoothed run's minus half the smoothing window
    t_ends = {k: math.ceil(s["t4"] - 0.5 * float(problem.smoothing) + float(problem.window))
              for k, s in summaries.items()}
    n_out = int(math.ceil(max(t_ends.values()) / dt)) + 1
    entries = {k: _chain_entry(problem, designs[k], summaries[k], t_ends[k], n_out,
                               min_tension=min_tension, rtol=rtol, atol=atol)
               for k in designs}
    return entries, n_out


def _chain_entry(problem: DeployDesignProblem, x, summary: dict, t_end: int, n_out: int, *,
                 min_tension: float, rtol: float, atol: float) -> dict:
    """One design of :func:`chain_deploy_report`: its chain objective and constraint, the
    design model's ``summary``, :func:`resimulate` of its sharp law to ``t_end`` [s] with
    ``n_out`` outputs, whether that meets ``min_tension`` [N], and the ``tether-jax
    deploy`` arguments that reproduce it."""
    scenario, n_max = problem.scenario, problem.n_max
    x = np.asarray(x, float)
    ev = evaluate_design(problem, jnp.asarray(x))
    params = law_params(scenario, x)
    resim = resimulate(scenario, params, n_max, float(t_end), n_out, rtol=rtol, atol=atol)
    args = ["deploy", "--scenario", scenario, "--n-max", str(n_max), "--t-end", str(t_end),
            "--n-out", str(n_out), "--rtol", repr(rtol), "--atol", repr(atol),
            "--params", "PARAMS.json", "--json"]
    return {"x": x, "params": params, "objective": float(ev.objective),
            "constraints": np.asarray(ev.constraints), "success": bool(ev.success),
            "design_model": summary, **resim,
            "meets_min_tension": bool(resim["T_min"] >= min_tension), "deploy_args": args}


def _chain_problem_record(problem: DeployDesignProblem, *, min_tension: float, n_out: int,
                          rtol: float, atol: float) -> dict:
    """The ``problem`` settings of :func:`chain_deploy_report` (SI)."""
    return {
        "model": "chain", "scenario": problem.scenario, "n_max": problem.n_max,
        "objective": "time-mean over [t4, t4 + window] of phi^2 + bending_weight "
                     "(4 d / l4)^2 [rad^2] on the N-mass chain with bead insertion",
        "bending_weight": float(problem.bending_weight),
        "window_s": float(problem.window), "min_tension_N": float(min_tension),
        "design_floor_N": float(problem.min_tension),
        "tension_margin": float(problem.min_tension) / min_tension - 1.0,
        "environment": "J2 gravity, exponential atmosphere 7.248e-11 kg/m^3 at 250 km, "
                       "H = 45.546 km",
        "inflation_width_m": problem.inflation_width,
        "smoothing_s": float(problem.smoothing), "rtol": problem.rtol,
        "resimulation": f"paper (sharp) law, sharp inflation, rtol {rtol:g}, "
                        f"atol {atol:g}, {n_out} outputs over [0, t_end]",
    }
