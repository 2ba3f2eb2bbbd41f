"""Study (c): probability of non-positive tension during the first deployment stage.

Scenario 1 of the deployment paper (kinematic law), two-body model, from the push-off
to the end of stage 1 (t1 = (v1 - v0)/w0), with the dispersions of
``experiments/configs/sweep_deploy_stage1_mc.toml``: the initial separation velocity v0
(the law's initial rate, so that (23) holds for every member) and the capsule's
ballistic coefficient before inflation. Reports P(T_min <= 0) with its 95% Wilson
interval and its convergence with the sample count, the distribution of T_min and the
margin P(T_min < --margin N). Writes ``tension_vs_v0.png``, ``convergence.png``,
``summary.json`` and the resumable sweep folder.

    python experiments/sweep_deploy_stage1_mc.py [--out DIR] [--samples 4000] [--margin 0.005]
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import config_document
from matplotlib.colors import LogNorm

import tether_jax  # noqa: F401  (float64)
from tether_jax.studies import parse_config, run_config, running_proportion, wilson_interval

CONFIG = Path(__file__).parent / "configs" / "sweep_deploy_stage1_mc.toml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/sweep_deploy_stage1_mc")
    ap.add_argument("--samples", type=int, default=None, help="members (config: 4000)")
    ap.add_argument(
        "--margin",
        type=float,
        default=0.005,
        help="tension margin [N] for the near-slack probability",
    )
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    doc = config_document(CONFIG, {("sweep", "samples"): args.samples})
    cfg = parse_config(doc, source=str(CONFIG))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = run_config(cfg, out_dir=out / "sweep", progress=not args.quiet)
    ds = res.dataset
    ok = ds["success"].values
    tmin = ds["min_tension"].values[ok]
    v0 = ds["v0"].values[ok]
    cd = ds["c_capsule_initial"].values[ok]
    slack = tmin <= 0.0
    near = tmin < args.margin
    n = tmin.size

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    sc = ax.scatter(v0, tmin * 1e3, c=cd, s=5, norm=LogNorm(), cmap="viridis")
    fig.colorbar(sc, ax=ax, label="capsule ballistic coefficient, stage 1 [m^2/kg]")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(args.margin * 1e3, color="C3", lw=0.8, ls="--", label=f"margin {args.margin} N")
    ax.set(
        xlabel="initial separation velocity v0 [m/s]",
        ylabel="min tension in stage 1 [mN]",
        title="Deployment scenario 1, stage 1: minimum tension",
    )
    ax.legend()
    fig.savefig(out / "tension_vs_v0.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for flags, label, colour in (
        (slack, "P(T_min <= 0)", "C0"),
        (near, f"P(T_min < {args.margin} N)", "C3"),
    ):
        ns, p, lo, hi = running_proportion(flags)
        ax.fill_between(ns, lo, hi, color=colour, alpha=0.25)
        ax.plot(ns, p, color=colour, label=label)
    ax.set(
        xscale="log",
        xlabel="samples n",
        ylabel="estimate, 95% Wilson band",
        title="Convergence of the stage-1 slack probability",
    )
    ax.legend()
    fig.savefig(out / "convergence.png", dpi=120)
    plt.close(fig)

    p, lo, hi = wilson_interval([slack.sum()], [n])
    pm, lom, him = wilson_interval([near.sum()], [n])
    summary = {
        "members": res.n_members,
        "failed": res.n_failed,
        "p_tension_nonpositive": float(p[0]),
        "p_tension_nonpositive_wilson95": [float(lo[0]), float(hi[0])],
        "margin_N": args.margin,
        "p_tension_below_margin": float(pm[0]),
        "p_tension_below_margin_wilson95": [float(lom[0]), float(him[0])],
        "min_tension_quantiles_N": {
            q: float(np.quantile(tmin, float(q))) for q in ("0.0", "0.01", "0.05", "0.5", "0.95")
        },
        "max_abs_phi_rad_quantiles": {
            q: float(np.quantile(ds["max_abs_phi"].values[ok], float(q)))
            for q in ("0.05", "0.5", "0.95")
        },
        "max_d_m_max": float(np.max(ds["max_d"].values[ok])),
        "stage1_duration_s_range": [
            float(ds["stage_end_time"].min()),
            float(ds["stage_end_time"].max()),
        ],
        "compile_s": res.compile_s,
        "run_s": res.run_s,
        "members_per_s": res.members_per_s,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(
        json.dumps(
            {
                k: summary[k]
                for k in (
                    "members",
                    "failed",
                    "p_tension_nonpositive",
                    "p_tension_nonpositive_wilson95",
                    "p_tension_below_margin",
                )
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
