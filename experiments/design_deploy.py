"""Gradient-based design of the scenario-1 deployment law, verified on the N-mass chain.

Design (v0, v1/v0, stage-1 fraction, brake fraction), consistent with (23) by
construction, minimising the time-mean of phi^2 over one orbit after deployment on the
two-body model, subject to a tension >= T_min throughout; the paper's law is the
baseline and the start. The optimum and the baseline are re-run on the N-mass model with
bead insertion. ``--scenario 2`` designs scenario 2's stage-1 tension T0 and brake
fraction instead. Writes ``deploy.json``, ``summary.json`` and figures to ``--out``.
``--model chain`` designs on the N-mass chain with bead insertion and drag instead, the
bending angle in the objective (``tether_jax.design.chain_deploy_report``), compared with
the two-body optimum re-simulated on that chain; ``*_params.json`` are the laws as
``tether-jax deploy --params`` reads them.

    python experiments/design_deploy.py [--out out/design_deploy] [--steps 300]
        [--n-max 10] [--grid-points 3] [--grid-restarts 1] [--scenario 1|2]
        [--x0 X [X ...] | --x0-params FILE]
        [--model chain [--bending-weight 1] [--tension-margin 0.05] [--two-body-steps 300]]
    python experiments/design_deploy.py --gradient-study [--out DIR]   # AD vs FD over rtol, h
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import jax.numpy as jnp
import matplotlib.pyplot as plt
from _common import jsonable

import tether_jax  # noqa: F401  (float64)
from tether_jax.design import (
    DeployDesignProblem,
    chain_deploy_report,
    chain_problem,
    deploy_report,
    design_from_params,
)
from tether_jax.design.deploy import run_design
from tether_jax.design.plotting import plot_deploy_runs, plot_grid, plot_history


def gradient_study(out: Path, rtols=(1e-9, 1e-11), rel_steps=(1e-3, 1e-4, 1e-5, 1e-6)):
    """Autodiff vs central differences of (objective, constraint) at the paper's law for
    several tolerances and FD steps (the test's configuration: window 600 s, 40 + 20
    saves). Converged FD (error flat in h, shrinking with rtol) separates a wrong gradient
    from FD noise (error growing as h shrinks)."""
    import numpy as np

    from tether_jax.design import check_design_gradient, paper_deploy_design

    x = jnp.asarray(paper_deploy_design())
    rows = []
    for rtol in rtols:
        prob = DeployDesignProblem(window=600.0, n_deploy=40, n_post=20, rtol=rtol,
                                   atol=10 * rtol)
        for h in rel_steps:  # the compiled programs are reused across h
            gc = check_design_gradient(prob, x, rel_step=h)
            ad, fd = gc["autodiff"], gc["finite_difference"]
            per = np.abs(ad - fd) / np.max(np.abs(fd), axis=1, keepdims=True)
            rows.append({"rtol": rtol, "rel_step": h, "autodiff": ad, "finite_difference": fd,
                         "objective_rel_error_per_component": per[0],
                         "constraint_rel_error": float(np.max(per[1]))})
            print(f"rtol {rtol:g} h {h:g}: objective {np.array2string(per[0], precision=2)}, "
                  f"constraint {np.max(per[1]):.2e}", flush=True)
    (out / "gradient_study.json").write_text(json.dumps(jsonable(rows), indent=1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/design_deploy")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--n-max", type=int, default=10)
    ap.add_argument("--grid-points", type=int, default=3)
    ap.add_argument("--min-tension", type=float, default=0.02)
    ap.add_argument("--window", type=float, default=5400.0)
    ap.add_argument("--scenario", choices=("1", "2"), default="1")
    ap.add_argument("--x0", type=float, nargs="+", default=None,
                    help="start design (default: the paper's law of the scenario)")
    ap.add_argument("--x0-params", default=None, metavar="FILE",
                    help="start law as `tether-jax deploy --params` keys (instead of --x0)")
    ap.add_argument("--grid-restarts", type=int, default=1,
                    help="restarts from a lower feasible grid point (default 1)")
    ap.add_argument("--model", choices=("two-body", "chain"), default="two-body",
                    help="the model designed on (chain: N-mass with insertion and drag)")
    ap.add_argument("--bending-weight", type=float, default=1.0,
                    help="chain: weight of the bending angle (4 d / l4)^2 (default 1)")
    ap.add_argument("--tension-margin", type=float, default=0.05,
                    help="chain: design floor --min-tension x (1 + margin), the sharp law "
                         "checked against --min-tension (default 0.05)")
    ap.add_argument("--two-body-steps", type=int, default=300,
                    help="chain: steps of the two-body design that starts it (default 300)")
    ap.add_argument("--gradient-study", action="store_true",
                    help="only the AD-vs-FD study over rtol and FD step (gradient_study.json; "
                         "scenario 1)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.gradient_study:
        gradient_study(out)
        return
    if args.x0_params is not None:
        args.x0 = design_from_params(args.scenario, json.loads(Path(args.x0_params).read_text()))
    if args.model == "chain":
        return chain(args, out)
    rep = deploy_report(scenario=args.scenario, steps=args.steps,
                        min_tension=args.min_tension, window=args.window,
                        grid_points=args.grid_points, verify_n_max=args.n_max, x0=args.x0,
                        grid_restarts=args.grid_restarts)
    (out / "deploy.json").write_text(json.dumps(jsonable(rep), indent=1))
    for name, fig in (("history.png", plot_history(rep, "deployment design")[0]),
                      ("grid.png", plot_grid(rep, "deployment design")[0])):
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    prob = DeployDesignProblem(min_tension=args.min_tension, window=args.window,
                               scenario=args.scenario)
    run = run_design  # the programs deploy_report compiled
    runs = {}
    for name in ("baseline", "optimum"):
        for n in (2, args.n_max):
            runs[f"{name}, N = {n}"] = run(prob, jnp.asarray(rep[name]["x"]), n)
    fig, _ = plot_deploy_runs(runs, args.min_tension, f"scenario-{args.scenario} law design")
    fig.savefig(out / "deployment.png", dpi=110)
    summary = {k: rep[k] for k in ("baseline", "optimum", "improvement", "laws", "two_body",
                                   "n_mass", "restarts")}
    summary["gradient_check_rel_error"] = rep["gradient_check"]["max_rel_error"]
    summary["grid"] = {k: rep["grid"][k] for k in ("confirmed", "best_objective",
                                                   "centre_objective")}
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=1))
    print(json.dumps(jsonable(summary), indent=1))


def chain(args, out: Path):
    """The chain-aware design and its comparison with the two-body optimum."""
    prob = chain_problem(scenario=args.scenario, n_max=args.n_max,
                         min_tension=args.min_tension * (1.0 + args.tension_margin),
                         window=args.window, bending_weight=args.bending_weight)
    rep = chain_deploy_report(scenario=args.scenario, problem=prob, steps=args.steps,
                              min_tension=args.min_tension,
                              two_body_steps=args.two_body_steps, x0=args.x0,
                              grid_points=args.grid_points, grid_vmap=False,
                              grid_restarts=args.grid_restarts)
    (out / "deploy.json").write_text(json.dumps(jsonable(rep), indent=1))
    names = ("baseline", "two_body_optimum", "optimum")
    for name in names:
        (out / f"{name}_params.json").write_text(json.dumps(rep[name]["params"], indent=1))
    title = f"scenario-{args.scenario} law on the N = {args.n_max} chain"
    figs = [("history.png", plot_history(rep, title)[0])]
    if rep["grid"] is not None:
        figs.append(("grid.png", plot_grid(rep, title)[0]))
    runs = {name: run_design(prob, jnp.asarray(rep[name]["x"]), args.n_max) for name in names}
    figs.append(("deployment.png", plot_deploy_runs(runs, args.min_tension, title)[0]))
    for name, fig in figs:
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    keys = ("x", "params", "objective", "constraints", "libration_rms", "libration_max",
            "bending_rms", "d_max", "T_min", "t4", "design_model", "deploy_args")
    summary = {name: {k: rep[name][k] for k in keys} for name in names}
    summary |= {k: rep[k] for k in ("improvement", "improvement_over_two_body", "feasible",
                                    "sharp_feasible", "problem", "restarts")}
    gc = rep["gradient_check"]
    summary["gradient_check"] = None if gc is None else {
        k: gc[k] for k in ("autodiff", "finite_difference", "rel_error", "rel_step")}
    if rep["grid"] is not None:
        summary["grid"] = {k: rep["grid"][k] for k in ("confirmed", "best_objective",
                                                       "centre_objective")}
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=1))
    print(json.dumps(jsonable(summary), indent=1))


if __name__ == "__main__":
    main()
