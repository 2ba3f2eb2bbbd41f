"""The spatial tow beyond the paper: out-of-plane disturbance, slack and snap, tether mass.

(a) beta0 = 0.1 rad on the paper's cases (l1 = 30 m and 300 m, F = 2 N, theta0 = 0.1,
    alpha0 = 0.3): what goes into the in-plane swing and the fuel;
(b) a tow started with a slack tether (0.5 m short): snap load vs EA and damping, minimum
    tug-debris distance;
(d) when the tether's mass matters: beads vs massless elastic at l1 = 30, 300, 1000 m.

Usage: ``python experiments/spatial_tow.py --out out/spatial_tow [--quick]``; writes
``summary.json``.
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


def tether_mass(t_end, n_out, density=0.01):
    """Beads vs massless at three lengths (linear density [kg/m], EA = 1e4 N)."""
    rows = []
    for l1 in (30.0, 300.0, 1000.0):
        p = TowParams(l1=l1, F=2.0)
        line = TetherLine(EA=1e4, tether_mass=density * l1, beads=3)
        a0 = [0.1, 0.3, 0.0, 0.0, 0.0]
        el = simulate_spatial(p, a0, line=line, tether="elastic", t_end=t_end, n_out=n_out)
        bd = simulate_spatial(p, a0, line=line, tether="beads", t_end=t_end, n_out=n_out)
        d = np.max(np.abs(np.asarray(bd.angles[:, :3] - el.angles[:, :3])), axis=0)
        rows.append({
            "l1": l1, "tether_mass": density * l1, "success": bool(el.success & bd.success),
            "max_diff_theta_alpha_phi": d.tolist(),
            "tension_at_tug_massless_vs_beads": [float(el.tension[-1]), float(bd.tension[-1])],
        })
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/spatial_tow")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    q = args.quick
    summary = {
        "a_out_of_plane": out_of_plane(600.0 if q else 3000.0, 61 if q else 301),
        "b_slack_and_snap": slack_and_snap(60.0 if q else 200.0, 61, q),
        "d_tether_mass": tether_mass(20.0 if q else 60.0, 21),
    }
    path = os.path.join(args.out, "summary.json")
    with open(path, "w") as fh:
        json.dump(summary, fh, indent=1)
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    _ = tj  # float64 on at import
    main()
