"""``tether-jax optimise tow | deploy | burn``: gradient-based design, one subcommand per target.

Adam (optax) on an augmented Lagrangian; each target is a subcommand with its own options.

``tow``: tether length, thrust and a smooth thrust ramp minimising the time-mean of
theta^2 + alpha^2 + phi^2 from the paper's initial attitude, tension >= --min-tension
(``--robust M``: objective averaged over M fuel masses drawn in [10, 1000] kg).
``deploy``: the scenario-1 law (``--scenario 2``: scenario 2's stage-1 tension T0 and
brake fraction) minimising the post-deployment libration phi on the two-body model,
tension >= --min-tension, verified on the N-mass chain; ``--model chain --n-max N``
designs on the N-mass chain with bead insertion and drag instead, with the bending angle
in the objective and the tension floor at every step, and compares the two-body optimum
re-simulated there (each law also as ``tether-jax deploy --params`` keys, with the
``deploy`` arguments that reproduce its numbers).
``burn --delta-v DV [--compare-shapers]`` (also ``tow --manoeuvre burn``): the burn of the
spatial elastic tow, classical input shapers against a gradient-designed few-knot thrust
profile (:mod:`tether_jax.cli._manoeuvre`, :mod:`tether_jax.design.burn`).
Each run checks the gradient against central differences at the start, optimises, and
confirms the optimum on a vmapped grid; ``deploy`` restarts the optimiser from the grid's
best point while that one is feasible and lower (``--grid-restarts K``, default 1) and
starts from ``--x0 FILE`` (a law as ``tether-jax deploy --params`` keys) when given.
``tow`` and ``deploy`` ``--out DIR`` write ``optimum.json`` (everything but the per-step
history), ``history.json`` and PNG figures.
"""

import json
import os
import sys
from argparse import ArgumentTypeError

from . import _manoeuvre
from ._common import (
    ArgumentParser,
    CliError,
    _jsonable,
    chain_bytes,
    check_size,
    emit_json,
    finite_float,
    load_json_object,
    prepare_out,
    progress_callback,
)

# memory estimates of the size checks [bytes]: one design of a vmapped batch (fuel members,
# grid members) and one optimiser step's history
_MEMBER_BYTES = 2**20
_STEP_BYTES = 4096


class _TargetParser(ArgumentParser):
    """The parser of one ``optimise`` target; :meth:`redirect` hands its arguments to
    another target's parser when they hold ``OPTION VALUE`` (``optimise tow --manoeuvre
    burn ...`` is ``optimise burn ...``)."""

    _redirect: tuple[str, str, "_TargetParser"] | None = None
    _siblings: dict[str, "_TargetParser"] = {}
    _redirected_from: str = ""  # the target (and option) that hands its arguments here

    def redirect(self, option: str, value: str, parser: "_TargetParser") -> None:
        self._redirect = (option, value, parser)
        parser._redirected_from = f"{self._name()}|{option} {value}"

    def _name(self) -> str:
        return self.prog.rsplit(" ", 1)[-1]

    def _label(self, target: str, parser: "_TargetParser") -> str:
        """How this target's errors name another target."""
        label = f"`optimise {target}`"
        src, _, via = self._redirected_from.partition("|")
        if target == src:  # e.g. --grid-points in `optimise tow --manoeuvre burn`
            label += f" without `{via}`"
        if self._redirect is not None and parser is self._redirect[2]:
            label += f" (= `optimise {self._name()} {' '.join(self._redirect[:2])}`)"
        return label

    def _elsewhere(self, extras: list[str]) -> str:
        """`` (--x is an option of `optimise T`)`` for the options in ``extras`` that belong
        to another target."""
        hints = []
        for name in (tok.partition("=")[0] for tok in extras if tok.startswith("--")):
            owners = [self._label(t, q) for t, q in self._siblings.items()
                      if name in q._option_string_actions]
            if owners:
                hints.append(f"{name} is an option of {' and '.join(owners)}")
        return f" ({'; '.join(hints)})" if hints else ""

    def _without_redirect(self, args: list[str]) -> list[str] | None:
        """``args`` less ``OPTION VALUE`` (``OPTION=VALUE``, or an unambiguous prefix of
        OPTION as argparse takes it) when VALUE is the redirect's; else ``None``."""
        option, value, _ = self._redirect
        for i, tok in enumerate(args):
            if tok == "--":
                return None
            name, eq, val = tok.partition("=")
            if not (name.startswith("--") and option.startswith(name)):
                continue
            if name != option and [o for o in self._option_string_actions
                                   if o.startswith(name)] != [option]:
                continue  # an ambiguous prefix: argparse's own error
            if not eq:
                if i + 1 >= len(args):
                    return None
                val = args[i + 1]
            return args[:i] + args[i + (1 if eq else 2):] if val == value else None
        return None

    def parse_known_args(self, args=None, namespace=None):
        if self._redirect is not None and args is not None:
            rest = self._without_redirect(list(args))
            if rest is not None:
                return self._redirect[2].parse_known_args(rest, namespace)
        namespace, extras = super().parse_known_args(args, namespace)
        if extras:  # a target has no subcommands: what it leaves is an error, named here
            self.error(f"unrecognized arguments: {' '.join(extras)}{self._elsewhere(extras)}")
        return namespace, extras


