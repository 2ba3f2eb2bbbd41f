"""Figures in the style of the paper's Figs. 1-13 (matplotlib; the core never imports this).

Left column: x, y, z [m] and K; right column: phi [deg], T_min/T_max (and T_1, T_{N-1}),
the reel-out rate l' and the chain deviation d.
"""

import numpy as np

from ._diagnostics import Diagnostics


def plot_diagnostics(diag: Diagnostics, title: str = ""):
    """Plot a :class:`Diagnostics` as two columns of panels.

    Args:
        diag: diagnostics along a run.
        title: figure title.

    Returns:
        ``(fig, axes)``, axes of shape ``(4, 2)``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(diag.t)
    fig, ax = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for k, (name, lab) in enumerate(
        [("x", "x [m]"), ("y", "y [m]"), ("z", "z [m]"), ("density_ratio", "K")]
    ):
        ax[k, 0].plot(t, np.asarray(getattr(diag, name)), lw=0.8)
        ax[k, 0].set_ylabel(lab)
    ax[0, 1].plot(t, np.degrees(np.asarray(diag.phi)), lw=0.8)
    ax[0, 1].set_ylabel("phi [deg]")
    ax[1, 1].plot(t, np.asarray(diag.tension_max), lw=0.8, label="T_max")
    ax[1, 1].plot(t, np.asarray(diag.tension_min), lw=0.8, label="T_min")
    ax[1, 1].set_ylabel("T [N]")
    ax[1, 1].legend(fontsize=7)
    ax[2, 1].plot(t, np.asarray(diag.length_rate), lw=0.8)
    ax[2, 1].set_ylabel("l' [m/s]")
    ax[3, 1].plot(t, np.asarray(diag.d), lw=0.8)
    ax[3, 1].set_ylabel("d [m]")
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig, ax
