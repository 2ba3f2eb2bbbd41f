"""The burn manoeuvre of the spatial elastic tow: classical input shaping vs gradient design.

The shapers (step, Posicast, ZV, ZVD, multi-mode ZVD, bang-off-bang, from the model's
own frequencies) and the free few-knot profile optimised nominally and robustly (fuel
mass and fill inside the loss), each re-simulated; every profile's mean / worst
objective over fresh fuel members; the trade-off of the objective against the burn time:
the classical shapers at lower thrust levels (``--levels``, fractions of F_max: longer
burns of the same delta-v, modes recomputed at each level; left out past the burn-time cap)
and the optimum under caps on the burn's end (``--caps``, multiples of the step's burn
time; starts include the one-period ramps and the phase ramps whose burn fills the
cap). Every profile is
judged on its own coast window (10 s after its burn end, ``--coast-horizon`` long). Every
design ends with at most ``--restarts`` (capped: ``--trade-restarts``) polish restarts
from a lower star-grid neighbour. Writes
``burn.json`` (the report of ``tether-jax optimise tow --manoeuvre burn --compare-shapers
--json``), ``tradeoff.json`` and figures (profiles, responses, trade-off) to ``--out``.

    python experiments/design_manoeuvre.py [--out out/design_manoeuvre] [--delta-v 0.05]
        [--steps 60] [--polish 12] [--restarts 4] [--robust 3] [--validation 6]
        [--knots 4] [--caps 1.05,1.3,2,4,8,16] [--trade-restarts 2] [--levels 0.5,0.25]
"""

import json
import math
import time

import matplotlib

matplotlib.use("Agg")
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from _common import design_parser, jsonable, output_dir

import tether_jax  # noqa: F401  (float64)
from tether_jax.design import burn as mn
from tether_jax.design import burn as sh
from tether_jax.tow import ThrustProfile


