"""Experiment (c) of the spatial tow: the safe-design map with the elastic tether.

Study (a)'s map (``sweep_tow_design_map.py``: Table 1 debris, (theta, alpha, phi) =
(0.1, 0.3, 0) rad at rest, a grid over the tether length l1 and the thrust F) recomputed
with the spatial model's elastic Kelvin-Voigt tether (``variant = "spatial"``, ``tether =
"elastic"``, EA and damping in ``experiments/configs/spatial_design_map.toml``), which
keeps integrating through slack and snap. Regions as study (a) (priority slack > large
swing > beyond l1* > safe), with ``slack`` now a located slack interval (the tension at
the tug reaches 0 on the solution, not only on the save grid) and ``failed`` where the
run did not reach t_end (segment or step budget). New fields: the snap load
``max_tension`` (located between steps) as a multiple of the steady tension
``F (m2 + m3) / M`` and the located minimum tug-debris distance ``min_tug_debris_distance``.
Writes ``design_map.png``, ``design_fields.png``, ``summary.json`` and the sweep folder.

    python experiments/spatial_design_map.py [--out DIR] [--n-l1 6] [--n-F 5]
                                             [--t-end 1000] [--EA 1e5] [--swing 0.8]
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
from _common import config_document, jsonable
from matplotlib.colors import LogNorm
from sweep_tow_design_map import plot_field_grid, plot_map
from sweep_tow_design_map import classify as planar_classify

import tether_jax  # noqa: F401  (float64)
from tether_jax.studies import parse_config, run_config, unstack_members
from tether_jax.tow import TowParams

CONFIG = Path(__file__).parent / "configs" / "spatial_design_map.toml"
REGIONS = ("safe", "beyond l1*", "large swing", "slack", "failed")
COLOURS = ("#4daf4a", "#377eb8", "#ff7f00", "#e41a1c", "#777777")


def classify(g, swing: float) -> np.ndarray:
    """Region index per grid point (module docstring), dims (F, l1): the planar map's
    regions, and 4 where the solve failed."""
    region = planar_classify(g, swing)
    region[~g["success"].values] = 4
    return region


def steady_tension(g):
    """``F (m2 + m3) / M`` [N] per grid point."""
    p = TowParams()  # the sweep keeps the Table 1 masses
    F = g["F"].values[:, None] * np.ones_like(g["max_tension"].values)
    return F * float((p.m2 + p.m3) / p.total_mass)


def plot(g, region, out: Path, title: str) -> None:
    plot_map(g, region, out, title, REGIONS, COLOURS)
    snap = g["max_tension"].values / steady_tension(g)
    dist = g["min_tug_debris_distance"].values - g["l1"].values[None, :]
    fields = [
        (g["max_abs_attitude"].values, "max |theta + alpha| [rad]", None),
        (g["max_abs_phi"].values, "max |phi| [rad]", LogNorm()),
        (snap, "max tension / steady tension F (m2+m3)/M", LogNorm()),
        (dist, "min tug-debris distance - l1 [m] (taut: ~ x1 + stretch)", None),
    ]
    plot_field_grid(g, fields, out, "spatial tow, elastic tether (grey: failed); white "
                    "dashed: l1*(F)", mask=region == 4, slack_contour=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/spatial_design_map")
    ap.add_argument("--n-l1", type=int, default=None, help="grid points in l1 (config: 6)")
    ap.add_argument("--n-F", type=int, default=None, help="grid points in F (config: 5)")
    ap.add_argument("--t-end", type=float, default=None, help="horizon [s] (config: 1000)")
    ap.add_argument("--EA", type=float, default=None, help="axial stiffness [N] (config: 1e5)")
    ap.add_argument("--swing", type=float, default=0.8,
                    help="large-swing threshold on max |theta + alpha| [rad]")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    doc = config_document(CONFIG, {("grid", "l1", "num"): args.n_l1,
                                   ("grid", "F", "num"): args.n_F,
                                   ("model", "t_end"): args.t_end,
                                   ("fixed", "EA"): args.EA})
    n = doc["grid"]["l1"]["num"] * doc["grid"]["F"]["num"]
    doc["sweep"]["chunk_size"] = min(doc["sweep"]["chunk_size"], n)
    cfg = parse_config(doc, source=str(CONFIG))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = run_config(cfg, out_dir=out / "sweep", progress=not args.quiet)
    g = unstack_members(res.dataset)  # dims (F, l1)
    region = classify(g, args.swing)
    EA = cfg.fixed.get("EA")
    plot(g, region, out, f"spatial tow, elastic tether EA = {EA:g} N: design regions "
                         f"({cfg.options['t_end']:g} s)")
    F, l1 = g["F"].values, g["l1"].values
    snap = g["max_tension"].values / steady_tension(g)
    summary = {
        "members": res.n_members, "failed": res.n_failed, "EA_N": EA,
        "tether_damping_Ns": cfg.fixed.get("tether_damping"),
        "t_end_s": cfg.options["t_end"], "swing_threshold_rad": args.swing,
        "region_counts": {r: int((region == i).sum()) for i, r in enumerate(REGIONS)},
        "F_N": F, "l1_m": l1,
        "region": [[REGIONS[k] for k in row] for row in region],
        "max_tension_N": g["max_tension"].values,
        "snap_factor": snap,
        "min_tension_N": g["min_tension"].values,
        "min_tug_debris_distance_m": g["min_tug_debris_distance"].values,
        "max_abs_attitude_rad": g["max_abs_attitude"].values,
        "collision": g["collision"].values,
        "num_steps": g["num_steps"].values,
        "longest_safe_l1_by_F": {
            f"{f:.4g}": (float(l1[row == 0].max()) if (row == 0).any() else None)
            for f, row in zip(F, region, strict=True)
        },
        "compile_s": res.compile_s, "run_s": res.run_s,
    }
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=1) + "\n")
    print(json.dumps(jsonable({k: summary[k] for k in ("members", "failed", "region_counts",
                                                       "compile_s", "run_s")})))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
