"""Deployment paper (Sazonov 2006) at small scale: Figs. 1-13 and the printed claims.

Runs, on J2 gravity + GOST-2004 atmosphere (F10.7 = F81 = 150, Ap = 12 as the paper; the
paper used the 8x8 geopotential and GOST 25645.115-84; ``--quick`` defaults to the one-layer
exponential atmosphere, cheaper to compile):

- two-mass model (Sec. 3, Figs. 3-6): scenario 1 (stage times, tension jumps at t1, t3, t4,
  where the smallest tension occurs) and scenario 2 (stage-1 duration, minimum reel-out
  rate, l1 and the tension after t1: the "about 0.07 N at about 1 km" claim);
- N-mass model with bead insertion (Sec. 5, Figs. 9-12): both scenarios at N_max points,
  insertion times vs the law, length error, slack;
- the deployed tether of Sec. 4 (Fig. 7): tension profile T_i, T_1 vs the "about 2.7 N",
  chain deviation d for several N.

Writes PNG figures, CSV series and ``summary.json`` to ``--out DIR``. ``--quick`` (about 1-2
minutes on 2 cores) shortens the N-mass horizons (N_max = 20 to 3500 s, deployed N = 40
for a quarter orbit) and skips scenario 2 with insertion.

Run: ``python experiments/deploy_figures.py --out out/deploy_figures [--quick]``.
"""

import argparse
import csv
import dataclasses
import json
import math
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np

import tether_jax  # noqa: F401  (float64)
from tether_jax.environment import ExponentialAtmosphere, GOSTAtmosphere, J2Gravity
from tether_jax.tether import (
    Diagnostics,
    OrbitParams,
    chain_diagnostics,
    default_environment,
    deploy,
    paper_deployed,
    paper_deployment,
    simulate_chain,
)
from tether_jax.tether.plotting import plot_diagnostics

RTOL, ATOL = 1e-10, 1e-9
FIELDS = tuple(f.name for f in dataclasses.fields(Diagnostics))  # the CSV columns


def _environment(atmosphere: str):
    orbit = OrbitParams()
    if atmosphere == "gost":
        atm = GOSTAtmosphere(f107=150.0, f81=150.0, kp=8.0 / 3.0)  # Ap = 12
    else:
        atm = ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3)
    return default_environment(orbit, gravity=J2Gravity(), atmosphere=atm)


def _write_series(out: pathlib.Path, name: str, diag) -> None:
    cols = [np.asarray(getattr(diag, f)) for f in FIELDS]
    with open(out / f"{name}.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(FIELDS)
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.10g}" for v in row])


def _figure(out: pathlib.Path, name: str, diag, title: str, t_max=None) -> None:
    import matplotlib.pyplot as plt

    if t_max is not None:
        keep = np.asarray(diag.t) <= t_max
        diag = jax.tree.map(lambda x: np.asarray(x)[keep], diag)
    fig, _ = plot_diagnostics(diag, title)
    fig.savefig(out / f"{name}.png", dpi=90)
    plt.close(fig)


def _grid(t_end: float, k: int, extra=()) -> jnp.ndarray:
    """``k`` equally spaced times on [0, t_end] plus the given switch times (sorted)."""
    pts = np.union1d(np.linspace(0.0, t_end, k), [x for x in extra if 0.0 < x < t_end])
    return jnp.asarray(pts)


def _tension_jumps(model, res, times) -> dict:
    """Satellite-end tension just before / after each law switch, same state."""
    out = {}
    ts = np.asarray(res.ts)
    for name, tk in times.items():
        i = int(np.argmin(np.abs(ts - tk)))
        if abs(ts[i] - tk) > 1e-9:
            continue
        y = jax.tree.map(lambda x, i=i: x[i], res.states)
        cfg = res.config_at(i)
        k = int(cfg.first) - 1
        before = float(model.tensions_and_accelerations(tk - 1e-6, y, cfg)[0][k])
        after = float(model.tensions_and_accelerations(tk + 1e-6, y, cfg)[0][k])
        out[name] = {"t": float(tk), "before_N": before, "after_N": after, "jump_N": after - before}
    return out


def _law_insertion_times(law, phase, a: float, lam: float, count: int) -> list[float]:
    """Times at which the law's length reaches k a + lambda (k = 1..count), by bisection.

    Without the 0.05 mm length jumps of (27) these would be the insertion times.
    """
    ts = np.linspace(0.0, float(law.stage_times(phase)[3]), 20001)
    ls = np.asarray(jax.vmap(lambda t: law.profile(t, phase)[0])(jnp.asarray(ts)))
    out = []
    for k in range(1, count + 1):
        target = k * a + lam
        j = int(np.searchsorted(ls, target))
        if j == 0 or j >= len(ts):
            break
        lo, hi = ts[j - 1], ts[j]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if float(law.profile(mid, phase)[0]) < target:
                lo = mid
            else:
                hi = mid
        out.append(0.5 * (lo + hi))
    return out