def main(argv=None):
    ap = design_parser(__doc__, "out/design_manoeuvre", steps=60, validation=6)
    ap.add_argument("--delta-v", type=float, default=0.05)
    ap.add_argument("--max-thrust", type=float, default=10.0)
    ap.add_argument("--polish", type=int, default=12, help="BFGS polish iterations")
    ap.add_argument("--restarts", type=int, default=4,
                    help="polish restarts from a lower star-grid neighbour, per design")
    ap.add_argument("--robust", type=int, default=3)
    ap.add_argument("--knots", type=int, default=4)
    ap.add_argument("--coast-horizon", type=float, default=100.0)
    ap.add_argument("--caps", default="1.05,1.3,2,4,8,16",
                    help="trade-off: caps on the burn's end, multiples of the step's burn time")
    ap.add_argument("--trade-steps", type=int, default=40, help="Adam steps per capped optimum")
    ap.add_argument("--trade-restarts", type=int, default=2,
                    help="polish restarts per capped optimum")
    ap.add_argument("--levels", default="0.5,0.25",
                    help="trade-off: thrust levels of the classical shapers, fractions of F_max")
    args = ap.parse_args(argv)
    out = output_dir(args)
    sc, cl = mn.burn_setup(args.delta_v, F_max=args.max_thrust,
                           coast_horizon=args.coast_horizon)
    t0 = time.perf_counter()
    rep = mn.burn_report(sc, cl, knots=args.knots, steps=args.steps,
                         polish_iterations=args.polish, robust=args.robust,
                         validation_members=args.validation, restarts=args.restarts,
                         callback=lambda k, info: print(
                             f"step {k}: J = {float(info['objective']):.5g}", flush=True))
    (out / "burn.json").write_text(json.dumps(jsonable(rep), indent=1))
    print(json.dumps(jsonable({k: rep[k] for k in ("gradient_check", "modes", "problem")
                               if k in rep}), indent=1))
    print(f"report in {time.perf_counter() - t0:.0f} s", flush=True)
    rows = rep["shapers"] + [rep["optimum"]] + ([rep["robust"]] if "robust" in rep else [])
    for e in rows:
        print(f"{e['name']:>14}: J {e['objective']:.4g}  v_c {e['closing_speed']:.4g} m/s  "
              f"Tmin {e['min_tension']:.4g} N  Dmin {e['min_tug_debris_distance']:.5g} m  "
              f"burn {e['burn_time']:.1f} s  fresh mean/worst {e.get('fresh_sample_mean')}/"
              f"{e.get('fresh_sample_worst')}", flush=True)
    for k in ("optimum", "robust"):
        if k in rep:
            print(k, json.dumps(jsonable({q: rep[k].get(q) for q in
                                          ("start", "start_objectives", "step",
                                           "adam_best_objective", "polish", "restarts",
                                           "grid", "robust_optimum_objective")})),
                  flush=True)

    # trade-off 1: the classical shapers at lower thrust levels (longer burns, same delta-v)
    trade = {"shapers": [], "optimum": []}
    for lv in [float(v) for v in args.levels.split(",") if v]:
        c = sh.classical_profiles(sc.params, sc.line, args.delta_v, lv * args.max_thrust)
        for name, prof in c["profiles"].items():
            if float(mn.burn_end(prof)) > float(sc.max_burn_time):
                print(f"level {lv}: {name} burn {float(mn.burn_end(prof)):.1f} s > the burn-time "
                      f"cap {float(sc.max_burn_time):.0f} s, left out")
                continue
            m = mn.evaluate_profile(sc, prof)
            trade["shapers"].append({"name": name, "level": lv, "burn_time": m["burn_end"],
                                     **m, "thrust_profile": prof.as_dict()})
            print(f"level {lv}: {name} burn {m['burn_end']:.1f} s J {m['objective']:.4g} "
                  f"Tmin {m['min_tension']:.3g}", flush=True)
    # trade-off 2: the nominal optimum with the burn's end capped
    tau0 = rep["shapers"][0]["burn_time"]
    box = mn.free_box(args.knots, float(sc.thrust_threshold / sc.F_max))
    lon = rep["modes"]["longitudinal"]
    period = 2 * math.pi / (lon["omega"] * math.sqrt(1 - lon["zeta"] ** 2))
    x_nominal = np.clip(np.array(list(rep["optimum"]["x"].values())),
                        np.asarray(box.lower) + 1e-3, np.asarray(box.upper) - 1e-3)
    for c in [float(v) for v in args.caps.split(",") if v]:
        cap = min(c * tau0, float(sc.max_burn_time))
        t1 = time.perf_counter()
        prob = mn.BurnDesignProblem(sc, args.knots, max_burn_time=cap)
        starts = mn.start_candidates(sc, args.knots, period, max_burn_time=cap)
        starts["nominal_optimum"] = x_nominal
        x_cap = mn.cap_phase_ramps(sc, args.knots, period, cap)
        if x_cap is not None:  # phase_ramps stretched to fill the cap
            starts["cap_phase_ramps"] = x_cap
        d = mn.design_burn(prob, box, starts, steps=args.trade_steps,
                           polish_iterations=args.polish, restarts=args.trade_restarts)
        prof = prob.profile(jnp.asarray(d["x"]))
        m = mn.evaluate_profile(sc, prof)
        g = d["grid"]
        trade["optimum"].append({"cap": cap, "burn_time": m["burn_end"],
                                 "feasible": d["feasible"], "start": d["start"],
                                 "start_objectives": d["start_objectives"], **m,
                                 "restarts": d["restarts"], "grid_confirmed": g["confirmed"],
                                 "grid_best_neighbour": g["best_neighbour_objective"],
                                 "x": box.as_dict(d["x"]), "thrust_profile": prof.as_dict()})
        print(f"cap {cap:.1f} s: burn {m['burn_end']:.1f} s, J {m['objective']:.4g}, "
              f"Tmin {m['min_tension']:.3g}, feasible {d['feasible']}, start {d['start']}, "
              f"restarts {len(d['restarts'])}, confirmed {g['confirmed']} "
              f"({time.perf_counter() - t1:.0f} s)", flush=True)
    # a capped optimum lies in the uncapped problem's feasible set too: when one is lower,
    # the nominal design is only a local optimum; restart it from those (refine_burn)
    refined = _refine_nominal(sc, args, box, rep, trade)
    if refined is not None:
        trade["nominal_refined"] = refined
        print(f"nominal refined from {refined['from']}: burn {refined['burn_time']:.1f} s, "
              f"J {refined['objective']:.4g} (was {rep['optimum']['objective']:.4g}), Tmin "
              f"{refined['min_tension']:.3g}, confirmed {refined['grid_confirmed']}", flush=True)
    # the nominal optimum against every other design evaluated on the nominal fuel
    others = {e["name"]: e["objective"] for e in rep["shapers"]}
    others |= {f"cap {e['cap']:.1f} s": e["objective"] for e in trade["optimum"]}
    others |= {f"{e['name']} at {e['level']} F_max": e["objective"] for e in trade["shapers"]}
    if "robust" in rep:
        others["robust"] = rep["robust"]["objective"]
    best_other = min(others, key=others.get)
    trade["nominal_vs_others"] = {"nominal": rep["optimum"]["objective"],
                                  "best_other": best_other,
                                  "best_other_objective": others[best_other],
                                  "nominal_is_lowest": rep["optimum"]["objective"]
                                  <= others[best_other]}
    if refined is not None:
        trade["nominal_vs_others"]["nominal_refined"] = refined["objective"]
    print("nominal vs others", trade["nominal_vs_others"], flush=True)
    (out / "tradeoff.json").write_text(json.dumps(jsonable(trade), indent=1))
    terms = {e["name"]: decomposition(sc, e) for e in rows}
    terms |= {f"cap {e['cap']:.1f} s": decomposition(sc, e) for e in trade["optimum"]}
    for k, v in terms.items():
        print(f"{k:>14}: ringing {v['ringing']:.3e}  closing {v['closing']:.4e}  angles "
              f"{v['angles']:.3e}  (J {v['total']:.4e})  min tension on the hold "
              f"{v['min_tension_on_hold']:.3g} N; min while thrusting at t "
              f"{v['min_tension_at']['t']:.0f} s, F {v['min_tension_at']['F']:.3g} N", flush=True)
    (out / "terms.json").write_text(json.dumps(jsonable(terms), indent=1))
    _figures(out, sc, rows, trade, rep)
    print(f"total {time.perf_counter() - t0:.0f} s")


