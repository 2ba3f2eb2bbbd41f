"""Reproduce the slosh-tow paper's figures (Aslanov & Yudintsev, Figs. 3a, 3b, 4a, 4b, 5).

    python experiments/tow_figures.py [--out out/tow_figures] [--quick]

Writes one PNG and one CSV per figure plus ``summary.json`` with the numbers quoted in
experiments/README.md. Public API only.
"""

import argparse
import json
import os

import equinox as eqx
import jax
import jax.numpy as jnp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import tether_jax as tj  # noqa: E402  (float64 on at import)
from tether_jax.tow import TowParams  # noqa: E402


def _save(fig, out, name, header, cols):
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"{name}.png"), dpi=120)
    plt.close(fig)
    np.savetxt(
        os.path.join(out, f"{name}.csv"),
        np.column_stack(cols),
        delimiter=",",
        header=",".join(header),
        comments="",
    )


def fig3a(out, n=721):
    """Q_alpha(alpha) at theta = phi = 0, l1 = 900 m, F = 0.3 N."""
    p = TowParams(l1=900.0, F=0.3)
    alphas = jnp.linspace(-np.pi / 2, np.pi / 2, n)
    Q = jax.vmap(lambda a: tj.tow.generalised_forces(p, jnp.array([0.0, a, 0.0]))[1])(alphas)
    eqs = tj.tow.equilibria(p)["equilibria"]
    a30 = float(tj.tow.approximate_stationary_alpha(p))
    a, b = (float(x) for x in tj.tow.approximation_coefficients(p))
    F_for_035 = a * np.cos(0.35) / b  # thrust at which (30) would give alpha02 = 0.35
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(alphas, Q)
    ax.axhline(0, color="k", lw=0.8)
    for e in eqs:
        ax.plot(e["alpha"], 0, "o" if e["stable"] else "x", color="C3")
    ax.set_xlabel("alpha [rad]")
    ax.set_ylabel("Q_alpha [N m]")
    ax.set_title("Fig. 3a: l1 = 900 m, F = 0.3 N, theta = phi = 0")
    _save(fig, out, "fig3a_Q_alpha", ["alpha_rad", "Q_alpha_Nm"], [alphas, Q])
    return {
        "alpha02_full": max(e["alpha"] for e in eqs),
        "alpha02_eq30": a30,
        "equilibria_l900": eqs,
        "F_giving_alpha02_0.35_eq30": F_for_035,
    }


def fig3b(out, n=161):
    """Stationary alpha0 against l1 at F = 0.3 N, full model and approximation (30)."""
    p = TowParams(F=0.3)
    lc = float(tj.tow.critical_length(p))
    ls = np.linspace(50.0, 2000.0, n)
    approx = [float(tj.tow.approximate_stationary_alpha(p.replace(l1=float(l1)))) for l1 in ls]
    # continuation of the stable branch from the longest tether down to l1* and below
    start = max(
        tj.tow.equilibria(p.replace(l1=float(ls[-1])))["equilibria"], key=lambda e: e["alpha"]
    )
    qs, res = tj.tow.equilibrium_branch(
        p, jnp.asarray(ls[::-1]), jnp.array([start["theta"], start["alpha"], start["phi"]])
    )
    full = np.asarray(qs[::-1, 1])
    assert float(jnp.max(res)) < 1e-8, "continuation lost the branch"
    full, approx = np.array(full), np.array(approx)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(ls, full, label="full equations (28)")
    ax.plot(ls, np.nan_to_num(approx, nan=0.0), "--", label="approximation (30)")
    ax.axvline(lc, color="k", ls=":", label=f"l1* = {lc:.1f} m")
    ax.set_xlabel("l1 [m]")
    ax.set_ylabel("alpha0 [rad]")
    ax.legend()
    ax.set_title("Fig. 3b: stationary tether angle, F = 0.3 N")
    _save(
        fig, out, "fig3b_alpha0_vs_l1", ["l1_m", "alpha0_full", "alpha0_eq30"], [ls, full, approx]
    )
    i = int(np.argmin(np.abs(ls - 1000.0)))
    return {
        "critical_length_F0.3": lc,
        "critical_length_eq30_F0.3": float(tj.tow.approximate_critical_length(p)),
        "alpha0_full_at_1000m": float(full[i]),
        "alpha0_eq30_at_1000m": float(approx[i]),
        "max_abs_full_minus_eq30": float(np.nanmax(np.abs(full - np.nan_to_num(approx)))),
    }


def _freqs(params_batch):
    w2 = jax.vmap(tj.tow.omega_squared)(params_batch)
    return np.asarray(w2)