def two_body(env, out: pathlib.Path, k_out: int) -> dict:
    """Figs. 3-6: both scenarios on the two-mass model, to t4 + 1000 s."""
    summary = {}
    m_red = 6300.0 * 17.0 / 6317.0
    # scenario 1
    model, y0 = paper_deployment("1", n_max=2, environment=env)
    law = model.law
    st = [float(x) for x in law.stage_times(law.initial_phase())]
    t_end = st[3] + 1000.0
    ts = _grid(t_end, k_out, st + [st[0] + 200.0])
    t0 = time.perf_counter()
    res = deploy(model, y0, ts, rtol=RTOL, atol=ATOL)
    diag = chain_diagnostics(model, res)
    wall = time.perf_counter() - t0
    jumps = _tension_jumps(model, res, {"t1": st[0], "t3": st[2], "t4": st[3]})
    dl = {"t1": 0.0 - law.w0, "t3": law.w1 - 0.0, "t4": 0.0 - law.w1}
    for name, j in jumps.items():
        j["expected_jump_N"] = float(-m_red * dl[name])  # (16): Delta T = -m Delta l''
    tmin = np.asarray(diag.tension_min)
    i_min = int(np.argmin(tmin))
    summary["scenario1"] = {
        "stage_times_s": st,
        "t_end_s": t_end,
        "wall_s": wall,
        "tension_jumps": jumps,
        "min_tension_N": float(res.min_tension),
        "min_tension_grid_t_s": float(ts[i_min]),
        "tension_after_t1_N": jumps["t1"]["after_N"],
        "length_at_t1_m": float(law.initial_phase().l1),
        "final_tension_N": float(diag.tension_satellite[-1]),
        "max_abs_phi_deg": float(np.degrees(np.max(np.abs(np.asarray(diag.phi))))),
        "max_length_error_m": float(res.max_length_error),
        "slack": bool(res.slack),
    }
    _write_series(out, "two_body_scenario1", diag)
    _figure(out, "fig3_two_body_scenario1", diag, "Scenario 1, two-mass model (Fig. 3)")
    _figure(
        out,
        "fig4_two_body_scenario1_initial",
        diag,
        "Scenario 1, two-mass model, initial part (Fig. 4)",
        t_max=3000.0,
    )
    # scenario 2: first run locates t1, the second puts t1 (and the later switches) on
    # the output grid (same shapes: no recompilation)
    model2, y02 = paper_deployment("2", n_max=2, environment=env)
    law2 = model2.law
    ts2 = _grid(36000.0, k_out)
    res2 = deploy(model2, y02, ts2, rtol=RTOL, atol=ATOL)
    st2 = [float(x) for x in law2.stage_times(res2.phase)]
    t_end2 = st2[3] + 1000.0
    grid = np.linspace(0.0, t_end2, k_out)
    for tk in st2[:4:2] + st2[3:]:  # t1, t3, t4 replace their nearest grid points
        grid[int(np.argmin(np.abs(grid[1:-1] - tk))) + 1] = tk
    ts2 = jnp.asarray(np.sort(grid))
    t0 = time.perf_counter()
    res2 = deploy(model2, y02, ts2, rtol=RTOL, atol=ATOL)
    diag2 = chain_diagnostics(model2, res2)
    wall2 = time.perf_counter() - t0
    stage1 = np.asarray(res2.tension_control)
    rate = np.asarray(diag2.length_rate)
    i_vmin = int(np.argmin(np.where(stage1, rate, np.inf)))
    jumps2 = _tension_jumps(model2, res2, {"t1": st2[0], "t3": st2[2], "t4": st2[3]})
    if "t1" in jumps2:  # before t1 the tension is the prescribed T0, not the cruise law's
        j = jumps2["t1"]
        j["before_N"] = float(law2.tension)
        j["jump_N"] = j["after_N"] - j["before_N"]
    summary["scenario2"] = {
        "stage_times_s": st2,
        "t_end_s": t_end2,
        "wall_s": wall2,
        "stage1_duration_s": st2[0],
        "stage1_ratio_to_scenario1": st2[0] / st[0],
        "l1_m": float(res2.phase.l1),
        "min_rate_stage1_m_s": float(rate[i_vmin]),
        "min_rate_t_s": float(ts2[i_vmin]),
        "tension_jumps": jumps2,
        "tension_after_t1_N": jumps2.get("t1", {}).get("after_N"),
        "min_tension_N": float(res2.min_tension),
        "slack": bool(res2.slack),
        "max_length_error_m": float(res2.max_length_error),
    }
    _write_series(out, "two_body_scenario2", diag2)
    _figure(out, "fig5_two_body_scenario2", diag2, "Scenario 2, two-mass model (Fig. 5)")
    _figure(
        out,
        "fig6_two_body_scenario2_initial",
        diag2,
        "Scenario 2, two-mass model, initial part (Fig. 6)",
        t_max=4000.0,
    )
    return summary