def _refine_nominal(sc, args, box, rep, trade):
    """The nominal design restarted (:func:`refine_burn`) from every feasible capped
    optimum lower than it on the nominal problem, with its star grid; ``None`` when none is
    lower. Re-simulated, with the fresh-member statistics of ``burn.json``."""
    J0 = rep["optimum"]["objective"]
    lower = {f"cap {e['cap']:.1f} s": np.array(list(e["x"].values()))
             for e in trade["optimum"] if e["feasible"] and e["objective"] < J0}
    if not lower:
        return None
    problem = mn.BurnDesignProblem(sc, args.knots)
    d0 = {"x": np.array(list(rep["optimum"]["x"].values())), "objective": J0,
          "multipliers": np.zeros(3), "scale": J0}
    d = mn.refine_burn(problem, box, d0, restarts=len(lower) + args.restarts,
                       candidates=lower, polish_iterations=args.polish)
    prof = problem.profile(jnp.asarray(d["x"]))
    m = mn.evaluate_profile(sc, prof)
    out = {"name": "optimum (refined)", "from": sorted(lower), "x": box.as_dict(d["x"]),
           "burn_time": m["burn_end"], **m, "restarts": d["restarts"],
           "grid_confirmed": d["grid"]["confirmed"],
           "grid_best_neighbour": d["grid"]["best_neighbour_objective"],
           "thrust_profile": prof.as_dict()}
    if "fresh_m3" in rep["problem"]:  # burn_report's fresh members
        fresh = (jnp.asarray(rep["problem"]["fresh_m3"]), jnp.asarray(rep["problem"]["fresh_l3"]))
        st = mn.sample_statistics(sc, prof, *fresh)
        out |= {"fresh_sample_mean": st["mean"],
                "fresh_sample_worst": st["worst"]}
    return out


