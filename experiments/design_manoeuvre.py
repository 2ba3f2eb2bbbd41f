"""The burn manoeuvre of the spatial elastic tow: classical input shaping vs gradient design.

The shapers (step, Posicast, ZV, ZVD, multi-mode ZVD, bang-off-bang, from the model's
own frequencies) and the free few-knot profile optimised nominally and robustly (fuel
mass and fill inside the loss), each re-simulated; every profile's mean / worst
objective over fresh fuel members; the trade-off of the objective against the burn time
(the optimum under a cap on the burn's end). Writes ``burn.json`` (the report of
``tether-jax optimise tow --manoeuvre burn --compare-shapers --json``), ``tradeoff.json``
and figures (profiles, responses, trade-off) to ``--out``.

    python experiments/design_manoeuvre.py [--out out/design_manoeuvre] [--delta-v 0.05]
        [--steps 30] [--robust 4] [--validation 8] [--knots 4] [--caps 1.05,1.5]
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from _common import jsonable

import tether_jax  # noqa: F401  (float64)
from tether_jax.design import manoeuvre as mn
from tether_jax.design._optim import optimise
from tether_jax.tow.thrust import ThrustProfile


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/design_manoeuvre")
    ap.add_argument("--delta-v", type=float, default=0.05)
    ap.add_argument("--max-thrust", type=float, default=10.0)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--robust", type=int, default=4)
    ap.add_argument("--validation", type=int, default=8)
    ap.add_argument("--knots", type=int, default=4)
    ap.add_argument("--coast-horizon", type=float, default=100.0)
    ap.add_argument("--caps", default="1.05,1.5",
                    help="trade-off: caps on the burn's end, multiples of the step's burn time")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc, cl = mn.burn_setup(args.delta_v, F_max=args.max_thrust,
                           coast_horizon=args.coast_horizon)
    rep = mn.burn_report(sc, cl, knots=args.knots, steps=args.steps, robust=args.robust,
                         validation_members=args.validation,
                         callback=lambda k, info: print(f"step {k}: J = {float(info['objective']):.5g}",
                                                        flush=True))
    (out / "burn.json").write_text(json.dumps(jsonable(rep), indent=1))
    print(json.dumps(jsonable({k: rep[k] for k in ("gradient_check", "modes", "problem")
                               if k in rep}), indent=1))
    rows = rep["shapers"] + [rep["optimum"]] + ([rep["robust"]] if "robust" in rep else [])
    for e in rows:
        print(f"{e['name']:>14}: J {e['objective']:.4g}  Tmin {e['min_tension']:.4g} N  "
              f"Dmin {e['min_tug_debris_distance']:.5g} m  burn {e['burn_time']:.1f} s  "
              f"fresh mean/worst {e.get('fresh_sample_mean')}/{e.get('fresh_sample_worst')}",
              flush=True)

    # trade-off: the nominal optimum with the burn's end capped
    tau0 = rep["shapers"][0]["burn_time"]
    box = mn.free_box(args.knots)
    trade = []
    for c in [float(v) for v in args.caps.split(",") if v]:
        cap = min(c * tau0, float(sc.coast_start))
        prob = mn.BurnDesignProblem(sc, args.knots, max_burn_time=cap)
        res = optimise(prob, box, mn.free_start(args.knots), steps=args.steps,
                       learning_rate=0.05)
        prof = prob.profile(jnp.asarray(res.x_best))
        m = mn.evaluate_profile(sc, prof)
        trade.append({"cap": cap, "burn_time": float(prof.t[-1]), "feasible": res.feasible,
                      **m, "thrust_profile": prof.as_dict()})
        print(f"cap {cap:.1f} s: burn {float(prof.t[-1]):.1f} s, J {m['objective']:.4g}, "
              f"feasible {res.feasible}", flush=True)
    (out / "tradeoff.json").write_text(json.dumps(jsonable(trade), indent=1))
    _figures(out, sc, rows, trade)


def _figures(out, sc, rows, trade):
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for e in rows:
        p = ThrustProfile.from_json(e["thrust_profile"])
        res = sc.run(p)
        t = np.asarray(res.ts)
        axes[0].plot(t, np.asarray(p(res.ts)), label=e["name"])
        axes[1].plot(t, np.asarray(res.tension))
        axes[2].plot(t, np.asarray(res.tug_debris_distance))
    axes[0].set_ylabel("thrust F [N]")
    axes[1].set_ylabel("tension [N]")
    axes[2].set_ylabel("tug-debris distance [m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.axvline(float(sc.coast_start), color="k", lw=0.5, ls="--")
    axes[0].legend(fontsize=7, ncol=4)
    fig.suptitle("burn: profiles and responses (dashed: coast window start)")
    fig.tight_layout()
    fig.savefig(out / "profiles_responses.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for e in rows:
        ax.plot(e["burn_time"], e["objective"], "o")
        ax.annotate(e["name"], (e["burn_time"], e["objective"]), fontsize=7)
    if trade:
        ax.plot([r["burn_time"] for r in trade], [r["objective"] for r in trade], "k.-",
                label="optimum under a burn-time cap")
        ax.legend(fontsize=7)
    ax.set_xlabel("burn time [s]")
    ax.set_ylabel("objective J")
    ax.set_yscale("log")
    fig.tight_layout()
    fig.savefig(out / "tradeoff.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
