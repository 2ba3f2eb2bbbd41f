"""The spatial tow beyond the paper: out-of-plane disturbance, slack and snap, tether mass.

(a) beta0 = 0.1 rad on the paper's cases (l1 = 30 m and 300 m, F = 2 N, theta0 = 0.1,
    alpha0 = 0.3): what goes into the in-plane swing and the fuel;
(b) a tow started with a slack tether (0.5 m short): snap load vs EA and damping, minimum
    tug-debris distance; a swing that slackens it (the smallest alpha0 at which the rigid
    planar tow goes slack, then the elastic tether through the slack interval and the snap);
(d) when the tether's mass matters: beads vs massless elastic at l1 = 30, 300, 1000 m over
    1000 s (several swing periods).
(c), the safe-design map with the elastic tether, is ``spatial_design_map.py``.

Usage: ``python experiments/spatial_tow.py --out out/spatial_tow [--quick] [--only b ...]``;
writes ``summary.json``.
"""

import argparse
import json
import os
import time

import numpy as np

import tether_jax as tj
from tether_jax.tow import TetherLine, TowParams, simulate_spatial


def _peaks(r):
    a = np.abs(np.asarray(r.angles))
    return {k: float(a[:, i].max()) for i, k in enumerate(["theta", "alpha", "phi", "beta", "chi"])}


def out_of_plane(t_end, n_out):
    rows = {}
    for l1 in (30.0, 300.0):
        p = TowParams(l1=l1, F=2.0)
        base = simulate_spatial(p, [0.1, 0.3, 0.0, 0.0, 0.0], t_end=t_end, n_out=n_out)
        dist = simulate_spatial(p, [0.1, 0.3, 0.0, 0.1, 0.0], t_end=t_end, n_out=n_out)
        diff = np.max(np.abs(np.asarray(dist.angles[:, :3] - base.angles[:, :3])), axis=0)
        rows[f"l1={l1:g}"] = {
            "planar_peaks": _peaks(base),
            "disturbed_peaks": _peaks(dist),
            "max_change_theta_alpha_phi": diff.tolist(),
            "min_tension_planar": float(np.min(base.tension)),
            "min_tension_disturbed": float(np.min(dist.tension)),
        }
    return rows


def slack_and_snap(t_end, n_out, quick):
    p = TowParams(l1=30.0, F=2.0)
    eas = (1e3, 1e4) if quick else (1e3, 1e4, 1e5)
    cs = (0.0, 100.0) if quick else (0.0, 100.0, 1000.0)
    rows = []
    for EA in eas:
        for c in cs:
            t0 = time.perf_counter()
            r = simulate_spatial(
                p, [0.1, 0.3, 0.0, 0.05, 0.0], line=TetherLine(EA=EA, tether_damping=c),
                tether="elastic", stretch0=-0.5, t_end=t_end, n_out=n_out,
            )
            n = int(r.num_segments)
            taut = np.asarray(r.segment_taut)[:n]
            peaks = np.asarray(r.segment_max_tension)[:n]
            snaps = [float(peaks[i]) for i in range(1, n) if taut[i] and not taut[i - 1]]
            rows.append({
                "EA": EA, "tether_damping": c, "success": bool(r.success),
                "slack_intervals": int(np.sum(~taut)), "snaps": snaps,
                "max_tension": float(r.max_tension), "max_tension_time": float(r.max_tension_time),
                "min_distance": float(r.min_distance), "collision": bool(r.collision),
                "steady_tension": 2.0 * 3500.0 / 3700.0, "wall_s": time.perf_counter() - t0,
            })
    return rows


def _snap_record(r):
    n = int(r.num_segments)
    taut = np.asarray(r.segment_taut)[:n]
    peaks = np.asarray(r.segment_max_tension)[:n]
    snaps = [float(peaks[i]) for i in range(1, n) if taut[i] and not taut[i - 1]]
    return {"success": bool(r.success), "slack": bool(r.slack),
            "slack_time": float(r.slack_time) if bool(r.slack) else None,
            "slack_intervals": int(np.sum(~taut)), "snaps": snaps,
            "max_tension": float(r.max_tension), "max_tension_time": float(r.max_tension_time),
            "min_distance": float(r.min_distance), "min_distance_time": float(r.min_distance_time),
            "collision": bool(r.collision)}