def chain_deployment(env, out: pathlib.Path, scenario: str, n_max: int, t_end, k_out: int) -> dict:
    """Figs. 9-12: deployment with bead insertion (N grows from 2 to n_max)."""
    model, y0 = paper_deployment(scenario, n_max=n_max, environment=env)
    law = model.law
    sysm = model.system
    ph = law.initial_phase()
    st = [float(x) for x in law.stage_times(ph)] if scenario == "1" else []
    if t_end is None:
        t_end = (st[3] if st else 33000.0) + 1000.0
    ts = _grid(t_end, k_out, st)
    t0 = time.perf_counter()
    res = deploy(model, y0, ts, rtol=RTOL, atol=ATOL)
    diag = chain_diagnostics(model, res)
    wall = time.perf_counter() - t0
    ins = [float(x) for x in np.asarray(res.insertion_times) if np.isfinite(x)]
    a, lam = float(sysm.segment_length), float(sysm.insertion_offset)
    entry = {
        "n_max": n_max,
        "t_end_s": float(t_end),
        "wall_s": wall,
        "num_steps": int(res.num_steps),
        "insertions": len(ins),
        "insertion_times_s": ins,
        "final_num_points": int(diag.num_points[-1]),
        "min_tension_N": float(res.min_tension),
        "slack": bool(res.slack),
        "max_length_error_m": float(res.max_length_error),
        "max_d_m": float(np.max(np.asarray(diag.d))),
        "max_abs_x_m": float(np.max(np.abs(np.asarray(diag.x)))),
        "max_abs_y_m": float(np.max(np.abs(np.asarray(diag.y)))),
        "success": bool(res.success),
    }
    if scenario == "1":
        ref = _law_insertion_times(law, ph, a, lam, len(ins))
        entry["law_insertion_times_s"] = ref
        entry["max_insertion_time_diff_s"] = (
            float(np.max(np.abs(np.array(ins) - ref))) if ins else None
        )
        entry["tension_jumps"] = _tension_jumps(model, res, {"t1": st[0], "t3": st[2], "t4": st[3]})
    else:
        entry["stage1_duration_s"] = float(res.phase.t1)
        entry["l1_m"] = float(res.phase.l1)
        stage1 = np.asarray(res.tension_control)
        entry["min_rate_stage1_m_s"] = float(
            np.min(np.where(stage1, np.asarray(diag.length_rate), np.inf))
        )
    name = f"chain_scenario{scenario}_N{n_max}"
    _write_series(out, name, diag)
    fig = "fig9" if scenario == "1" else "fig11"
    _figure(out, f"{fig}_{name}", diag, f"Scenario {scenario}, N_max = {n_max} (Fig. {fig[3:]})")
    return entry


def deployed_chain(env, out: pathlib.Path, n: int, t_end: float, k_out: int) -> dict:
    """Fig. 7: the deployed chain of Sec. 4 (radial start, fixed lengths)."""
    model, y0 = paper_deployed(n, environment=env)
    t0 = time.perf_counter()
    res = simulate_chain(model, y0, jnp.linspace(0.0, t_end, k_out), rtol=RTOL, atol=ATOL)
    diag = chain_diagnostics(model, res)
    wall = time.perf_counter() - t0
    T0, _ = model.tensions_and_accelerations(0.0, y0, model.initial_config())
    T0 = np.asarray(T0)
    t1, tn = np.asarray(diag.tension_satellite), np.asarray(diag.tension_capsule)
    _write_series(out, f"deployed_N{n}", diag)
    with open(out / f"deployed_N{n}_tension_profile_t0.csv", "w", encoding="utf-8") as fh:
        fh.write("segment,arc_length_from_satellite_m,tension_N\n")
        a = float(model.system.segment_length)
        for i, t in enumerate(T0):
            fh.write(f"{i + 1},{(i + 0.5) * a:.3f},{t:.10g}\n")
    _figure(out, f"fig7_deployed_N{n}", diag, f"Deployed chain, N = {n} (Fig. 7)")
    return {
        "n": n,
        "t_end_s": t_end,
        "wall_s": wall,
        "T1_t0_N": float(T0[0]),
        "TN_t0_N": float(T0[-1]),
        "T1_mean_N": float(np.mean(t1)),
        "TN_mean_N": float(np.mean(tn)),
        "T1_range_N": [float(t1.min()), float(t1.max())],
        "T1_gt_TN_always": bool(np.all(t1 > tn)),
        "tension_monotone_t0": bool(np.all(np.diff(T0) < 0)),
        "d_max_m": float(np.max(np.asarray(diag.d))),
        "d_mean_m": float(np.mean(np.asarray(diag.d))),
        "max_abs_phi_deg": float(np.degrees(np.max(np.abs(np.asarray(diag.phi))))),
        "slack": bool(res.slack),
    }


