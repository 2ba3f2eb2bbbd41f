"""Gradient-based tow design: nominal and robust (Monte-Carlo over the fuel mass).

Design (l1, F, ramp time, start fraction) of the ramped thrust
``F(t) = F (rho + (1 - rho) S(t/tau))`` minimising the time-mean of
theta^2 + alpha^2 + phi^2 over the horizon from the paper's initial attitude, subject to a
tether tension >= T_min; the paper's case 1 (l1 = 30 m, F = 2 N, thrust on at t = 0) is
the baseline. Then the robust design (objective averaged over a batch of fuel masses
inside the loss, tension on every member) from the nominal optimum, and both optima on a
fresh validation sample of fuel masses. Writes ``tow_nominal.json``, ``tow_robust.json``,
``summary.json`` and figures to ``--out``.

    python experiments/design_tow.py [--out out/design_tow] [--steps 100]
        [--robust-steps 120] [--members 4] [--validation 16] [--grid-points 3]
"""

import json

import matplotlib

matplotlib.use("Agg")
import equinox as eqx
import jax.numpy as jnp
import matplotlib.pyplot as plt
from _common import design_parser, jsonable, output_dir

import tether_jax  # noqa: F401  (float64)
from tether_jax.design import TowDesignProblem, tow_report
from tether_jax.design.plotting import plot_grid, plot_history, plot_tow_runs


def main(argv=None):
    ap = design_parser(__doc__, "out/design_tow", steps=100, validation=16)
    ap.add_argument("--robust-steps", type=int, default=120)
    ap.add_argument("--members", type=int, default=4, help="fuel masses inside the loss")
    ap.add_argument("--grid-points", type=int, default=3)
    ap.add_argument("--min-tension", type=float, default=0.5)
    ap.add_argument("--horizon", type=float, default=3000.0)
    args = ap.parse_args(argv)
    out = output_dir(args)
    common = dict(min_tension=args.min_tension, horizon=args.horizon,
                  grid_points=args.grid_points)
    nominal = tow_report(steps=args.steps, **common)
    robust = tow_report(steps=args.robust_steps, fuel_members=args.members,
                        validation_members=args.validation, x0=nominal["optimum"]["x"],
                        compare={"nominal_optimum": nominal["optimum"]["x"]}, **common)
    for name, rep in (("nominal", nominal), ("robust", robust)):
        (out / f"tow_{name}.json").write_text(json.dumps(jsonable(rep), indent=1))
        for fig_name, fig in ((f"history_{name}.png", plot_history(rep, f"tow {name}")[0]),
                              (f"grid_{name}.png", plot_grid(rep, f"tow {name}")[0])):
            fig.savefig(out / fig_name, dpi=110)
            plt.close(fig)
    prob = TowDesignProblem(min_tension=args.min_tension, horizon=args.horizon)
    run = eqx.filter_jit(lambda p, x: p.run(x))
    runs = {"paper case 1": run(prob, jnp.asarray(nominal["baseline"]["x"])),
            "nominal optimum": run(prob, jnp.asarray(nominal["optimum"]["x"])),
            "robust optimum": run(prob, jnp.asarray(robust["optimum"]["x"]))}
    fig, _ = plot_tow_runs(runs, args.min_tension, "tow design, m3 = 500 kg")
    fig.savefig(out / "trajectories.png", dpi=110)
    summary = {
        "baseline": nominal["baseline"], "nominal_optimum": nominal["optimum"],
        "improvement": nominal["improvement"],
        "gradient_check_rel_error": nominal["gradient_check"]["max_rel_error"],
        "robust_gradient_check_rel_error": robust["gradient_check"]["max_rel_error"],
        "grid_confirmed": {"nominal": nominal["grid"]["confirmed"],
                           "robust": robust["grid"]["confirmed"]},
        "fine_check": {"nominal": nominal["fine_check"], "robust": robust["fine_check"]},
        "robust_optimum": robust["optimum"], "validation": robust["validation"],
    }
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=1))
    print(json.dumps(jsonable(summary), indent=1))


if __name__ == "__main__":
    main()