def _model_type(target: str, choices: tuple[str, ...], elsewhere: dict[str, str]):
    """argparse ``type=`` of ``--model``: one of ``choices``, or the model of another target
    (``elsewhere``: model -> that target), which :func:`_check_model` refuses naming it."""

    def convert(text: str) -> str:
        if text in choices or text in elsewhere:
            return text
        raise ArgumentTypeError(f"invalid choice: {text!r} (optimise {target} takes "
                                f"{' or '.join(choices)})")

    return convert


_TOW_MODELS = (("spatial",), {"two-body": "optimise deploy", "chain": "optimise deploy"})
_DEPLOY_MODELS = (("two-body", "chain"), {"spatial": "optimise tow"})


def _check_model(target: str, model: str | None) -> None:
    """Exit 2 (one line; returned by ``main``, not raised) on another target's ``--model``."""
    choices, elsewhere = _TOW_MODELS if target == "tow" else _DEPLOY_MODELS
    if model is not None and model not in choices:
        raise CliError(f"optimise {target} --model takes {' or '.join(choices)}"
                       f"{' only' if len(choices) == 1 else ''}, got {model} "
                       f"(--model {model} is `{elsewhere[model]} --model {model}`)")


def register(subparsers) -> None:
    """Add the ``optimise`` command and its targets ``tow``, ``deploy``, ``burn``."""
    p = subparsers.add_parser(
        "optimise", help="gradient-based design of the tow, the deployment or the burn manoeuvre",
        description="Gradient-based design (Adam on an augmented Lagrangian) of one TARGET, "
                    "each with its own options: `tether-jax optimise TARGET --help`.")
    targets = p.add_subparsers(dest="target", required=True, metavar="TARGET",
                               parser_class=_TargetParser, help="what to design")
    tow = targets.add_parser("tow", help="the tow: tether length, thrust, thrust ramp",
                             description="Design the tow's tether length, thrust and thrust "
                                         "ramp (planar paper model, or --model spatial).")
    deploy = targets.add_parser("deploy", help="the deployment law (two-body or N-mass chain)",
                                description="Design the deployment law (scenario 1 or 2) on "
                                            "the two-body model or the N-mass chain.")
    burn = targets.add_parser("burn", help="the burn manoeuvre of the spatial elastic tow "
                              "(also `optimise tow --manoeuvre burn`)",
                              description=_manoeuvre.DESCRIPTION)
    _add_tow_args(tow)
    _add_deploy_args(deploy)
    _manoeuvre.add_args(burn)
    _add_run_args(burn, steps=60, min_tension=0.5, learning_rate=0.05, out=False)
    _add_check_args(burn)
    _add_robust_args(burn, "fuel masses and fills")
    _manoeuvre.add_restart_args(burn)
    burn.set_defaults(func=_manoeuvre.run, target="burn", manoeuvre="burn")
    tow.redirect("--manoeuvre", "burn", burn)
    every = {"tow": tow, "deploy": deploy, "burn": burn}
    for name, q in every.items():
        q._siblings = {t: other for t, other in every.items() if t != name}


def _add_run_args(p, steps: int, min_tension: float, learning_rate: float,
                  out: bool = True) -> None:
    """The options every target takes, with the target's defaults in the help."""
    p.add_argument("--steps", type=int, default=None,
                   help=f"optimiser steps (default {steps})")
    if out:
        p.add_argument("--out", default=None, metavar="DIR",
                       help="write JSON and PNG figures here (created before the run)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--min-tension", type=finite_float("--min-tension", 0.0, lo_open=True),
                   default=None, help=f"T_min [N] (default {min_tension:g})")
    p.add_argument("--learning-rate", type=finite_float("--learning-rate", 0.0, lo_open=True),
                   default=None, help="Adam step in the unconstrained variables "
                                      f"(default {learning_rate:g})")