def swing_slack(t_end, n_out, alphas=(0.6, 0.9, 1.2, 1.5), max_segments=1024):
    """A swing that slackens the tether: the smallest ``alpha0`` (tether angle off the
    thrust axis, at rest, l1 = 30 m, F = 2 N) at which the rigid planar ``paper`` tow's
    tension reaches 0 within ``t_end``, then the same start with the rigid spatial and the
    elastic tether (EA = 1e4, 1e5 N; no damping / c = 1000 N s; started at the rigid
    tension's stretch), which integrate through the slack intervals and the snaps (the
    undamped tug chatters: ``max_segments`` switches)."""
    p = TowParams(l1=30.0, F=2.0)
    scan = []
    for a in alphas:
        pl = tj.tow.simulate(p, [0.1, a, 0.0], t_end=t_end, n_out=n_out, model="paper")
        scan.append({"alpha0": a, "planar_min_tension": float(pl.min_tension),
                     "planar_slack": bool(pl.slack)})
        if bool(pl.slack):
            break
    a = scan[-1]["alpha0"]
    a0 = [0.1, a, 0.0, 0.0, 0.0]
    rig = simulate_spatial(p, a0, t_end=t_end, n_out=n_out)
    rows = {"scan": scan, "alpha0": a,
            "rigid_spatial": {"min_tension": float(np.min(rig.tension)),
                              "slack_time": float(rig.slack_time)}}
    for EA, c in ((1e4, 0.0), (1e5, 0.0), (1e5, 1000.0)):
        r = simulate_spatial(p, a0, line=TetherLine(EA=EA, tether_damping=c), tether="elastic",
                             t_end=t_end, n_out=n_out, max_segments=max_segments)
        rows[f"EA={EA:g},c={c:g}"] = _snap_record(r)
    return rows


def tether_mass(t_end, n_out, density=0.01, max_steps=400_000):
    """Beads vs massless at three lengths (linear density [kg/m], EA = 1e4 N): the largest
    angle differences, the mean and least tension at the tug, the located peak
    tension, the solver steps (the bead modes are stiff: they set the step)."""
    rows = []
    for l1 in (30.0, 300.0, 1000.0):
        p = TowParams(l1=l1, F=2.0)
        line = TetherLine(EA=1e4, tether_mass=density * l1, beads=3)
        a0 = [0.1, 0.3, 0.0, 0.0, 0.0]
        t0 = time.perf_counter()
        el = simulate_spatial(p, a0, line=line, tether="elastic", t_end=t_end, n_out=n_out)
        t1 = time.perf_counter()
        bd = simulate_spatial(p, a0, line=line, tether="beads", t_end=t_end, n_out=n_out,
                              max_steps=max_steps)
        t2 = time.perf_counter()
        d = np.max(np.abs(np.asarray(bd.angles[:, :3] - el.angles[:, :3])), axis=0)
        peaks = lambda r: np.max(np.abs(np.asarray(r.angles[:, :3])), axis=0).tolist()
        rows.append({
            "l1": l1, "tether_mass": density * l1, "t_end": t_end,
            "success": [bool(el.success), bool(bd.success)],
            "max_diff_theta_alpha_phi": d.tolist(),
            "peaks_theta_alpha_phi_massless": peaks(el), "peaks_theta_alpha_phi_beads": peaks(bd),
            "mean_tension_massless_vs_beads": [float(np.mean(el.tension)),
                                               float(np.mean(bd.tension))],
            "min_tension_massless_vs_beads": [float(np.min(el.tension)),
                                              float(np.min(bd.tension))],
            "max_tension_massless_vs_beads": [float(el.max_tension), float(bd.max_tension)],
            "slack_massless_vs_beads": [bool(el.slack), bool(bd.slack)],
            "steps_massless_vs_beads": [int(el.num_steps), int(bd.num_steps)],
            "wall_s_massless_vs_beads": [t1 - t0, t2 - t1],
        })
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/spatial_tow")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=["a", "b", "b_swing", "d"], action="append",
                    help="run only these parts (repeatable; default all)")
    ap.add_argument("--mass-t-end", type=float, default=None,
                    help="horizon of (d) [s] (default 1000, --quick 20)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    q = args.quick
    parts = {
        "a": ("a_out_of_plane", lambda: out_of_plane(600.0 if q else 3000.0, 61 if q else 301)),
        "b": ("b_slack_and_snap", lambda: slack_and_snap(60.0 if q else 200.0, 61, q)),
        "b_swing": ("b_swing_slack", lambda: swing_slack(600.0 if q else 1000.0, 201)),
        "d": ("d_tether_mass", lambda: tether_mass(
            args.mass_t_end or (20.0 if q else 1000.0), 201)),
    }
    summary = {}
    for k in args.only or parts:
        name, fn = parts[k]
        summary[name] = fn()
        print(name, json.dumps(summary[name]), flush=True)
    path = os.path.join(args.out, "summary.json")
    with open(path, "w") as fh:
        json.dump(summary, fh, indent=1)
    return summary


if __name__ == "__main__":
    _ = tj  # float64 on at import
    main()