def fig4(out, n=200):
    """Natural frequencies against l1 (F = 0.3 N) and against F (l1 = 100 m)."""
    base = TowParams(F=0.3)
    ls = jnp.linspace(10.0, 1000.0, n)
    w2l = _freqs(jax.vmap(lambda l: eqx.tree_at(lambda p: p.l1, base, l))(ls))
    Fs = jnp.linspace(0.05, 5.0, n)
    b100 = base.replace(l1=100.0)
    w2F = _freqs(jax.vmap(lambda F: eqx.tree_at(lambda p: p.F, b100, F))(Fs))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, x, w2, xl, t in (
        (axes[0], ls, w2l, "l1 [m]", "Fig. 4a: F = 0.3 N"),
        (axes[1], Fs, w2F, "F [N]", "Fig. 4b: l1 = 100 m"),
    ):
        lam = np.where(w2 > 0, np.sqrt(np.abs(w2)), np.nan)
        for j in range(3):
            ax.plot(x, lam[:, j], label=f"lambda_{j + 1}")
        ax.set_xlabel(xl)
        ax.set_ylabel("lambda [rad/s]")
        ax.set_title(t)
        ax.legend()
    _save(
        fig,
        out,
        "fig4_frequencies",
        ["l1_m", "w2_1", "w2_2", "w2_3", "F_N", "w2F_1", "w2F_2", "w2F_3"],
        [ls, w2l, Fs, w2F],
    )
    return {
        "omega_sq_l1_10m": w2l[0].tolist(),
        "omega_sq_l1_1000m": w2l[-1].tolist(),
        "omega_sq_F_0.05": w2F[0].tolist(),
        "omega_sq_F_5": w2F[-1].tolist(),
        "first_unstable_l1_on_grid": float(ls[np.argmax(w2l[:, 0] < 0)])
        if np.any(w2l[:, 0] < 0)
        else None,
    }


def fig5(out, t_end=3000.0, n_out=601):
    """Nonlinear vs linearised responses, theta0 = 0.1, alpha0 = 0.3, F = 2 N."""
    q0 = jnp.array([0.1, 0.3, 0.0])
    summary = {}
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex=True)
    for c, l1 in enumerate((30.0, 300.0)):
        p = TowParams(l1=l1, F=2.0)
        nl = tj.tow.simulate(p, q0, t_end=t_end, n_out=n_out, model="paper")
        li = tj.tow.simulate(p, q0, t_end=t_end, n_out=n_out, model="linear")
        for k, name in enumerate(("theta", "alpha", "phi")):
            axes[k, c].plot(nl.ts, nl.q[:, k], label=name)
            axes[k, c].plot(li.ts, li.q[:, k], "--", label=f"{name}_L")
            axes[k, c].set_ylabel(f"{name} [rad]")
            axes[k, c].legend(loc="upper right")
        axes[0, c].set_title(f"case {c + 1}: l1 = {l1:g} m, F = 2 N")
        axes[2, c].set_xlabel("t [s]")
        err = np.abs(np.asarray(nl.q - li.q))
        quarter = n_out // 5
        summary[f"case{c + 1}"] = {
            "l1": l1,
            "max_abs_diff_rad": err.max(axis=0).tolist(),
            "max_abs_diff_first_600s_rad": err[:quarter].max(axis=0).tolist(),
            "peak_nonlinear_rad": np.abs(np.asarray(nl.q)).max(axis=0).tolist(),
            "min_tension_N": float(nl.min_tension),
            "slack": bool(nl.slack),
            "frequencies_rad_s": np.asarray(tj.tow.natural_frequencies(p)).tolist(),
        }
        np.savetxt(
            os.path.join(out, f"fig5_case{c + 1}.csv"),
            np.column_stack([nl.ts, nl.q, li.q, nl.tension]),
            delimiter=",",
            header="t,theta,alpha,phi,theta_L,alpha_L,phi_L,tension",
            comments="",
        )
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig5_linear_vs_nonlinear.png"), dpi=120)
    plt.close(fig)
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/tow_figures")
    ap.add_argument("--quick", action="store_true", help="coarser grids (for the main job/CI)")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    q = a.quick
    summary = {
        "fig3a": fig3a(a.out, 181 if q else 721),
        "fig3b": fig3b(a.out, 40 if q else 161),
        "fig4": fig4(a.out, 60 if q else 200),
        "fig5": fig5(a.out, 3000.0, 301 if q else 601),
    }
    with open(os.path.join(a.out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    return summary


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
