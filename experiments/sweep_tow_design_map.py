"""Study (a): the tow's safe-design map over tether length l1 and thrust F.

Table 1 debris, the paper's initial attitude (theta, alpha, phi) = (0.1, 0.3, 0) rad,
3000 s of the paper model, on the (l1, F) grid of
``experiments/configs/sweep_tow_design_map.toml``. Each grid point is classified as

- ``slack``: the tether tension drops to <= 0 at some save time;
- ``large swing``: the debris attitude theta + alpha exceeds ``--swing`` rad;
- ``beyond l1*``: l1 > l1*(F), where the straight configuration is unstable and a
  tilted second equilibrium exists;
- ``safe``: none of these,

in that priority. Writes ``design_map.png`` (the regions and the l1*(F) curve),
``design_fields.png`` (peak attitude, peak tether angle, peak fuel angle, minimum
tension), ``summary.json`` and the sweep folder (``sweep/sweep.nc``, resumable).

    python experiments/sweep_tow_design_map.py [--out DIR] [--n-l1 16] [--n-F 12]
                                               [--t-end 3000] [--swing 0.8]
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import config_document
from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm, TwoSlopeNorm
from matplotlib.patches import Patch

import tether_jax  # noqa: F401  (float64)
from tether_jax.studies import parse_config, run_config, unstack_members

CONFIG = Path(__file__).parent / "configs" / "sweep_tow_design_map.toml"
REGIONS = ("safe", "beyond l1*", "large swing", "slack")
COLOURS = ("#4daf4a", "#377eb8", "#ff7f00", "#e41a1c")


def classify(g, swing: float) -> np.ndarray:
    """Region index per grid point (see the module docstring), dims (F, l1)."""
    region = np.zeros(g["slack"].shape, dtype=int)
    region[g["beyond_critical"].values] = 1
    region[g["max_abs_attitude"].values > swing] = 2
    region[g["slack"].values] = 3
    return region


def _edges(x):
    lx = np.log(x)
    mid = 0.5 * (lx[1:] + lx[:-1])
    return np.exp(np.concatenate([[2 * lx[0] - mid[0]], mid, [2 * lx[-1] - mid[-1]]]))


def _critical_line(g):
    lstar = g["l1_critical"].values[:, 0]
    ok = np.isfinite(lstar) & (lstar > 0)
    return lstar[ok], g["F"].values[ok]


def plot_map(g, region, out: Path, title: str, regions=REGIONS, colours=COLOURS) -> None:
    """``design_map.png``: the ``region`` index of every grid point over ``(l1, F)`` (log
    axes), with the critical length ``l1*(F)``."""
    F, l1 = g["F"].values, g["l1"].values
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    cmap = ListedColormap(colours)
    ax.pcolormesh(_edges(l1), _edges(F), region, cmap=cmap,
                  norm=BoundaryNorm(np.arange(-0.5, len(regions)), cmap.N))
    ax.plot(*_critical_line(g), "k-", lw=2, label="l1*(F)")
    ax.set(xscale="log", yscale="log", xlabel="tether length l1 [m]", ylabel="thrust F [N]",
           title=title)
    handles = [Patch(color=c, label=r) for c, r in zip(colours, regions, strict=True)]
    ax.legend(handles=[*handles, ax.lines[0]], loc="lower right", framealpha=0.9)
    ax.set_xlim(_edges(l1)[0], _edges(l1)[-1])
    fig.savefig(out / "design_map.png", dpi=130)
    plt.close(fig)


def plot_field_grid(g, fields, out: Path, suptitle: str, *, mask=None,
                    slack_contour: bool = True) -> None:
    """``design_fields.png``: four ``(values, label, norm)`` fields over ``(l1, F)`` (norm
    ``"two"``: diverging about 0), ``mask`` points blank, ``l1*(F)`` dashed, and the
    slack boundary (min tension = 0) when ``slack_contour`` and the grid crosses it."""
    F, l1 = g["F"].values, g["l1"].values
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True, sharex=True,
                             sharey=True)
    T = g["min_tension"].values
    for ax, (v, label, norm) in zip(axes.flat, fields, strict=True):
        cm = "viridis"
        if norm == "two":
            lim = max(abs(np.nanmin(v)), 1e-6)
            norm, cm = TwoSlopeNorm(0.0, vmin=-lim, vmax=max(np.nanmax(v), 1e-6)), "RdBu"
        v = v if mask is None else np.where(mask, np.nan, v)
        m = ax.pcolormesh(_edges(l1), _edges(F), v, norm=norm, cmap=cm)
        fig.colorbar(m, ax=ax, label=label)
        if slack_contour and (T <= 0).any() and (T > 0).any():
            ax.contour(l1, F, T, levels=[0.0], colors="k", linewidths=1.5)
        ax.plot(*_critical_line(g), "w--", lw=1.5)
        ax.set(xscale="log", yscale="log", title=label)
    for ax in axes[1]:
        ax.set_xlabel("tether length l1 [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("thrust F [N]")
    fig.suptitle(suptitle)
    fig.savefig(out / "design_fields.png", dpi=110)
    plt.close(fig)


def map_title(cfg) -> str:
    """The design map's title from the run's own settings: model, horizon, initial angles."""
    p = {**cfg.model.parameters, **cfg.fixed}
    q0 = ", ".join(f"{p[k]:g}" for k in ("theta0", "alpha0", "phi0"))
    return (f"Slosh tow ({cfg.options['variant']} model): design regions "
            f"({cfg.options['t_end']:g} s, q0 = ({q0}) rad)")


def plot_fields(g, out: Path) -> None:
    fields = [(g["max_abs_attitude"].values, "max |theta + alpha| [rad]", None),
              (g["max_abs_alpha"].values, "max |alpha| [rad]", None),
              (g["max_abs_phi"].values, "max |phi| [rad]", LogNorm()),
              (g["min_tension"].values, "min tension [N]", "two")]
    plot_field_grid(g, fields, out, "black: slack boundary (min tension = 0); white dashed: "
                    "l1*(F)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/sweep_tow_design_map")
    ap.add_argument("--n-l1", type=int, default=None, help="grid points in l1 (config: 16)")
    ap.add_argument("--n-F", type=int, default=None, help="grid points in F (config: 12)")
    ap.add_argument("--t-end", type=float, default=None, help="horizon [s] (config: 3000)")
    ap.add_argument(
        "--swing",
        type=float,
        default=0.8,
        help="large-swing threshold on max |theta + alpha| [rad]",
    )
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    doc = config_document(CONFIG, {("grid", "l1", "num"): args.n_l1,
                                   ("grid", "F", "num"): args.n_F,
                                   ("model", "t_end"): args.t_end})
    cfg = parse_config(doc, source=str(CONFIG))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = run_config(cfg, out_dir=out / "sweep", progress=not args.quiet)
    g = unstack_members(res.dataset)  # dims (F, l1)
    region = classify(g, args.swing)
    plot_map(g, region, out, map_title(cfg))
    plot_fields(g, out)
    F = g["F"].values
    summary = {
        "members": res.n_members,
        "failed": res.n_failed,
        "swing_threshold_rad": args.swing,
        "t_end_s": cfg.options["t_end"],
        "region_counts": {r: int((region == i).sum()) for i, r in enumerate(REGIONS)},
        "slack_members": int(g["slack"].values.sum()),
        "beyond_critical_members": int(g["beyond_critical"].values.sum()),
        "l1_critical_by_F": {
            f"{f:.4g}": (float(v) if np.isfinite(v) else None)
            for f, v in zip(F, g["l1_critical"].values[:, 0], strict=True)
        },
        # the longest safe tether at each thrust (None: no safe point on the grid)
        "longest_safe_l1_by_F": {
            f"{f:.4g}": (float(g["l1"].values[row == 0].max()) if (row == 0).any() else None)
            for f, row in zip(F, region, strict=True)
        },
        "compile_s": res.compile_s,
        "run_s": res.run_s,
        "members_per_s": res.members_per_s,
        "n_devices": res.n_devices,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: summary[k] for k in ("members", "failed", "region_counts")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
