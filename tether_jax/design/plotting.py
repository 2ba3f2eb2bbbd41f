"""Figures of a design report: convergence history and baseline-vs-optimum trajectories.

Report dicts (:func:`tether_jax.design.tow_report`, :func:`tether_jax.design.deploy_report`)
in, ``(fig, axes)`` out. The design core never imports this module.
"""

import matplotlib.pyplot as plt
import numpy as np


def plot_history(report: dict, title: str = ""):
    """Objective, constraint, multiplier and design variables per optimiser step."""
    h = report["history"]
    names = report["names"]
    steps = np.arange(len(h["objective"]))
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    ax = axes[0, 0]
    obj = np.where(np.isfinite(h["objective"]), h["objective"], np.nan)
    ax.semilogy(steps, obj, label="objective")
    ax.axhline(report["baseline"]["objective"], color="k", ls="--", lw=0.8, label="paper baseline")
    ax.axvline(report["optimum"]["step"], color="g", ls=":", lw=0.8, label="best feasible")
    ax.set_xlabel("step")
    ax.set_ylabel("objective")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.plot(steps, h["constraints"][:, 0], label="g = (T_min - softmin T)/T_min")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot(steps, h["multipliers"][:, 0], label="multiplier")
    ax.set_xlabel("step")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    lo, hi = np.asarray(report["bounds"]["lower"]), np.asarray(report["bounds"]["upper"])
    for i, name in enumerate(names):
        ax.plot(steps, (h["x"][:, i] - lo[i]) / (hi[i] - lo[i]), label=name)
    ax.set_xlabel("step")
    ax.set_ylabel("design, fraction of bound range")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.semilogy(steps, h["grad_norm"])
    ax.set_xlabel("step")
    ax.set_ylabel("|grad merit| (unconstrained z)")
    fig.suptitle(title)
    return fig, axes


def plot_grid(report: dict, title: str = ""):
    """Grid search around the optimum: objective of each feasible grid member, sorted,
    with the optimum marked."""
    g = report["grid"]
    obj = np.asarray(g["objective"])
    feas = np.asarray(g["feasible"])
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    order = np.argsort(np.where(feas, obj, np.inf))
    ax.plot(np.arange(feas.sum()), obj[order][: feas.sum()], ".", label="feasible grid points")
    ax.axhline(g["centre_objective"], color="g", ls="--", label="optimum")
    ax.set_xlabel("grid member (sorted)")
    ax.set_ylabel("objective")
    ax.set_yscale("log")
    ax.set_title(f"{title} ({int(feas.sum())}/{obj.size} feasible, "
                 f"confirmed = {g['confirmed']})", fontsize=9)
    ax.legend(fontsize=8)
    return fig, ax


def plot_tow_runs(runs: dict, min_tension: float, title: str = ""):
    """Angles, thrust and tension of several :class:`~tether_jax.design.TowRun` (``{label:
    run}``)."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), constrained_layout=True, sharex=True)
    labels = ("theta [rad]", "alpha [rad]", "phi [rad]")
    for name, r in runs.items():
        t = np.asarray(r.ts)
        q = np.asarray(r.q)
        for k in range(3):
            axes.flat[k].plot(t, q[:, k], lw=0.9, label=name)
            axes.flat[k].set_ylabel(labels[k])
        axes.flat[3].plot(t, np.sum(q * q, axis=1), lw=0.9, label=name)
        axes.flat[4].plot(t, np.asarray(r.thrust), lw=0.9, label=name)
        axes.flat[5].plot(t, np.asarray(r.tension), lw=0.9, label=name)
    axes.flat[3].set_ylabel("theta^2 + alpha^2 + phi^2")
    axes.flat[4].set_ylabel("thrust F(t) [N]")
    axes.flat[5].set_ylabel("tension [N]")
    axes.flat[5].axhline(min_tension, color="r", ls="--", lw=0.8, label="T_min")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes.flat[0].legend(fontsize=8)
    axes.flat[5].legend(fontsize=8)
    fig.suptitle(title)
    return fig, axes


def plot_deploy_runs(runs: dict, min_tension: float, title: str = ""):
    """Libration angle, chain deviation and minimum tension of several
    :class:`~tether_jax.design.DeployRun` (``{label: run}``)."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), constrained_layout=True)
    for name, r in runs.items():
        t = np.asarray(r.t) / 3600.0
        axes[0].plot(t, np.degrees(np.asarray(r.phi)), lw=0.9, label=name)
        axes[1].plot(t, np.asarray(r.d), lw=0.9, label=name)
        axes[2].semilogy(t, np.maximum(np.asarray(r.tension_min), 1e-6), lw=0.9, label=name)
        for ax in axes:
            ax.axvline(float(r.t4) / 3600.0, color="grey", ls=":", lw=0.6)
    axes[0].set_ylabel("phi [deg]")
    axes[1].set_ylabel("chain deviation d [m]")
    axes[2].set_ylabel("min tension [N]")
    axes[2].axhline(min_tension, color="r", ls="--", lw=0.8, label="T_min")
    axes[2].set_xlabel("t [h] (dotted: end of deployment t4)")
    axes[0].legend(fontsize=8)
    axes[2].legend(fontsize=8)
    fig.suptitle(title)
    return fig, axes
