"""The objective of the ``burn`` manoeuvre: the ringing a burn leaves on the coast.

Everything below is a function of the series that ``tether-jax tow simulate --model spatial
--tether elastic --json`` prints (``t``, ``theta``, ``alpha``, ``phi``, ``beta``,
``tension``, ``tug_debris_distance``, ``min_tug_debris_distance``) and of the profile
``F(t)``:

- **burn end** ``t_b`` (:func:`burn_end`): the last time ``F > 0`` (the knot where the
  profile's final ramp reaches 0);
- **coast window** ``W = [t_b + g, t_b + g + H]``, the same gap ``g`` (default 10 s) and
  length ``H`` (default 100 s) after *every* profile's own burn end, so that every profile
  is judged on the same stretch of its coast; the run horizon ``t_end`` is common to all
  profiles and covers the latest allowed window (``max_burn_time + g + H`` and one save);
- **objective** (:func:`burn_objective`): ``J = var_W(D) / s^2 + v_c^2 / (2 v_s^2) +
  (var_W(theta) + var_W(alpha) + var_W(phi) + var_W(beta)) / a^2`` with ``var_W(x)`` the
  weighted mean square residual of the weighted least-squares quadratic in time fitted to
  ``x`` on ``W`` (the ringing left after the slow coast drift), the save ``t_i`` weighted
  by ``w_i = clip((t_i - t_0)/dt + 1/2, 0, 1) clip((t_1 - t_i)/dt + 1/2, 0, 1)``
  (``t_0, t_1`` the window's ends, ``dt`` the save step: the trapezoid rule when the ends
  fall on saves, continuous in ``t_b``), ``D`` the tug-debris distance [m], ``v_c`` the
  **closing speed** (:func:`closing_speed`): minus the slope ``dD/dt`` [m/s] of that
  fitted quadratic of ``D`` at ``t_0`` (the tug approaching the debris on a slack
  tether: the drift the detrend would otherwise hide), ``s = F_max l1 / EA`` (the static
  stretch of full thrust), ``v_s = s omega_t`` with ``omega_t = sqrt(EA M / (l1 m1 (M -
  m1)))`` (the tug against the rest on the tether spring) and ``a = 0.01`` rad. The
  weights are energies: a ringing of ``D`` with mean square ``var`` holds the spring
  energy ``k var`` (``k = EA / l1``) and the closing speed the kinetic energy ``mu v_c^2 /
  2`` (``mu = m1 (M - m1) / M``), both over ``k s^2``. ``J = 0`` is a tow that coasts
  rigidly with the tether just taut; a ringing tether, a closing (or opening) tug or a
  residual swing raise it.
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ...tow import ThrustProfile

ANGLE_SCALE = 0.01
"""``a`` [rad] of the objective: an angle oscillation of ``a`` counts as one static stretch."""

OBJECTIVE_DEFINITION = (
    "J = var_W(D)/s^2 + v_c^2/(2 v_s^2) + (var_W(theta) + var_W(alpha) + var_W(phi) + "
    "var_W(beta))/a^2 from the `tow simulate --json` series and the profile: t_b = the "
    "profile's burn end (the last time F > 0: the knot where its final ramp reaches 0); the "
    "coast window W = [t0, t1], t0 = t_b + g, t1 = t0 + H (g = coast_gap, H = coast_horizon, "
    "the same for every profile); save t_i weighted by w_i = clip((t_i - t0)/dt + 1/2, 0, 1) "
    "* clip((t1 - t_i)/dt + 1/2, 0, 1), dt the save step; fit of c0 + c1 u + c2 u^2, "
    "u = (t - t0)/H, to x on W by weighted least squares; var_W(x) = sum w r^2 / sum w of "
    "its residual r: the oscillation left after the slow drift; D = tug_debris_distance "
    "[m]; v_c = -c1(D)/H [m/s], the closing speed at t0; s = F_max l1 / EA [m], the static "
    "stretch of full thrust; v_s = s omega_t [m/s], omega_t = sqrt(EA M/(l1 m1 (M - m1))), "
    "M = m1 + m2 + m3; a = 0.01 rad. min_tension = the run's located minimum tension at the tug "
    "while F(t) >= F_thr = T_min M/(M - m1) (thrusting: the least thrust whose steady tension "
    "is T_min), 0 where the tether is slack while thrusting (a dense `tension` series "
    "reproduces it); min_tug_debris_distance = the run's located `min_tug_debris_distance`."
)


def burn_end(profile: ThrustProfile) -> Float[Array, ""]:
    """``t_b`` [s]: the last time ``F > 0`` of a profile that ends at zero thrust (the knot
    after its last knot with ``F > 0``; padding zeros after it change nothing);
    differentiable in the knot times. A profile that never thrusts ends at its first knot."""
    F, t = jnp.asarray(profile.F), jnp.asarray(profile.t)
    n = F.shape[0]
    last = jnp.max(jnp.where(F > 0, jnp.arange(n), -1))
    return t[jnp.clip(last + 1, 0, n - 1)]


def window_weights(t, burn_end, *, coast_gap, coast_horizon):
    """The save weights ``w_i`` of the coast window ``[t_b + g, t_b + g + H]`` (module
    docstring), ``t`` a uniform save grid [s]."""
    t = jnp.asarray(t, float)
    dt = t[1] - t[0]
    t0 = burn_end + coast_gap
    t1 = t0 + coast_horizon
    return (jnp.clip((t - t0) / dt + 0.5, 0.0, 1.0) * jnp.clip((t1 - t) / dt + 0.5, 0.0, 1.0))


def _window_fit(t, burn_end, coast_gap, coast_horizon):
    """The weighted least-squares quadratic of the coast window: ``fit(x) -> (c, r)``
    (coefficients in ``u = (t - t0) / H``, residuals), the window weights and their sum."""
    t = jnp.asarray(t, float)
    w = window_weights(t, burn_end, coast_gap=coast_gap, coast_horizon=coast_horizon)
    u = (t - burn_end - coast_gap) / coast_horizon
    V = jnp.stack([jnp.ones_like(u), u, u * u], axis=-1)
    VtWV = V.T @ (w[:, None] * V)

    def fit(x):
        x = jnp.asarray(x, float)
        c = jnp.linalg.solve(VtWV, V.T @ (w * x))
        return c, x - V @ c

    return fit, w, jnp.sum(w)


@jax.jit
def closing_speed(t, distance, *, burn_end, coast_gap, coast_horizon):
    """``v_c`` [m/s]: minus the slope at the window's start ``t_b + g`` of the weighted
    least-squares quadratic of the tug-debris distance on the coast window (> 0: the tug
    closing on the debris)."""
    fit, _, _ = _window_fit(t, burn_end, coast_gap, coast_horizon)
    c, _ = fit(distance)
    return -c[1] / coast_horizon


@jax.jit
def burn_objective(t, distance, theta, alpha, phi, beta, *, burn_end, coast_gap,
                   coast_horizon, stretch_scale, speed_scale, angle_scale=ANGLE_SCALE):
    """The objective ``J`` of the module docstring from save-grid series (NumPy or JAX)
    and the profile's ``burn_end`` [s] (:func:`burn_end`): ``coast_gap`` ``g`` and
    ``coast_horizon`` ``H`` [s], ``stretch_scale`` ``s`` [m], ``speed_scale`` ``v_s``
    [m/s], ``angle_scale`` ``a`` [rad] (:class:`BurnScenario`'s fields and properties)."""
    fit, w, n = _window_fit(t, burn_end, coast_gap, coast_horizon)

    def var(x):  # weighted mean square residual of the weighted least-squares quadratic
        _, r = fit(x)
        return jnp.sum(w * r * r) / n

    v_c = closing_speed(t, distance, burn_end=burn_end, coast_gap=coast_gap,
                        coast_horizon=coast_horizon)
    return (var(distance) / stretch_scale**2 + 0.5 * (v_c / speed_scale) ** 2
            + (var(theta) + var(alpha) + var(phi) + var(beta)) / angle_scale**2)