def _add_grid_args(p) -> None:
    p.add_argument("--grid-points", type=int, default=3,
                   help="grid points per variable around the optimum (default 3)")
    p.add_argument("--grid-half-width", type=finite_float("--grid-half-width", 0.0, 1.0,
                                                          lo_open=True), default=0.05,
                   help="grid half-width as a fraction of each bound range (default 0.05)")
    p.add_argument("--grid-sequential", action="store_true",
                   help="evaluate the grid one design at a time with the already compiled "
                        "single-design program (default: one vmapped program, compiled once "
                        "more)")


def _add_check_args(p) -> None:
    p.add_argument("--no-check", action="store_true",
                   help="skip the finite-difference gradient check")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (shown on a terminal only)")


def _add_robust_args(p, what: str) -> None:
    p.add_argument("--robust", type=int, default=0, metavar="M",
                   help=f"average over M {what} (0: nominal fuel; default 0)")
    p.add_argument("--seed", type=int, default=0, help="--robust: PRNG seed (default 0)")


def _add_tow_args(p) -> None:
    _add_run_args(p, steps=100, min_tension=0.5, learning_rate=0.1)
    _add_grid_args(p)
    _add_check_args(p)
    p.add_argument("--horizon", type=finite_float("--horizon", 0.0, lo_open=True),
                   default=3000.0, help="objective horizon [s] (default 3000)")
    _add_robust_args(p, "fuel masses")
    p.add_argument("--model", type=_model_type("tow", *_TOW_MODELS),
                   default=None, metavar="{spatial}",
                   help="spatial: the spatial tow with an elastic tether, EA = 1e5 N "
                        "(default: the planar paper model)")
    p.add_argument("--manoeuvre", choices=("burn",), default=None,
                   help="burn: design the burn manoeuvre of the spatial elastic tow instead "
                        "of the planar tow's ramp; it takes the options of `optimise burn` "
                        "(see `tether-jax optimise burn --help`), not the ones here")
    p.set_defaults(func=run_tow)


def _add_deploy_args(p) -> None:
    _add_run_args(p, steps=300, min_tension=0.02, learning_rate=0.05)
    _add_grid_args(p)
    _add_check_args(p)
    p.add_argument("--window", type=finite_float("--window", 0.0, lo_open=True),
                   default=5400.0, help="post-deployment window [s] (default 5400)")
    p.add_argument("--scenario", choices=("1", "2"), default=None,
                   help="the law designed, 1 (kinematic, the default) or 2 (stage 1 at "
                        "tension T0)")
    p.add_argument("--verify-n-max", type=int, default=10,
                   help="N_max of the N-mass check (0: skip; default 10)")
    p.add_argument("--model", type=_model_type("deploy", *_DEPLOY_MODELS),
                   default=None, metavar="{two-body,chain}",
                   help="the model optimised on: two-body (the default; no drag) or chain "
                        "(the N-mass chain with bead insertion and drag, bending in the "
                        "objective, compared with the two-body optimum)")
    c = p.add_argument_group("with --model chain only")
    c.add_argument("--n-max", type=int, default=None,
                   help="N_max points of the chain (>= 3; default 10)")
    c.add_argument("--bending-weight", type=finite_float("--bending-weight", 0.0),
                   default=None, help="weight of the bending angle (4 d / l4)^2 next to "
                                      "phi^2 in the objective (default 1)")
    c.add_argument("--tension-margin", type=finite_float("--tension-margin", 0.0),
                   default=None, help="the design holds the tension to --min-tension x "
                                      "(1 + margin), so that the paper's sharp law, "
                                      "re-simulated, meets --min-tension (default 0.05)")
    c.add_argument("--two-body-steps", type=int, default=None,
                   help="steps of the two-body design that starts the chain design "
                        "(default: --steps)")
    p.add_argument("--x0", default=None, metavar="FILE",
                   help="start law, a JSON object of the law's `tether-jax deploy --params` "
                        "keys (as the report's `params`/`optimum_params.json`; keys left "
                        "out: the paper's law); --model chain: the chain design starts there "
                        "(the two-body design still runs, as the comparison)")
    p.add_argument("--grid-restarts", type=int, default=None, metavar="K",
                   help="restart the optimiser (--steps steps) from the grid's best point "
                        "while the grid around the optimum finds a lower feasible one, at "
                        "most K times (0: the grid only reports; default 1)")
    p.set_defaults(func=run_deploy)