def decomposition(sc, e) -> dict:
    """The objective's three terms (ringing of D, closing speed, angles) of a report entry,
    re-simulated through :meth:`BurnScenario.run` and computed from its series."""
    p = ThrustProfile.from_json(e["thrust_profile"])
    r = sc.run(p)
    t, D, a = np.asarray(r.ts), np.asarray(r.tug_debris_distance), np.asarray(r.angles)
    kw = sc.objective_kwargs() | {"burn_end": float(mn.burn_end(p))}
    z = np.zeros_like(t)
    ring = float(mn.burn_objective(t, D, z, z, z, z, **kw))
    v = float(mn.closing_speed(t, D, burn_end=kw["burn_end"], coast_gap=kw["coast_gap"],
                               coast_horizon=kw["coast_horizon"]))
    closing = 0.5 * (v / float(sc.speed_scale)) ** 2
    total = float(mn.burn_objective(t, D, a[:, 0], a[:, 1], a[:, 2], a[:, 3], **kw))
    # the hold: from the end of a first ramp up (the second knot when F rises there, else
    # t = 0) to the start of the final ramp down (the last knot with F > 0), at any thrust
    # level (min_tension counts F >= F_thr only)
    tk, Fk = np.asarray(p.t), np.asarray(p.F)
    hold = ((t >= (tk[1] if Fk[0] < Fk[1] else tk[0]))
            & (t <= tk[np.flatnonzero(Fk > 0)[-1]]))
    F = np.asarray(p(r.ts))[hold]
    # where the reported min tension sits: the thrusting save (F >= F_thr) of least tension
    Ft, T = np.asarray(p(r.ts)), np.asarray(r.tension)
    on = np.flatnonzero(Ft >= float(sc.thrust_threshold))
    i = on[np.argmin(T[on])]
    return {"ringing": ring - closing, "closing": closing, "angles": total - ring,
            "total": total, "closing_speed": v,
            "min_tension_at": {"t": float(t[i]), "F": float(Ft[i]), "tension": float(T[i])},
            "min_tension_on_hold": float(np.min(np.asarray(r.tension)[hold])),
            "thrust_on_hold": [float(np.min(F)), float(np.max(F))]}


def _figures(out, sc, rows, trade, rep):
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for e in rows:
        p = ThrustProfile.from_json(e["thrust_profile"])
        res = sc.run(p)
        t = np.asarray(res.ts)
        (ln,) = axes[0].plot(t, np.asarray(p(res.ts)), label=e["name"])
        for ax in axes:  # the profile's own coast window start
            ax.axvline(e["coast_window"][0], color=ln.get_color(), lw=0.5, ls="--")
        axes[1].plot(t, np.asarray(res.tension))
        axes[2].plot(t, np.asarray(res.tug_debris_distance))
    axes[0].set_ylabel("thrust F [N]")
    axes[1].set_ylabel("tension [N]")
    axes[2].set_ylabel("tug-debris distance [m]")
    axes[2].set_xlabel("t [s]")
    axes[1].axhline(float(sc.min_tension), color="r", lw=0.5, ls=":")
    axes[0].legend(fontsize=7, ncol=4)
    fig.suptitle("burn: profiles and responses (dashed: each profile's coast window start; "
                 "dotted: T_min)")
    fig.tight_layout()
    fig.savefig(out / "profiles_responses.png", dpi=110)
    for ax in axes:
        ax.set_xlim(0.0, 60.0)
    axes[2].set_ylim(104.6, 105.3)
    fig.savefig(out / "profiles_responses_burn.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    by_name = {}
    for e in rep["shapers"] + trade["shapers"]:
        by_name.setdefault(e["name"], []).append(e)
    for name, es in by_name.items():
        es = sorted(es, key=lambda e: e["burn_time"])
        bt = [e["burn_time"] for e in es]
        J = [e["objective"] for e in es]
        (line,) = ax.plot(bt, J, "o-", label=name, ms=4)
        for e in es:  # open marker: violates T_min while thrusting
            if e["min_tension"] < float(sc.min_tension):
                ax.plot(e["burn_time"], e["objective"], "o", mfc="white",
                        mec=line.get_color(), color=line.get_color(), ms=7)
    pts = sorted(trade["optimum"] + [rep["optimum"]], key=lambda e: e["burn_time"])
    ax.plot([e["burn_time"] for e in pts], [e["objective"] for e in pts], "k*-", ms=9,
            label="optimum (burn-time caps)")
    if "nominal_refined" in trade:
        e = trade["nominal_refined"]
        ax.plot(e["burn_time"], e["objective"], "rX", ms=9,
                label="nominal optimum restarted from the capped ones")
    if "robust" in rep:
        ax.plot(rep["robust"]["burn_time"], rep["robust"]["objective"], "kP", ms=8,
                label="robust optimum")
    ax.set_xlabel("burn time (delta-v time) [s]")
    ax.set_ylabel("objective J")
    ax.set_yscale("log")
    ax.set_xscale("log")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("objective vs burn time (open: tension < T_min while thrusting)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "tradeoff.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