def _tension_profile_figure(out: pathlib.Path, deployed: dict) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for n in deployed:
        data = np.loadtxt(out / f"deployed_N{n}_tension_profile_t0.csv", delimiter=",", skiprows=1)
        ax.plot(data[:, 1] / 1e3, data[:, 2], ".-", lw=0.8, label=f"N = {n}")
    ax.axhline(2.7, color="k", ls=":", lw=0.8, label="paper: about 2.7 N")
    ax.set_xlabel("distance from satellite [km]")
    ax.set_ylabel("T_i [N] at t = 0")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "deployed_tension_profile.png", dpi=90)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/deploy_figures", help="output folder")
    ap.add_argument("--quick", action="store_true", help="short horizons, fewer N")
    ap.add_argument(
        "--atmosphere",
        choices=("gost", "exponential"),
        default=None,
        help="default: gost (the paper's kind), exponential with --quick (cheaper to compile)",
    )
    args = ap.parse_args(argv)
    if args.atmosphere is None:
        args.atmosphere = "exponential" if args.quick else "gost"
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    env = _environment(args.atmosphere)
    period = 2.0 * math.pi / float(OrbitParams().mean_motion())
    summary = {
        "quick": args.quick,
        "atmosphere": args.atmosphere,
        "gravity": "J2",
        "rtol": RTOL,
        "atol": ATOL,
        "orbital_period_s": period,
    }
    k_out = 401 if args.quick else 1601
    summary.update(two_body(env, out, k_out))
    if args.quick:
        chains = [("1", 20, 3500.0)]
        deployed_ns, t_dep = (40,), 0.25 * period
    else:
        chains = [("1", 40, None), ("2", 40, None), ("1", 20, None)]
        deployed_ns, t_dep = (20, 40, 80), period
    summary["chain"] = {
        f"scenario{s}_N{n}": chain_deployment(env, out, s, n, te, k_out) for s, n, te in chains
    }
    summary["deployed"] = {
        n: deployed_chain(env, out, n, t_dep, 201 if args.quick else 541) for n in deployed_ns
    }
    _tension_profile_figure(out, summary["deployed"])
    summary["paper_claims"] = _claims(summary)
    summary["total_wall_s"] = time.perf_counter() - t_start
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _claims(s: dict) -> dict:
    """The printed claims next to our numbers."""
    s1, s2 = s["scenario1"], s["scenario2"]
    dep40 = s["deployed"].get(40, {})
    return {
        "deployed_tension_about_2.7N": {
            "paper": 2.7,
            "eq13_massless_N": 3
            * 6300.0
            * 17.0
            / 6317.0
            * float(OrbitParams().mean_motion()) ** 2
            * 31000.0,
            "N40_T1_t0_N": dep40.get("T1_t0_N"),
            "N40_TN_t0_N": dep40.get("TN_t0_N"),
            "N40_T1_mean_N": dep40.get("T1_mean_N"),
        },
        "first_stage_ends_near_1km_at_about_0.07N": {
            "scenario1": {"l1_m": s1["length_at_t1_m"], "T_after_t1_N": s1["tension_after_t1_N"]},
            "scenario2": {"l1_m": s2["l1_m"], "T_after_t1_N": s2["tension_after_t1_N"]},
        },
        "scenario2_stage1_more_than_4x_scenario1": {"ratio": s2["stage1_ratio_to_scenario1"]},
        "scenario1_smallest_tension_at_t1": {
            "min_tension_N": s1["min_tension_N"],
            "T_after_t1_N": s1["tension_after_t1_N"],
            "min_on_grid_at_s": s1["min_tension_grid_t_s"],
        },
        "T1_gt_TN": {str(n): d["T1_gt_TN_always"] for n, d in s["deployed"].items()},
    }


if __name__ == "__main__":
    res = main()
    print(json.dumps(res["paper_claims"], indent=1))
    print(f"total {res['total_wall_s']:.1f} s")
