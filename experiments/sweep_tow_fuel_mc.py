"""Study (b): Monte-Carlo over the unknown fuel, for two tow designs.

The dispersions of ``experiments/configs/sweep_tow_fuel_mc.toml`` (fuel mass m3 uniform
on [0, 1000] kg, pendulum length l3, hinge x3, initial attitude theta0, alpha0, phi0) are
drawn once and flown with two designs:

- ``paper``: F = 0.3 N, l1 = 300 m (below l1* = 401.5 m at the nominal fuel);
- ``low_thrust``: F = 0.02 N, l1 = 1000 m (far beyond l1*: the tether swings over).

For each: the probability of slack (tension <= 0 at some save time) with its 95% Wilson
interval, the distribution of the peak debris attitude max |theta + alpha| and of the
peak fuel angle max |phi|, and the convergence of these estimates with the sample count
(the running estimate over the first n members). Writes ``convergence.png``,
``peak_swing.png``, ``tension_vs_fuel.png``, ``summary.json`` and one resumable sweep
folder per design.

    python experiments/sweep_tow_fuel_mc.py [--out DIR] [--samples 2000] [--t-end 3000]
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import config_document

import tether_jax  # noqa: F401  (float64)
from tether_jax.studies import parse_config, run_config, running_proportion, wilson_interval

CONFIG = Path(__file__).parent / "configs" / "sweep_tow_fuel_mc.toml"
DESIGNS = {"paper": {"F": 0.3, "l1": 300.0}, "low_thrust": {"F": 0.02, "l1": 1000.0}}


def running_quantile(x: np.ndarray, q: float, ns: np.ndarray) -> np.ndarray:
    return np.array([np.quantile(x[:n], q) for n in ns])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/sweep_tow_fuel_mc")
    ap.add_argument("--samples", type=int, default=None, help="members per design (config: 2000)")
    ap.add_argument("--t-end", type=float, default=None, help="horizon [s] (config: 3000)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    doc = config_document(CONFIG, {("sweep", "samples"): args.samples,
                                   ("model", "t_end"): args.t_end})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    results = {}
    for name, design in DESIGNS.items():
        d = {**doc, "fixed": {**doc.get("fixed", {}), **design}}
        cfg = parse_config(d, source=f"{CONFIG} ({name})")
        results[name] = run_config(cfg, out_dir=out / name, progress=not args.quiet)

    summary = {"samples": None, "designs": {}}
    fig_c, axes_c = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    fig_h, axes_h = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    fig_t, ax_t = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for (name, res), colour in zip(results.items(), ("C0", "C3"), strict=True):
        ds = res.dataset
        ok = ds["success"].values
        slack = ds["slack"].values[ok]
        att = ds["max_abs_attitude"].values[ok]
        phi = ds["max_abs_phi"].values[ok]
        n = slack.size
        summary["samples"] = int(ds.sizes["member"])
        ns, p, lo, hi = running_proportion(slack)
        label = f"{name}: F = {DESIGNS[name]['F']} N, l1 = {DESIGNS[name]['l1']:g} m"
        ax = axes_c[0]
        ax.fill_between(ns, lo, hi, color=colour, alpha=0.25)
        ax.plot(ns, p, color=colour, label=label)
        axes_c[1].plot(ns, running_quantile(att, 0.5, ns), color=colour, label=f"{name} median")
        axes_c[1].plot(
            ns,
            running_quantile(att, 0.95, ns),
            color=colour,
            ls="--",
            label=f"{name} 95th percentile",
        )
        axes_h[0].hist(att, bins=40, color=colour, alpha=0.6, label=label)
        axes_h[1].hist(phi, bins=40, color=colour, alpha=0.6, label=label)
        ax_t.scatter(
            ds["m3"].values[ok], ds["min_tension"].values[ok], s=4, color=colour, label=label
        )
        p_all, lo_all, hi_all = wilson_interval([slack.sum()], [n])
        summary["designs"][name] = {
            **DESIGNS[name],
            "failed": res.n_failed,
            "p_slack": float(p_all[0]),
            "p_slack_wilson95": [float(lo_all[0]), float(hi_all[0])],
            "max_abs_attitude_quantiles": {
                q: float(np.quantile(att, float(q))) for q in ("0.05", "0.5", "0.95")
            },
            "max_abs_phi_quantiles": {
                q: float(np.quantile(phi, float(q))) for q in ("0.05", "0.5", "0.95")
            },
            "min_tension_quantiles": {
                q: float(np.quantile(ds["min_tension"].values[ok], float(q)))
                for q in ("0.05", "0.5", "0.95")
            },
            "p_slack_first_half_vs_all": [
                float(slack[: n // 2].mean()) if n >= 2 else None,
                float(slack.mean()),
            ],
            "compile_s": res.compile_s,
            "run_s": res.run_s,
            "members_per_s": res.members_per_s,
        }
    axes_c[0].set(
        xscale="log",
        xlabel="samples n",
        ylabel="P(slack) estimate, 95% Wilson band",
        title="Convergence of the slack probability",
    )
    axes_c[0].legend()
    axes_c[1].set(
        xscale="log",
        xlabel="samples n",
        ylabel="max |theta + alpha| [rad]",
        title="Convergence of the peak-swing quantiles",
    )
    axes_c[1].legend(fontsize=8)
    axes_h[0].set(
        xlabel="max |theta + alpha| [rad]", ylabel="members", title="Peak debris attitude"
    )
    axes_h[1].set(
        xlabel="max |phi| [rad]", xscale="log", ylabel="members", title="Peak fuel-pendulum angle"
    )
    axes_h[0].legend(fontsize=8)
    ax_t.axhline(0.0, color="k", lw=0.8)
    ax_t.set_yscale("symlog", linthresh=1e-2)
    ax_t.set(
        xlabel="fuel mass m3 [kg]",
        ylabel="min tension [N]",
        title="Minimum tension vs fuel mass (slack below 0)",
    )
    ax_t.legend(fontsize=8, markerscale=3)
    fig_c.savefig(out / "convergence.png", dpi=110)
    fig_h.savefig(out / "peak_swing.png", dpi=110)
    fig_t.savefig(out / "tension_vs_fuel.png", dpi=110)
    for f in (fig_c, fig_h, fig_t):
        plt.close(f)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(
        json.dumps(
            {
                k: {kk: v[kk] for kk in ("p_slack", "p_slack_wilson95")}
                for k, v in summary["designs"].items()
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