def _check_robust(args) -> int:
    if args.robust < 0 or args.robust == 1:
        raise CliError(f"--robust must be 0 (nominal) or >= 2 fuel members, got {args.robust}")
    return max(args.robust, 1)


def _check_steps(args) -> None:
    if args.steps is not None:
        check_size("--steps", args.steps, 1, lambda k: _STEP_BYTES * k)


def _check_run(args, fuel: int, n_vars: int) -> None:
    """The sizes of a tow/deploy run: the fuel members and the grid."""
    check_size("--robust", fuel, 1, lambda m: 8 * _MEMBER_BYTES * m)
    per_member = 4096 if args.grid_sequential else _MEMBER_BYTES  # vmapped: all at once
    check_size("--grid-points", args.grid_points, 2, lambda g: per_member * fuel * g**n_vars)


def _validate_tow(args) -> None:
    _check_model("tow", args.model)
    _check_steps(args)
    _check_run(args, _check_robust(args), 4)
    prepare_out(args.out)


def _validate_deploy(args) -> None:
    _check_model("deploy", args.model)
    _check_steps(args)
    _check_run(args, 1, 2 if args.scenario == "2" else 4)
    if args.grid_restarts is not None and not 0 <= args.grid_restarts <= 10:
        raise CliError(f"--grid-restarts must be in [0, 10], got {args.grid_restarts}")
    if args.verify_n_max not in (0,) and args.verify_n_max < 3:
        raise CliError(f"--verify-n-max must be 0 (skip) or >= 3, got {args.verify_n_max}")
    chain = args.model == "chain"
    for flag, v in (("--n-max", args.n_max), ("--bending-weight", args.bending_weight),
                    ("--tension-margin", args.tension_margin),
                    ("--two-body-steps", args.two_body_steps)):
        if v is not None and not chain:  # an option of the target: its --model decides
            raise CliError(f"{flag} applies to `optimise deploy --model chain` only")
    if chain:
        check_size("--n-max", 10 if args.n_max is None else args.n_max, 3,
                   lambda n: chain_bytes(2001, n))
        if args.two_body_steps is not None:
            check_size("--two-body-steps", args.two_body_steps, 1, lambda k: _STEP_BYTES * k)
    if args.verify_n_max and not chain:
        check_size("--verify-n-max", args.verify_n_max, 3, lambda n: chain_bytes(2001, n))
    if args.x0 is not None:
        args.x0_design = _load_x0(args.x0, args.scenario or "1")
    prepare_out(args.out)


def _load_x0(path: str, scenario: str):
    """The design vector of the ``--x0`` law file (exit 2 naming the bad key or range)."""
    from ..design import design_from_params

    data = load_json_object(path, "--x0")
    try:
        return design_from_params(scenario, data)
    except ValueError as e:
        raise CliError(f"--x0: {e}") from None


def _checks_summary(rep: dict) -> dict:
    """The gradient check's largest error and the grid search's verdict of a design report."""
    gc = rep["gradient_check"]
    g = rep["grid"]
    grid = {k: g[k] for k in ("best_x", "best_objective", "centre_objective",
                              "centre_feasible", "confirmed")}
    grid["members"] = int(len(g["objective"]))
    return {"gradient_check_max_rel_error": None if gc is None else gc["max_rel_error"],
            "gradient_check_conclusive": None if gc is None else gc["conclusive"],
            "grid": grid, "restarts": rep.get("restarts")}


def _summary(rep: dict) -> dict:
    out = {k: rep[k] for k in ("names", "baseline", "start", "optimum", "improvement",
                               "feasible", "problem")}
    out.update(_checks_summary(rep))
    for k in ("fine_check", "validation", "laws", "two_body", "n_mass"):
        if k in rep:
            out[k] = rep[k]
    return out


