"""Figures: results in, matplotlib ``(fig, axes)`` out. The physics core never imports this."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_tow(result, *, title: str = "", linear=None):
    """Angles and tension of a :class:`tether_jax.tow.TowResult` against time.

    Args:
        result: the trajectory.
        title: figure title.
        linear: optional second result (e.g. the linear model) drawn dashed.

    Returns:
        ``(fig, axes)`` with 4 stacked axes: theta, alpha, phi [rad], tension [N].
    """
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    labels = ["theta [rad]", "alpha [rad]", "phi [rad]"]
    t = np.asarray(result.ts)
    for k, ax in enumerate(axes[:3]):
        ax.plot(t, np.asarray(result.q[:, k]), label="nonlinear" if linear is not None else None)
        if linear is not None:
            ax.plot(np.asarray(linear.ts), np.asarray(linear.q[:, k]), "--", label="linear")
        ax.set_ylabel(labels[k])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right") if linear is not None else None
    axes[3].plot(t, np.asarray(result.tension))
    axes[3].axhline(0.0, color="k", lw=0.8)
    axes[3].set_ylabel("tension [N]")
    axes[3].set_xlabel("t [s]")
    axes[3].grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig, axes