def _write(args, rep: dict, runs: dict, min_tension: float) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..design import plotting

    files = []

    def dump(name, obj):
        path = os.path.join(args.out, name)
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(_jsonable(obj), fh, indent=1)
        files.append(path)

    dump("optimum.json", {k: v for k, v in rep.items() if k != "history"})
    dump("history.json", {"names": rep["names"], **rep["history"]})
    title = f"optimise {args.target}"
    if args.target == "deploy":
        title += f" (scenario {args.scenario or '1'})"
    figs = {"history.png": plotting.plot_history(rep, title)[0],
            "grid.png": plotting.plot_grid(rep, title)[0]}
    if args.target == "tow":
        figs["trajectories.png"] = plotting.plot_tow_runs(runs, min_tension, title)[0]
    else:
        figs["deployment.png"] = plotting.plot_deploy_runs(runs, min_tension, title)[0]
    for name, fig in figs.items():
        path = os.path.join(args.out, name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def run_tow(args) -> int:
    """Handler of ``tether-jax optimise tow``."""
    _validate_tow(args)
    import jax.numpy as jnp

    from .. import design
    from .._xla import options_jit

    steps = args.steps or 100
    callback, close_progress = progress_callback(args, steps, "optimise tow")
    T_min = 0.5 if args.min_tension is None else args.min_tension
    rep = design.tow_report(steps=steps, fuel_members=args.robust,
                            seed=args.seed, min_tension=T_min, horizon=args.horizon,
                            learning_rate=args.learning_rate or 0.1,
                            grid_points=args.grid_points,
                            grid_half_width=args.grid_half_width, check=not args.no_check,
                            grid_vmap=not args.grid_sequential, keep_runs=True,
                            callback=callback, model=args.model or "paper")
    close_progress()
    for name in ("baseline", "optimum"):  # replayable by `tow simulate --thrust-profile`
        _, F, tau, rho = rep[name]["x"]
        rep[name]["thrust_profile"] = design.ThrustRamp(F, tau, rho).profile().as_dict()
    fine_runs = rep.pop("runs")
    runs = {}
    if args.out and not args.robust:
        runs = fine_runs  # nominal fuel, 10x denser saves: no extra compilation
    elif args.out:
        prob = design.TowDesignProblem(min_tension=T_min, horizon=args.horizon,
                                       model=args.model or "paper")
        run = options_jit(lambda p, x: p.run(x))
        for name in ("baseline", "optimum"):
            runs[name] = run(prob, jnp.asarray(rep[name]["x"]))
    return _finish(args, rep, runs, T_min)


def run_deploy(args) -> int:
    """Handler of ``tether-jax optimise deploy``."""
    _validate_deploy(args)
    import jax.numpy as jnp

    from .. import design
    from ..design.deploy import run_design

    steps = args.steps or 300
    callback, close_progress = progress_callback(args, steps, "optimise deploy")
    if args.model == "chain":
        return _run_chain(args, steps, callback, close_progress)
    T_min = 0.02 if args.min_tension is None else args.min_tension
    scenario = args.scenario or "1"
    rep = design.deploy_report(scenario=scenario, steps=steps, min_tension=T_min,
                               window=args.window, learning_rate=args.learning_rate or 0.05,
                               grid_points=args.grid_points,
                               grid_half_width=args.grid_half_width,
                               verify_n_max=args.verify_n_max, check=not args.no_check,
                               grid_vmap=not args.grid_sequential, callback=callback,
                               x0=getattr(args, "x0_design", None),
                               grid_restarts=_restarts(args))
    close_progress()
    runs = {}
    if args.out:
        # the programs deploy_report compiled (two-body and N-mass runs) are reused
        prob = design.DeployDesignProblem(min_tension=T_min, window=args.window,
                                          scenario=scenario)
        for name in ("baseline", "optimum"):
            runs[f"{name} (2-body)"] = run_design(prob, jnp.asarray(rep[name]["x"]), 2)
        if args.verify_n_max:
            runs[f"optimum (N = {args.verify_n_max})"] = run_design(
                prob, jnp.asarray(rep["optimum"]["x"]), args.verify_n_max)
    return _finish(args, rep, runs, T_min)


def _finish(args, rep: dict, runs: dict, T_min: float) -> int:
    """Files, the summary (JSON or one line) and the exit code of a tow/deploy run."""
    summary = _summary(rep)
    if args.out:
        summary["files"] = _write(args, rep, runs, T_min)
    if summary["gradient_check_conclusive"] is False:
        sys.stderr.write("tether-jax: warning: the gradient check is inconclusive: its "
                         "central differences at h and 4h disagree by more than 10 % "
                         "(solver noise or kinks dominate them)\n")
    if args.json:
        emit_json(summary)
    else:
        names = rep["names"]
        xo = ", ".join(f"{n}={v:.4g}" for n, v in zip(names, rep["optimum"]["x"], strict=True))
        gc = summary["gradient_check_max_rel_error"]
        print(f"optimise {args.target}: objective {rep['baseline']['objective']:.5g} (paper) -> "
              f"{rep['optimum']['objective']:.5g} (x{rep['improvement']:.3g}) at {xo}; "
              f"constraint g = {max(rep['optimum']['constraints']):.3g}; "
              f"gradient check rel. error = {'skipped' if gc is None else f'{gc:.2e}'}; "
              f"grid ({summary['grid']['members']} points) confirmed = "
              f"{summary['grid']['confirmed']}{_restart_note(rep)}")
    ok = rep["feasible"] and rep["optimum"]["success"]
    return 0 if ok else 1


def _restarts(args) -> int:
    return 1 if args.grid_restarts is None else args.grid_restarts


def _restart_note(rep: dict) -> str:
    recs = rep.get("restarts") or []
    if len(recs) < 2:
        return ""
    return (f" after {len(recs) - 1} restart(s) from the grid (objective "
            + " -> ".join(f"{r['optimum_objective']:.5g}" for r in recs) + ")")


def _run_chain(args, steps, callback, close_progress) -> int:
    """``optimise deploy --model chain``: :func:`tether_jax.design.chain_deploy_report`."""
    import jax.numpy as jnp

    from .. import design
    from ..design.deploy import run_design

    T_min = 0.02 if args.min_tension is None else args.min_tension
    scenario = args.scenario or "1"
    n_max = 10 if args.n_max is None else args.n_max
    margin = 0.05 if args.tension_margin is None else args.tension_margin
    problem = design.chain_problem(scenario=scenario, n_max=n_max,
                                   min_tension=T_min * (1.0 + margin),
                                   window=args.window,
                                   bending_weight=1.0 if args.bending_weight is None
                                   else args.bending_weight)
    rep = design.chain_deploy_report(
        scenario=scenario, problem=problem, steps=steps, min_tension=T_min,
        two_body_steps=args.two_body_steps or steps,
        learning_rate=args.learning_rate or 0.05, check=not args.no_check,
        grid_points=args.grid_points, grid_half_width=args.grid_half_width,
        grid_vmap=not args.grid_sequential, callback=callback,
        x0=getattr(args, "x0_design", None), grid_restarts=_restarts(args))
    close_progress()
    names = ("baseline", "two_body_optimum", "optimum")
    summary = {k: rep[k] for k in ("names", "improvement", "improvement_over_two_body",
                                   "feasible", "sharp_feasible", "problem", "start", *names)}
    summary.update(_checks_summary(rep))
    if args.out:
        files = []
        for name in names:  # the law as `tether-jax deploy --params` reads it
            path = os.path.join(args.out, f"{name}_params.json")
            with open(path, "w", encoding="utf-8") as fh:
                json.dump(rep[name]["params"], fh, indent=1)
            files.append(path)
            rep[name]["deploy_args"] = [path if a == "PARAMS.json" else a
                                        for a in rep[name]["deploy_args"]]
        runs = {f"{name} (N = {n_max})": run_design(problem, jnp.asarray(rep[name]["x"]), n_max)
                for name in names}
        summary["files"] = files + _write(args, rep, runs, T_min)
    if args.json:
        emit_json(summary)
    else:
        for name in names:
            e = rep[name]
            print(f"{name}: objective {e['objective']:.5g}, libration RMS "
                  f"{e['libration_rms']:.4g} rad, bending RMS {e['bending_rms']:.4g} rad, "
                  f"max d {e['d_max']:.4g} m, T_min {e['T_min']:.5g} N"
                  f"{'' if e['meets_min_tension'] else f' (below --min-tension {T_min:g} N)'}")
        print(f"optimise deploy --model chain (N_max = {n_max}): x{rep['improvement']:.3g} "
              f"over the paper, x{rep['improvement_over_two_body']:.3g} over the two-body "
              f"optimum; grid ({summary['grid']['members']} points) confirmed = "
              f"{summary['grid']['confirmed']}{_restart_note(rep)}")
    ok = rep["feasible"] and rep["sharp_feasible"] and rep["optimum"]["success"]
    return 0 if ok else 1
