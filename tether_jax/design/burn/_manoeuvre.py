"""The ``burn`` manoeuvre of the spatial elastic tow: a velocity change without ringing.

The spatial tow (:func:`tether_jax.tow.simulate_spatial`, elastic tether) starts at rest
in the straight configuration, off the thrust axis by the attitude ``(alpha0, beta0)``
(``theta0 = phi0 = chi0 = 0``: debris axis, tether and fuel on one line), the tether
pre-stretched by the tension of the initial thrust (the simulator's default). The tug
delivers the velocity change ``delta_v`` [m/s], the impulse of its thrust profile
divided by the nominal total mass ``M = m1 + m2 + m3``, never above ``F_max``, then
coasts (``F = 0``) to ``t_end``. Everything below is a function of the series that
``tether-jax tow simulate --model spatial --tether elastic --json`` prints (``t``,
``theta``, ``alpha``, ``phi``, ``beta``, ``tension``, ``tug_debris_distance``,
``min_tug_debris_distance``) and of the profile ``F(t)``:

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
  residual swing raise it;
- **min_tension**: the smallest tension at the save times where the tug is *thrusting*,
  ``F(t) >= F_thr = T_min M / (M - m1)`` (:attr:`BurnScenario.thrust_threshold`: the
  least thrust whose steady tension ``F (M - m1) / M`` reaches ``T_min``, 0.5286 N for the
  Table 1 bodies, 3700 kg with a 200 kg tug, and ``T_min = 0.5`` N); constraint ``>=
  T_min``. A save on a ramp counts whenever ``F(t_i) >= F_thr`` there, with no exception
  for a profile's ramp down (a ramp's kink excites the longitudinal mode, so the tension
  can dip below its static value there: that dip counts, and so does a step down that
  slackens the tether while the tug still thrusts; the shapers' numbers are reported as
  they are);
- **min_tug_debris_distance**: the simulator's located minimum over the whole run;
  constraint: the distance from ``t_b`` to the window's end ``>= min_distance``;
- the burn ends by ``max_burn_time``.

The gradient design (:class:`BurnDesignProblem`) optimises a free profile of ``knots``
thrust values at free knot times (``F_k = F_max s_k``, ``s_k`` in ``[F_thr / F_max, 1]``:
every knot thrusting, so the optimiser cannot escape the tension constraint below the
threshold; segment
durations ``tau u_k / sum u``, ``u_k`` in ``[0.2, 5]``; the last knot at ``F = 0``) whose
duration ``tau`` is fixed by the impulse, so the velocity change holds exactly; nominal or
robust (objective averaged over a Monte-Carlo of fuel mass ``m3`` and fill -- the fuel
pendulum's length ``l3`` -- with ``vmap`` inside the loss, constraints on every member).
:func:`design_burn` starts from the best feasible of :func:`start_candidates` (among them
ramps one longitudinal period long and ramps whose burn fills the allowed time), runs Adam
with a decaying step, then a BFGS :func:`polish`; :func:`star_grid` checks the result and
:func:`refine_burn` restarts the polish from a lower neighbour (a bounded number of times).
"""

import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..._xla import options_jit
from ...tow import TowParams
from ...tow.spatial import ADJOINTS, SpatialTow, TetherLine, simulate_spatial
from ...tow import ThrustProfile
from .._optim import Box, Evaluation, forward_twin, soft_min

ANGLE_SCALE = 0.01
"""``a`` [rad] of the objective: an angle oscillation of ``a`` counts as one static stretch."""

MAX_KNOTS = 64
"""Every profile is padded to this many knots (zero thrust after its end) so that all
burns share one compiled simulation."""

MAX_SEGMENTS = 64
"""Taut/slack switch budget of a run: :func:`simulate_spatial`'s default, as ``tow
simulate`` runs it (a ringing slack tether switches twice a period)."""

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
    "M = m1 + m2 + m3; a = 0.01 rad. min_tension = min of `tension` at the save times with "
    "F(t) >= F_thr = T_min M/(M - m1) (thrusting: the least thrust whose steady tension is "
    "T_min); min_tug_debris_distance = the run's located `min_tug_debris_distance`."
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


def pad_profile(profile: ThrustProfile, knots: int = MAX_KNOTS) -> ThrustProfile:
    """``profile`` with extra zero-thrust knots 1 s apart after its last one (same
    ``F(t)`` when it ends at 0), ``knots`` in all."""
    n = profile.num_knots
    if n > knots:
        raise ValueError(f"a profile of {n} knots exceeds the {knots} the burn compiles for.")
    extra = profile.t[-1] + jnp.arange(1, knots - n + 1, dtype=float)
    return ThrustProfile(jnp.concatenate([profile.t, extra]),
                         jnp.concatenate([profile.F, jnp.zeros(knots - n)]))


class BurnScenario(eqx.Module):
    """The burn manoeuvre (module docstring); SI units.

    Attributes:
        params: nominal tow parameters (``F`` unused: the profile gives the thrust).
        line: the elastic tether (:class:`TetherLine`).
        alpha0, beta0: the straight tow's initial attitude [rad] (in-plane / out of plane).
        delta_v: velocity change [m/s] (> 0). F_max: thrust bound [N] (> ``F_thr``).
        min_tension: ``T_min`` [N]. min_distance: coast tug-debris distance floor [m].
        max_burn_time: latest end of a burn [s]. coast_gap: ``g``, from a profile's burn
        end to its coast window [s] (>= 0). coast_horizon: ``H``, the window's length [s].
        save_step: the save spacing [s]; ``t_end`` (the common run horizon) is the first
        save at or after ``max_burn_time + g + H``, plus one save. n_out: save times
        (static, derived). rtol, atol: static.
    """

    params: TowParams
    line: TetherLine
    alpha0: Float[Array, ""]
    beta0: Float[Array, ""]
    delta_v: Float[Array, ""]
    F_max: Float[Array, ""]
    min_tension: Float[Array, ""]
    min_distance: Float[Array, ""]
    max_burn_time: Float[Array, ""]
    coast_gap: Float[Array, ""]
    coast_horizon: Float[Array, ""]
    t_end: Float[Array, ""]
    n_out: int = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    compiler_options: ClassVar[dict] = SpatialTow.compiler_options  # (_xla)

    def __init__(self, params: TowParams | None = None, line: TetherLine | None = None, *,
                 alpha0: float = 0.05, beta0: float = 0.0, delta_v: float = 0.05,
                 F_max: float = 10.0, min_tension: float = 0.5, min_distance: float = 50.0,
                 max_burn_time: float = 300.0, coast_gap: float = 10.0,
                 coast_horizon: float = 100.0, save_step: float = 1.0,
                 rtol: float = 1e-9, atol: float = 1e-10):
        for name, v in (("delta_v", delta_v), ("F_max", F_max), ("min_tension", min_tension),
                        ("min_distance", min_distance), ("max_burn_time", max_burn_time),
                        ("coast_horizon", coast_horizon), ("save_step", save_step)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"`{name}` must be finite and > 0, got {v!r}.")
        if not (math.isfinite(coast_gap) and coast_gap >= 0):
            raise ValueError(f"`coast_gap` must be finite and >= 0 [s], got {coast_gap!r}.")
        if coast_horizon < 3 * save_step:
            raise ValueError(f"`coast_horizon` must be >= 3 save steps = {3 * save_step} s, "
                             f"got {coast_horizon!r}.")
        for name, v in (("alpha0", alpha0), ("beta0", beta0)):
            if not (math.isfinite(v) and abs(v) < 1.0):
                raise ValueError(f"`{name}` must be finite and in (-1, 1) [rad], got {v!r}.")
        self.params = TowParams() if params is None else params
        self.line = TetherLine(EA=1e4, tether_damping=300.0) if line is None else line
        f = lambda v: jnp.asarray(float(v))
        self.alpha0, self.beta0 = f(alpha0), f(beta0)
        self.delta_v, self.F_max = f(delta_v), f(F_max)
        self.min_tension, self.min_distance = f(min_tension), f(min_distance)
        thr = float(self.thrust_threshold)
        if not thr < F_max:
            raise ValueError(f"`min_tension` must keep the thrusting threshold T_min M/(M - m1)"
                             f" = {thr:.4g} N below F_max = {F_max:g} N, got {min_tension!r}.")
        self.max_burn_time, self.coast_gap = f(max_burn_time), f(coast_gap)
        self.coast_horizon = f(coast_horizon)
        steps = math.ceil((max_burn_time + coast_gap + coast_horizon) / save_step - 1e-9) + 1
        self.t_end, self.n_out = f(steps * save_step), steps + 1
        self.rtol, self.atol = rtol, atol

    @property
    def impulse(self):
        """``M delta_v`` [N s] at the nominal mass."""
        return self.params.total_mass * self.delta_v

    @property
    def thrust_threshold(self):
        """``F_thr = T_min M / (M - m1)`` [N]: the least thrust whose steady tension ``F (M
        - m1) / M`` reaches ``T_min`` (nominal masses); a save is *thrusting* at ``F >=
        F_thr``."""
        p = self.params
        return self.min_tension * p.total_mass / (p.total_mass - p.m1)

    @property
    def stretch_scale(self):
        """``s = F_max l1 / EA`` [m]."""
        return self.F_max * self.params.l1 / self.line.EA

    @property
    def speed_scale(self):
        """``v_s = s omega_t`` [m/s], ``omega_t = sqrt(EA M / (l1 m1 (M - m1)))`` [rad/s]
        (nominal masses)."""
        p = self.params
        M = p.total_mass
        return self.stretch_scale * jnp.sqrt(self.line.EA * M / (p.l1 * p.m1 * (M - p.m1)))

    def objective_kwargs(self) -> dict:
        """The scenario's keyword arguments of :func:`burn_objective` (all but
        ``burn_end``), floats."""
        return {"coast_gap": float(self.coast_gap), "coast_horizon": float(self.coast_horizon),
                "stretch_scale": float(self.stretch_scale),
                "speed_scale": float(self.speed_scale)}

    def angles0(self):
        return jnp.stack([0.0 * self.alpha0, self.alpha0, 0.0 * self.alpha0, self.beta0,
                          0.0 * self.alpha0])

    def run(self, profile: ThrustProfile, m3=None, l3=None, adjoint: str = "reverse"):
        """:func:`simulate_spatial` of the burn with ``profile`` (padded to
        :data:`MAX_KNOTS`), fuel mass ``m3`` [kg] and pendulum length ``l3`` [m]
        (default nominal); ``adjoint``: :func:`simulate_spatial`'s (static)."""
        p = self.params
        m3 = p.m3 if m3 is None else m3
        l3 = p.l3 if l3 is None else l3
        p = eqx.tree_at(lambda q: (q.m3, q.l3), p, (jnp.asarray(m3, float), jnp.asarray(l3, float)))
        return simulate_spatial(p, self.angles0(), line=self.line, tether="elastic",
                                thrust_profile=pad_profile(profile), t_end=self.t_end,
                                n_out=self.n_out, rtol=self.rtol, atol=self.atol,
                                max_segments=MAX_SEGMENTS, adjoint=adjoint)

    def thrusting(self, profile: ThrustProfile, ts):
        """Save times at which the tug thrusts (``F >= F_thr``, :attr:`thrust_threshold`)."""
        return profile(ts) >= self.thrust_threshold

    def thrusting_tension(self, profile: ThrustProfile, ts, tension):
        """``(min_tension, soft)``: the smallest ``tension`` [N] at the saves ``ts`` where
        the tug thrusts, and the constraint's soft minimum over every save, each weighted
        in by a C1 smooth step of ``F(t)`` from 0 at ``0.9 F_thr`` to 1 at ``F_thr``
        (continuous in the knots, unlike the mask; never above ``min_tension``)."""
        thr = self.thrust_threshold
        T_on = jnp.where(self.thrusting(profile, ts), tension, jnp.inf)
        u = jnp.clip((profile(ts) - 0.9 * thr) / (0.1 * thr), 0.0, 1.0)
        T_soft = tension + (1.0 - u * u * (3.0 - 2.0 * u)) * self.F_max
        return jnp.min(T_on), soft_min(T_soft, 0.02 * self.min_tension)

    def metrics(self, profile: ThrustProfile, res) -> dict:
        """Objective, min tension while thrusting, closing speed, burn end, located min
        distance, the coast's (burn end to window end) soft minimum of the distance, of
        one run."""
        ts = res.ts
        a = res.angles
        tb = burn_end(profile)
        kw = dict(burn_end=tb, coast_gap=self.coast_gap, coast_horizon=self.coast_horizon)
        J = burn_objective(ts, res.tug_debris_distance, a[:, 0], a[:, 1], a[:, 2], a[:, 3],
                           stretch_scale=self.stretch_scale, speed_scale=self.speed_scale,
                           **kw)
        T_min, T_soft = self.thrusting_tension(profile, ts, res.tension)
        coast = (ts >= tb) & (ts <= tb + self.coast_gap + self.coast_horizon)
        D_coast = jnp.where(coast, res.tug_debris_distance, jnp.inf)
        return {"objective": J, "min_tension": T_min,
                "closing_speed": closing_speed(ts, res.tug_debris_distance, **kw),
                "burn_end": tb,
                "min_tug_debris_distance": res.min_distance,
                "soft_min_tension": T_soft,
                "soft_min_coast_distance": soft_min(D_coast, 0.01 * self.min_distance),
                "success": res.success}

    def simulate_args(self) -> list[str]:
        """The ``tether-jax tow simulate`` arguments that reproduce a run given its
        ``--thrust-profile FILE`` (nominal fuel; one horizon for every profile)."""
        p, ln = self.params, self.line
        args = ["--model", "spatial", "--tether", "elastic"]
        for k in ("m1", "m2", "m3", "x1", "x3", "l1", "l3", "Jx", "Jy", "Jz"):
            args += [f"--{k}", repr(float(getattr(p, k)))]
        args += ["--EA", repr(float(ln.EA)), "--tether-damping", repr(float(ln.tether_damping)),
                 "--alpha0", repr(float(self.alpha0)), "--beta0", repr(float(self.beta0)),
                 "--t-end", repr(float(self.t_end)), "--n-out", str(self.n_out),
                 "--rtol", repr(self.rtol), "--atol", repr(self.atol)]
        return args


@options_jit
def _profile_metrics(scenario: BurnScenario, profile: ThrustProfile, m3, l3):
    return scenario.metrics(profile, scenario.run(profile, m3, l3))


@options_jit
def _profile_metrics_batch(scenario: BurnScenario, profile: ThrustProfile, m3, l3):
    return jax.vmap(lambda a, b: scenario.metrics(profile, scenario.run(profile, a, b)))(m3, l3)


def evaluate_profile(scenario: BurnScenario, profile: ThrustProfile, m3=None, l3=None) -> dict:
    """The metrics (floats) of one profile at one fuel (default nominal); all profiles
    share one compiled program (padding to :data:`MAX_KNOTS`)."""
    p = scenario.params
    out = _profile_metrics(scenario, pad_profile(profile), p.m3 if m3 is None else m3,
                           p.l3 if l3 is None else l3)
    return {k: (bool(v) if k == "success" else float(v)) for k, v in out.items()}


def fuel_fill_sample(num: int, *, key, m3=(10.0, 1000.0), l3=(0.5, 1.5)) -> tuple[Array, Array]:
    """``num`` fuel masses ``m3`` [kg] and fills (pendulum lengths ``l3`` [m]), uniform,
    via :func:`tether_jax.studies.draw`."""
    from ...studies import Uniform, draw

    d = draw({"m3": Uniform(*m3), "l3": Uniform(*l3)}, num, key=key)
    return d["m3"], d["l3"]


def sample_statistics(scenario: BurnScenario, profile: ThrustProfile, m3, l3) -> dict:
    """Mean and worst objective, worst min tension, worst min distance over the members of
    a fuel sample whose run succeeded, and the number that failed (one vmapped program,
    then each failed member once more with the single-run program of
    :func:`evaluate_profile`)."""
    out = _profile_metrics_batch(scenario, pad_profile(profile), jnp.asarray(m3), jnp.asarray(l3))
    out = {k: np.array(v) for k, v in out.items()}
    ok = out["success"] & np.isfinite(out["objective"])
    retried = 0
    for i in np.flatnonzero(~ok):  # seen: a member failing in the batch, not alone
        m = evaluate_profile(scenario, profile, float(np.asarray(m3)[i]), float(np.asarray(l3)[i]))
        if m["success"] and math.isfinite(m["objective"]):
            retried += 1
            ok[i] = True
            for k in ("objective", "min_tension", "min_tug_debris_distance"):
                out[k][i] = m[k]
    J = out["objective"][ok]
    nan = float("nan")
    return {"mean": float(np.mean(J)) if J.size else nan,
            "worst": float(np.max(J)) if J.size else nan,
            "worst_min_tension": float(np.min(out["min_tension"][ok])) if J.size else nan,
            "worst_min_tug_debris_distance":
                float(np.min(out["min_tug_debris_distance"][ok])) if J.size else nan,
            "failed": int(np.sum(~ok)), "retried_alone": retried, "all_success": bool(np.all(ok))}


# -- the free profile ---------------------------------------------------------------------


@eqx.filter_jit
def free_profile(scenario: BurnScenario, x: Float[Array, " vars"], knots: int) -> ThrustProfile:
    """The free profile of design ``x = (s_0 .. s_{k-1}, u_1 .. u_k)`` (module
    docstring): thrusts ``F_max s`` then 0, segment durations in the ratios ``u``, the
    total duration fixed by the impulse."""
    s, u = x[:knots], x[knots:]
    F = scenario.F_max * jnp.concatenate([s, jnp.zeros(1)])
    frac = u / jnp.sum(u)
    mean_level = jnp.sum(0.5 * (F[1:] + F[:-1]) * frac)  # impulse / tau
    tau = scenario.impulse / mean_level
    t = tau * jnp.concatenate([jnp.zeros(1), jnp.cumsum(frac)])
    return ThrustProfile(t, F)


def free_box(knots: int, floor: float = 0.0) -> Box:
    """Bounds: ``s_k`` in ``[floor, 1]`` (the burn's floor ``F_thr / F_max``,
    :attr:`BurnScenario.thrust_threshold`, keeps every knot thrusting), ``u_k`` in
    ``[0.2, 5]`` (log)."""
    if not 0.0 <= floor < 1.0:
        raise ValueError(f"`floor` must be in [0, 1), got {floor!r}.")
    names = tuple(f"s{k}" for k in range(knots)) + tuple(f"u{k + 1}" for k in range(knots))
    return Box(names, [float(floor)] * knots + [0.2] * knots, [1.0] * knots + [5.0] * knots,
               (False,) * knots + (True,) * knots)


def free_start(knots: int) -> np.ndarray:
    """Start design: a trapezoid (half thrust, then full, ramped down), equal segments."""
    s = np.ones(knots) * 0.9
    s[0] = 0.5
    return np.concatenate([s, np.ones(knots)])


def start_candidates(scenario: BurnScenario, knots: int, period: float,
                     max_burn_time: float | None = None) -> dict:
    """Start designs of the free profile, strictly inside :func:`free_box`:

    - ``trapezoid``: :func:`free_start`;
    - every ramp below starts at ``F_thr + 0.02 F_max`` (just inside the floor of
      :func:`free_box`);
    - ``period_ramps``: ramp up over one longitudinal ``period`` [s], hold ``0.98
      F_max``, ramp down over one period (a ramp one period long is the step convolved
      with a box that cancels the mode: no residual ringing in linear theory, and unlike
      ZV / Posicast no step down while thrusting);
    - ``slow_ramp_down``: the same with the ramp down over three periods;
    - ``full_thrust``: ``0.98 F_max`` throughout, the shortest ramp down (the shortest
      burns);
    - ``half_level_ramps``, ``quarter_level_ramps``: ``period_ramps`` at half and a
      quarter of that thrust (longer burns of the same impulse);
    - ``filling_ramps``: ``period_ramps`` at the thrust whose burn lasts ``0.97
      max_burn_time`` [s] (default the scenario's; at most ``0.98 F_max``): the longest
      burn of the family that fits the cap;
    - ``phase_ramps_n`` (``n = 1, 2, 4``, those whose impulse leaves a hold and whose
      segment ratios fit :func:`free_box`): ramp up over
      one period to ``F_top = n F_thr / 0.75``, hold, ramp down to 0 over ``n`` periods.
      A linear ramp down from a kink at rest, lasting whole periods, leaves the tension
      at ``(F - (r / omega) sin(omega (T - t))) (M - m1) / M`` (undamped linear theory;
      ``r`` its rate, ``T`` its end): below ``T_min`` where ``F = F_thr`` unless the
      threshold is crossed between half a period and a period before the end (mod one
      period). These ramps cross it 0.75 period before the end, so the tension
      constraint holds on their ramp down; the one-period ramps above cross it too late
      unless their top is below ``2 F_thr``.

    Segment ratios are scaled to their geometric centre and clipped to ``[0.2, 5]``
    (beyond a ratio of 25 the burn differs from the intended ramps but keeps ``delta_v``).
    """
    hi, lo = 0.98, float(scenario.thrust_threshold / scenario.F_max) + 0.02
    out = {"trapezoid": free_start(knots)}
    area = float(scenario.impulse) / float(scenario.F_max)  # [s] at full thrust

    def ramps(up, down, level=1.0, exact=False):  # hold from the impulse: area = ramps + hold
        top = hi * level
        hold = (area - 0.5 * (lo + top) * up - 0.5 * top * down) / top
        hold = max(hold, 0.2 * (up + down))
        inner = knots - 2
        s = np.full(knots, top)
        s[0] = lo
        if inner:
            u = np.concatenate([[up], np.full(inner, hold / inner), [down]])
        else:  # two knots: (F0, F1, 0) -- ramp up, ramp down
            u = np.array([up, down])
        u = u / math.sqrt(u.min() * u.max())
        if exact and u.max() > 5.0 - 1e-3:
            return None  # the box's ratio bound would change the ramps' shape
        return np.concatenate([s, np.clip(u, 0.2 + 1e-3, 5.0 - 1e-3)])

    out["period_ramps"] = ramps(period, period)
    out["slow_ramp_down"] = ramps(period, 3 * period)
    u = np.ones(knots)
    u[-1] = 0.2 + 1e-3
    u = np.clip(u / np.mean(u), 0.2 + 1e-3, 5.0 - 1e-3)
    out["full_thrust"] = np.concatenate([np.full(knots, hi), u])
    out["half_level_ramps"] = ramps(period, period, 0.5)
    out["quarter_level_ramps"] = ramps(period, period, 0.25)
    # the burn up + hold + down = T lasts T when top (T - period) = area - lo period / 2
    T = 0.97 * float(scenario.max_burn_time if max_burn_time is None else max_burn_time)
    top = (area - 0.5 * lo * period) / max(T - period, 1e-9) if T > 2 * period else hi
    out["filling_ramps"] = ramps(period, period, min(top, hi) / hi)
    thr = float(scenario.thrust_threshold)
    for n in (1, 2, 4):
        top = n * thr / 0.75 / float(scenario.F_max)  # fraction of F_max
        if top > hi:
            continue
        spent = 0.5 * (lo + top) * period + 0.5 * top * n * period  # ramps' area [s F_max]
        x = ramps(period, n * period, top / hi, exact=True) if spent < area else None
        if x is not None:  # a hold remains and the segment ratios fit the box
            out[f"phase_ramps_{n}"] = x
    return out


def cap_phase_ramps(scenario: BurnScenario, knots: int, period: float,
                    max_burn_time: float) -> np.ndarray | None:
    """The ``phase_ramps_n`` start of :func:`start_candidates` stretched to fill a burn-time
    cap: the burn ends at ``0.97 max_burn_time`` [s]; ramp up over one longitudinal
    ``period`` [s] from ``F_thr + 0.02 F_max``, hold, ramp down to 0 over ``n`` whole
    periods, the top thrust ``F_top`` fixed by the impulse (not ``n F_thr / 0.75``). The
    threshold is then crossed ``n period F_thr / F_top`` before the end; ``n`` is the one
    whose crossing, modulo one period, is nearest 0.75 period before the end, among those
    between half a period and a period (where the ramp's own oscillation holds the tension
    up, :func:`start_candidates`) whose top is at most ``0.98 F_max`` and whose segment
    ratios fit :func:`free_box`.

    Returns:
        the design ``x`` of :func:`free_profile`, or ``None`` when no ``n`` qualifies
        (e.g. caps shorter than about 60 s with ``delta_v`` 0.05 m/s, F_max 10 N) or
        ``knots < 3`` (no hold).
    """
    if knots < 3:
        return None
    hi, F_max = 0.98, float(scenario.F_max)
    thr = float(scenario.thrust_threshold) / F_max
    lo, area = thr + 0.02, float(scenario.impulse) / F_max  # area [s] at full thrust
    T = 0.97 * float(max_burn_time)
    best, best_score = None, math.inf
    n = 1
    while (hold := T - (1 + n) * period) > 0:
        top = (area - 0.5 * lo * period) / (T - 0.5 * (1 + n) * period)  # fraction of F_max
        phase = (n * thr / top) % 1.0  # crossing before the end [periods], mod one period
        u = np.concatenate([[period], np.full(knots - 2, hold / (knots - 2)), [n * period]])
        if lo < top <= hi and 0.5 <= phase <= 1.0 and u.max() / u.min() < 25.0 * (1 - 1e-3) ** 2:
            if abs(phase - 0.75) < best_score:
                s = np.full(knots, top)
                s[0] = lo
                best = np.concatenate([s, u / math.sqrt(u.min() * u.max())])
                best_score = abs(phase - 0.75)
        n += 1
    return best


_SOLVE_ERRORS = (eqx.EquinoxRuntimeError, jax.errors.JaxRuntimeError)
"""Raised by a value-and-Jacobian call whose solve fails inside the derivative (seen: a
non-finite implicit derivative of a taut/slack event time for some fuel members)."""


@eqx.filter_jit
def _dx_dz(box: Box, z):
    return jax.jacfwd(box.to_physical)(z)


def polish(problem, box: Box, x0, multipliers, *, scale: float, penalty: float = 20.0,
           iterations: int = 15, rounds: int = 4, first_step: float = 0.05,
           max_step: float = 0.5) -> dict:
    """The quasi-Newton phase of :func:`design_burn` after Adam: ``rounds`` of BFGS
    (``iterations`` each, Armijo backtracking) on the augmented-Lagrangian merit of
    :func:`tether_jax.design.optimise` (objective ``scale``, ``penalty`` ``mu``) in the
    unconstrained variables of ``box``, starting from ``multipliers``; after each round
    the multipliers are updated (``lam <- max(0, lam + mu g)``) and ``mu`` is raised 5x
    when the largest violation did not fall to a quarter (the method of multipliers).
    Steps are at most ``max_step`` long in the unconstrained variables; a trial whose
    solve fails is rejected (the line search backtracks).
    Every trial point is one call of the already compiled
    :func:`~tether_jax.design.evaluate_with_jacobian` (value and Jacobian): the polish
    adds one small compiled program (``_dx_dz``, the box map's derivative).

    Returns:
        ``{"x_best", "objective_best", "feasible", "history": [{"x", "objective",
        "constraints", "merit", "success"}, ...], "grad_norm", "multipliers"}``: the
        lowest-objective feasible point among those evaluated (``x0`` included), else
        ``x0``.
    """
    from .._optim import evaluate_with_jacobian

    lam = np.asarray(multipliers, float)
    mu = float(penalty)
    hist = []

    def merit(z):
        x = box.to_physical(jnp.asarray(z))
        try:
            ev, jac = evaluate_with_jacobian(problem, x)
        except _SOLVE_ERRORS:
            # a failed solve inside the Jacobian (e.g. a degenerate event): reject the point
            return np.inf, np.zeros(z.size), np.full(len(lam), np.inf)
        g, jac = np.asarray(ev.constraints), np.asarray(jac)
        J = float(ev.objective)
        sh = np.maximum(0.0, lam / mu + g)
        m = J / scale + 0.5 * mu * float(np.sum(sh**2 - (lam / mu) ** 2))
        grad = (jac[0] / scale + (mu * sh) @ jac[1:]) @ np.asarray(_dx_dz(box, jnp.asarray(z)))
        ok = bool(ev.success) and np.isfinite(m) and np.all(np.isfinite(grad))
        hist.append({"x": np.asarray(x), "objective": J, "constraints": g, "merit": m,
                     "success": bool(ev.success)})
        return (m if ok else np.inf), np.where(np.isfinite(grad), grad, 0.0), g

    def identity(gr):
        return np.eye(gr.size) * first_step / max(np.linalg.norm(gr), 1e-300)

    z = np.asarray(box.to_unconstrained(jnp.asarray(x0, float)))
    viol_prev = np.inf
    for _round in range(rounds):
        m, gr, g = merit(z)
        H, first = identity(gr), True
        for _ in range(iterations):
            d = -H @ gr
            if gr @ d >= 0:  # not a descent direction: restart from the scaled gradient
                H, first = identity(gr), True
                d = -H @ gr
            d *= min(1.0, max_step / max(np.linalg.norm(d), 1e-300))
            step, accepted = 1.0, False
            for _ in range(6):
                zt = z + step * d
                mt, gt, g_t = merit(zt)
                if mt <= m + 1e-4 * step * (gr @ d):
                    accepted = True
                    break
                step *= 0.3
            if not accepted:
                break
            sk, yk = zt - z, gt - gr
            z, m, gr, g = zt, mt, gt, g_t
            sy = sk @ yk
            if sy > 1e-12 * np.linalg.norm(sk) * np.linalg.norm(yk):
                if first:  # scale the identity before the first update (Shanno-Phua)
                    H, first = np.eye(z.size) * sy / (yk @ yk), False
                rho = 1.0 / sy
                V = np.eye(z.size) - rho * np.outer(sk, yk)
                H = V @ H @ V.T + rho * np.outer(sk, sk)
        viol = float(np.max(np.maximum(g, 0.0)))
        lam = np.maximum(0.0, lam + mu * g)
        if viol > 0.25 * viol_prev:
            mu = min(5.0 * mu, 1e5)
        viol_prev = viol
    feas = [h for h in hist if h["success"] and np.all(h["constraints"] <= 0)]
    if feas:
        best = min(feas, key=lambda h: h["objective"])
    elif hist:
        best = hist[0]
    else:  # every trial solve failed: nothing evaluated, x0 stands
        best = {"x": np.asarray(x0, float), "objective": np.inf}
    return {"x_best": best["x"], "objective_best": best["objective"], "feasible": bool(feas),
            "history": hist, "grad_norm": float(np.linalg.norm(gr)), "multipliers": lam}


class BurnDesignProblem(eqx.Module):
    """Objective and constraints of the free burn profile (``x -> Evaluation``).

    Constraints (``<= 0``): ``(T_min - softmin T_thrusting) / T_min`` (``T_thrusting``: the
    tension at every save plus ``(1 - w) F_max``, ``w`` a C1 smooth step of ``F(t)`` from 0
    at ``0.9 F_thr`` to 1 at ``F_thr``, so the constraint is continuous in the knots and
    covers every save of the reported ``min_tension``), ``(D_min - softmin
    D_coast) / D_min`` (the coast: burn end to window end), ``(t_burn - max_burn_time) /
    max_burn_time``; the soft minima span every fuel member. ``m3``, ``l3``: the members
    (one = nominal). ``max_burn_time`` [s]: the latest end of the burn (default and at
    most the scenario's, whose run horizon covers its window). ``adjoint``: how the runs
    are differentiated (static; :func:`~tether_jax.tow.simulate_spatial`'s ``"reverse"``
    or ``"forward"``); the optimiser's Jacobian
    (:func:`~tether_jax.design.evaluate_with_jacobian`) uses the forward twin
    (:meth:`forward_mode`) whatever this is: with 3 knots (6 variables) 63-74 ms instead
    of 133-188 ms to run, and its first call (trace and compile) 18-20 s instead of 42-44 s
    (docs/performance.md).
    """

    scenario: BurnScenario
    m3: Float[Array, " members"]
    l3: Float[Array, " members"]
    max_burn_time: Float[Array, ""]
    knots: int = eqx.field(static=True)
    adjoint: str = eqx.field(static=True)
    compiler_options: ClassVar[dict] = SpatialTow.compiler_options  # (_xla)

    def __init__(self, scenario: BurnScenario, knots: int = 4, m3=None, l3=None,
                 max_burn_time=None, adjoint: str = "reverse"):
        if not isinstance(knots, int) or knots < 2:
            raise ValueError(f"`knots` must be an int >= 2, got {knots!r}.")
        if adjoint not in ADJOINTS:
            raise ValueError(f"`adjoint` must be 'reverse' or 'forward', got {adjoint!r}.")
        self.adjoint = adjoint
        self.scenario, self.knots = scenario, knots
        tb = scenario.max_burn_time if max_burn_time is None else max_burn_time
        if not 0 < float(tb) <= float(scenario.max_burn_time):
            raise ValueError(f"`max_burn_time` must be in (0, the scenario's "
                             f"{float(scenario.max_burn_time)}] [s], got {float(tb)!r}.")
        self.max_burn_time = jnp.asarray(float(tb))
        self.m3 = jnp.atleast_1d(jnp.asarray(scenario.params.m3 if m3 is None else m3, float))
        self.l3 = jnp.atleast_1d(jnp.asarray(scenario.params.l3 if l3 is None else l3, float))
        if self.m3.shape != self.l3.shape:
            raise ValueError("`m3` and `l3` need the same number of members.")

    def profile(self, x) -> ThrustProfile:
        return free_profile(self.scenario, x, self.knots)

    def forward_mode(self) -> "BurnDesignProblem":
        """This problem with ``adjoint="forward"``: what
        :func:`~tether_jax.design.evaluate_with_jacobian` differentiates with
        ``jax.jacfwd``."""
        return forward_twin(self)

    def __call__(self, x) -> Evaluation:
        sc = self.scenario
        prof = self.profile(x)
        padded = pad_profile(prof)
        out = jax.vmap(lambda a, b: sc.metrics(padded, sc.run(prof, a, b, self.adjoint)))(
            self.m3, self.l3)
        T = soft_min(out["soft_min_tension"], 0.02 * sc.min_tension)
        D = soft_min(out["soft_min_coast_distance"], 0.01 * sc.min_distance)
        g = jnp.stack([(sc.min_tension - T) / sc.min_tension,
                       (sc.min_distance - D) / sc.min_distance,
                       (prof.t[-1] - self.max_burn_time) / self.max_burn_time])
        ok = jnp.all(out["success"])
        J = jnp.where(ok, jnp.mean(out["objective"]), jnp.inf)
        return Evaluation(J, g, ok)


def design_burn(problem: "BurnDesignProblem", box: Box, starts: dict, *, steps: int = 60,
                learning_rate: float = 0.05, decay: float = 0.1, polish_iterations: int = 15,
                polish_rounds: int = 4, restarts: int = 0, grid_half_width: float = 0.02,
                callback=None) -> dict:
    """Optimise one burn problem: the best feasible of the ``starts`` (``{name: x}``;
    else the least infeasible), Adam on the augmented Lagrangian
    (:func:`tether_jax.design.optimise`) with the step decaying exponentially from
    ``learning_rate`` to ``decay * learning_rate`` over ``steps``, then :func:`polish`
    from Adam's best feasible iterate with the final multipliers; with ``restarts > 0``
    then :func:`refine_burn` (the star grid, and polish restarts from its best neighbour
    while the grid finds a lower feasible one, at most ``restarts`` times).

    A start whose Jacobian solve fails counts as infeasible; when a solve fails inside an
    Adam step (``adam_error``), the polish starts from the start design instead.

    Returns:
        ``{"x", "objective", "feasible", "start", "start_objectives", "adam":
        OptimisationResult or None, "adam_error", "polish": polish dict, "from_polish",
        "multipliers", "scale"}``, with ``restarts > 0`` also ``"grid"`` (the final
        :func:`star_grid`) and ``"restarts"`` (:func:`refine_burn`'s records).
    """
    import optax

    from .._optim import evaluate_with_jacobian, optimise

    scored = {}
    for name, x in starts.items():
        try:
            ev, _ = evaluate_with_jacobian(problem, jnp.asarray(x, float))
            scored[name] = (float(ev.objective), float(jnp.max(ev.constraints)),
                            bool(ev.success))
        except _SOLVE_ERRORS:  # the Jacobian's solve failed there (see polish)
            scored[name] = (math.inf, math.inf, False)
    ok = {k: v for k, v in scored.items() if v[2] and v[1] <= 0 and math.isfinite(v[0])}
    start = (min(ok, key=lambda k: ok[k][0]) if ok else
             min(scored, key=lambda k: scored[k][1] if scored[k][2] else math.inf))
    if not scored[start][2]:
        raise RuntimeError(f"design_burn: every start design failed to solve: {scored}")
    scale = abs(scored[start][0]) or 1.0
    schedule = optax.exponential_decay(learning_rate, steps, decay)
    try:
        res, adam_error = optimise(problem, box, starts[start], steps=steps,
                                   learning_rate=schedule, objective_scale=scale,
                                   callback=callback), None
    except _SOLVE_ERRORS as e:  # a failed solve inside an Adam step: polish from the start
        res, adam_error = None, f"{type(e).__name__}: {str(e).splitlines()[0]}"
    x_adam = res.x_best if res is not None else np.asarray(starts[start], float)
    lam = res.history["multipliers"][-1] if res is not None else np.zeros(3)
    pol = (polish(problem, box, x_adam, lam, scale=scale, iterations=polish_iterations,
                  rounds=polish_rounds) if polish_iterations > 0 else None)
    adam_ok = res is not None and res.feasible
    adam_J = float(res.history["objective"][res.best_step]) if res is not None else math.inf
    use_pol = pol is not None and pol["feasible"] and (not adam_ok or
                                                      pol["objective_best"] < adam_J)
    x = pol["x_best"] if use_pol else x_adam
    d = {"x": np.asarray(x), "objective": pol["objective_best"] if use_pol else adam_J,
         "feasible": bool(adam_ok or use_pol), "start": start,
         "start_objectives": {k: v[0] for k, v in scored.items()}, "adam": res,
         "adam_error": adam_error, "polish": pol, "from_polish": bool(use_pol),
         "multipliers": np.asarray(pol["multipliers"] if pol is not None else lam),
         "scale": scale}
    if restarts > 0:
        d = refine_burn(problem, box, d, restarts=restarts, half_width=grid_half_width,
                        polish_iterations=max(polish_iterations, 1), polish_rounds=polish_rounds)
    return d


def refine_burn(problem: "BurnDesignProblem", box: Box, design: dict, *, restarts: int,
                candidates: dict | None = None, half_width: float = 0.02,
                polish_iterations: int = 15, polish_rounds: int = 4) -> dict:
    """Converge a design of :func:`design_burn` by restarts: first from each feasible
    ``candidates`` design (``{name: x}``, e.g. another problem's optimum) that is lower
    here, then while the :func:`star_grid` around the design finds a feasible neighbour
    with a lower objective, from that neighbour; each restart is a :func:`polish` (with
    the design's last multipliers) whose best point replaces the design when lower. At
    most ``restarts`` restarts in all: the objective never rises, and the design ends
    *confirmed* when its star grid finds no lower neighbour.

    Returns:
        ``design`` updated (``x``, ``objective``, ``multipliers``), with ``"grid"`` (the
        final star grid) and ``"restarts"``: one record per restart ``{"from",
        "start_objective", "objective", "polish_evaluations", "improved"}``.
    """
    from .._optim import _strictly_inside, evaluate_with_jacobian

    d = dict(design)
    recs = list(d.get("restarts", []))
    try:  # compare on one program: the design's objective as the polish and the grid see it
        ev = evaluate_with_jacobian(problem, jnp.asarray(d["x"], float))[0]
        if bool(ev.success) and math.isfinite(float(ev.objective)):
            d["objective"] = float(ev.objective)
    except _SOLVE_ERRORS:
        pass

    def restart(name, x0, J0):
        x0 = _strictly_inside(box, x0)
        pol = polish(problem, box, x0, d["multipliers"], scale=d["scale"],
                     iterations=polish_iterations, rounds=polish_rounds)
        J = pol["objective_best"] if pol["feasible"] else J0
        better = J < d["objective"]
        recs.append({"from": name, "start_objective": float(J0), "objective": float(J),
                     "polish_evaluations": len(pol["history"]), "improved": bool(better)})
        if better:
            d.update(x=np.asarray(pol["x_best"] if pol["feasible"] else x0), objective=float(J),
                     multipliers=np.asarray(pol["multipliers"]), feasible=True)

    for name, x in (candidates or {}).items():
        if len(recs) >= restarts:
            break
        try:
            ev, _ = evaluate_with_jacobian(problem, jnp.asarray(x, float))
        except _SOLVE_ERRORS:
            continue
        J = float(ev.objective)
        if bool(ev.success) and float(jnp.max(ev.constraints)) <= 0 and J < d["objective"]:
            restart(name, x, J)
    g = star_grid(problem, box, d["x"], half_width)
    while not g["confirmed"] and g["centre_feasible"] and len(recs) < restarts:
        i = int(np.argmin(np.where(g["feasible"][1:], g["objective"][1:], np.inf))) + 1
        restart("grid_neighbour", g["x"][i], g["objective"][i])
        g = star_grid(problem, box, d["x"], half_width)
    d["grid"], d["restarts"] = g, recs
    return d


def _design_record(d: dict) -> dict:
    res, pol = d["adam"], d["polish"]
    out = {"start": d["start"], "start_objectives": d["start_objectives"],
           "feasible": d["feasible"], "adam_error": d["adam_error"]}
    if res is not None:
        out |= {"adam_steps": int(len(res.history["objective"])), "step": res.best_step,
                "adam_best_objective": float(res.history["objective"][res.best_step]),
                "history_objective": [float(v) for v in res.history["objective"]]}
    if pol is not None:
        out["polish"] = {"evaluations": len(pol["history"]), "objective": pol["objective_best"],
                         "used": d["from_polish"], "final_grad_norm": pol["grad_norm"]}
    if "restarts" in d:
        out["restarts"] = d["restarts"]
    if "grid" in d:
        out["grid"] = _grid_record(d["grid"])
    return out


def _grid_record(g: dict) -> dict:
    return {k: g[k] for k in ("members", "centre_objective", "best_neighbour_objective",
                              "confirmed", "failed_members", "vmapped")}


def star_grid(problem: BurnDesignProblem, box: Box, centre, half_width: float = 0.02,
              vmap: bool = False) -> dict:
    """The design and its ``2 n`` neighbours ``x +- w (upper - lower) e_i`` (clipped):
    *confirmed* when no feasible neighbour has a lower objective (a product grid, ``3^n``,
    is too large for ``n = 2 knots`` variables). ``vmap=False`` (default): evaluated one
    by one with the optimiser's own compiled value-and-Jacobian program (the numbers the
    optimum was chosen on, no new compilation); ``vmap=True``: one vmapped program."""
    from .._optim import _evaluate_batch, evaluate_with_jacobian

    c = np.asarray(centre, float)
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    X = [c]
    for i in range(c.size):
        for sgn in (-1.0, 1.0):
            x = c.copy()
            x[i] = np.clip(c[i] + sgn * half_width * (hi[i] - lo[i]), lo[i], hi[i])
            X.append(x)
    X = np.stack(X)
    if vmap:
        ev = _evaluate_batch(problem, jnp.asarray(X))
        obj, con, ok = (np.asarray(ev.objective), np.asarray(ev.constraints),
                        np.asarray(ev.success))
    else:
        obj, con, ok = [], [], []
        for x in X:
            try:
                e = evaluate_with_jacobian(problem, jnp.asarray(x))[0]
                obj.append(float(e.objective))
                con.append(np.asarray(e.constraints))
                ok.append(bool(e.success))
            except _SOLVE_ERRORS:  # a failed solve inside the Jacobian: a failed member
                obj.append(np.inf)
                con.append(np.full(3, np.inf))
                ok.append(False)
        obj, con, ok = np.array(obj), np.stack(con), np.array(ok)
    feas = ok & np.all(con <= 0, axis=1) & np.isfinite(obj)
    better = feas[1:] & (obj[1:] < obj[0] - 1e-9 * abs(obj[0]))
    return {"x": X, "objective": obj, "feasible": feas, "centre_objective": float(obj[0]),
            "centre_feasible": bool(feas[0]), "best_neighbour_objective":
            float(np.min(np.where(feas[1:], obj[1:], np.inf))),
            "confirmed": bool(feas[0]) and not bool(np.any(better)), "members": int(len(X)),
            "failed_members": int(np.sum(~ok)), "vmapped": vmap}


def _entry(scenario, name, profile, stats=None) -> dict:
    m = evaluate_profile(scenario, profile)
    e = {"name": name, "thrust_profile": profile.as_dict(), "objective": m["objective"],
         "min_tension": m["min_tension"], "min_tug_debris_distance": m["min_tug_debris_distance"],
         "closing_speed": m["closing_speed"], "burn_time": m["burn_end"],
         "coast_window": [m["burn_end"] + float(scenario.coast_gap),
                          m["burn_end"] + float(scenario.coast_gap + scenario.coast_horizon)],
         "success": m["success"]}
    if stats is not None:
        e["fresh_sample_mean"], e["fresh_sample_worst"] = stats["mean"], stats["worst"]
        e["fresh_sample_worst_min_tension"] = stats["worst_min_tension"]
        e["fresh_sample_worst_min_tug_debris_distance"] = stats["worst_min_tug_debris_distance"]
        e["fresh_sample_failed"] = stats["failed"]
        e["fresh_sample_retried_alone"] = stats["retried_alone"]
    return e


def burn_setup(delta_v: float, *, F_max: float = 10.0, coast_horizon: float = 100.0,
               coast_gap: float = 10.0, params: TowParams | None = None,
               line: TetherLine | None = None, shaper_ramp: float = 0.2,
               **kwargs) -> tuple[BurnScenario, dict]:
    """The scenario whose burn-time cap ``max_burn_time`` is 10 s after the longest
    classical burn (on a whole second), each profile's coast window ``coast_gap`` after
    its own burn end and ``coast_horizon`` long, 1 s saves to the common ``t_end``, and
    the classical profiles (:func:`tether_jax.design.classical_profiles`).
    ``kwargs``: the other :class:`BurnScenario` fields."""
    from . import _shapers as sh

    base = BurnScenario(params, line, delta_v=delta_v, F_max=F_max, coast_gap=coast_gap,
                        coast_horizon=coast_horizon, **kwargs)
    cl = sh.classical_profiles(base.params, base.line, delta_v, F_max, ramp=shaper_ramp)
    end = max(float(burn_end(p)) for p in cl["profiles"].values())
    sc = BurnScenario(base.params, base.line, delta_v=delta_v, F_max=F_max,
                      max_burn_time=float(math.ceil(end + 10.0)), coast_gap=coast_gap,
                      coast_horizon=coast_horizon, **kwargs)
    return sc, cl


def burn_report(scenario: BurnScenario, classical: dict, *, knots: int = 4, steps: int = 60,
                learning_rate: float = 0.05, polish_iterations: int = 15, robust: int = 0,
                seed: int = 0, validation_members: int = 8, check: bool = True,
                grid: bool = True, restarts: int = 3, callback=None) -> dict:
    """Classical shapers and the gradient-designed burn on one scenario.

    The shapers (``classical``, from :func:`burn_setup`) and the nominal optimum of
    :class:`BurnDesignProblem` (:func:`design_burn`: the best of
    :func:`start_candidates`, Adam with a decaying step on the augmented Lagrangian of
    :func:`tether_jax.design.optimise`, BFGS :func:`polish`), each re-simulated
    (:func:`evaluate_profile`); with ``robust >= 2`` also the robust optimum over
    ``robust`` fuel members (mass and fill, :func:`fuel_fill_sample` with ``seed``),
    started from the best of the nominal optimum and the start candidates, and every
    profile's mean / worst objective over ``validation_members`` fresh members.
    ``check``: autodiff vs central differences of ``(objective, constraints)`` at the
    start; ``grid``: :func:`star_grid` around each optimum, with at most ``restarts``
    restarts of :func:`refine_burn` from a lower neighbour per design, and for the
    nominal design once more from the robust optimum when that is lower on the nominal
    fuel (``optimum["robust_optimum_objective"]``; at most ``restarts`` more).

    Returns:
        the JSON-able dict of ``tether-jax optimise tow --manoeuvre burn --json`` (with
        ``robust >= 2``, ``problem`` lists the fresh members: ``fresh_m3`` [kg],
        ``fresh_l3`` [m]).
    """
    import jax.random as jr

    from .._optim import check_design_gradient, evaluate_with_jacobian

    cl = classical
    key = jr.key(seed)
    fresh = fuel_fill_sample(validation_members, key=jr.fold_in(key, 1)) if robust >= 2 else None

    def stats(p):
        return sample_statistics(scenario, p, *fresh) if fresh is not None else None

    shaper_rows = [_entry(scenario, k, p, stats(p)) for k, p in cl["profiles"].items()]
    box = free_box(knots, float(scenario.thrust_threshold / scenario.F_max))
    problem = BurnDesignProblem(scenario, knots)
    lon = cl["longitudinal"]
    period = 2 * math.pi / (lon["omega"] * math.sqrt(1 - lon["zeta"] ** 2))
    starts = start_candidates(scenario, knots, period)
    rep = {"objective_definition": OBJECTIVE_DEFINITION, "shapers": shaper_rows}
    if check:
        gc = check_design_gradient(problem, jnp.asarray(starts["trapezoid"]), 1e-4)
        rep["gradient_check"] = {"max_rel_error": gc["max_rel_error"],
                                 "rel_error": [float(v) for v in gc["rel_error"]],
                                 "outputs": ["objective", "tension", "distance", "burn_end"]}
    n_restarts = restarts if grid else 0
    kw = dict(steps=steps, learning_rate=learning_rate, polish_iterations=polish_iterations,
              restarts=n_restarts)
    d = design_burn(problem, box, starts, callback=callback, **kw)
    if grid and "grid" not in d:
        d["grid"] = star_grid(problem, box, d["x"])
    if robust >= 2:
        m3, l3 = fuel_fill_sample(robust, key=key)
        rob = BurnDesignProblem(scenario, knots, m3, l3)
        xr0 = np.clip(d["x"], np.asarray(box.lower) + 1e-3, np.asarray(box.upper) - 1e-3)
        dr = design_burn(rob, box, {"nominal_optimum": xr0} | starts, **kw)
        if grid and "grid" not in dr:
            dr["grid"] = star_grid(rob, box, dr["x"])
        try:  # the robust optimum on the nominal fuel: restart the nominal there if lower
            ev = evaluate_with_jacobian(problem, jnp.asarray(dr["x"]))[0]
            J_rob = float(ev.objective) if bool(ev.success) else math.inf
        except _SOLVE_ERRORS:
            J_rob = math.inf
        if grid and J_rob < d["objective"]:
            d = refine_burn(problem, box, d, restarts=len(d.get("restarts", [])) + max(
                n_restarts, 1), candidates={"robust_optimum": dr["x"]},
                polish_iterations=max(polish_iterations, 1))
    opt_prof = problem.profile(jnp.asarray(d["x"]))
    rep["optimum"] = _entry(scenario, "optimum", opt_prof, stats(opt_prof)) | {
        "x": box.as_dict(d["x"])} | _design_record(d)
    if robust >= 2:
        rep["optimum"]["robust_optimum_objective"] = J_rob
        rprof = rob.profile(jnp.asarray(dr["x"]))
        rep["robust"] = _entry(scenario, "robust", rprof, stats(rprof)) | {
            "x": box.as_dict(dr["x"]), "members": robust, "fuel_m3": [float(v) for v in m3],
            "fuel_l3": [float(v) for v in l3]} | _design_record(dr)
    rep["modes"] = {"longitudinal": cl["longitudinal"], "swing": cl["swing"]}
    rep["problem"] = {"delta_v": float(scenario.delta_v), "F_max": float(scenario.F_max),
                      "impulse": float(scenario.impulse),
                      "min_tension": float(scenario.min_tension),
                      "thrusting_threshold": float(scenario.thrust_threshold),
                      "min_distance": float(scenario.min_distance),
                      "max_burn_time": float(scenario.max_burn_time),
                      "coast_gap": float(scenario.coast_gap),
                      "coast_horizon": float(scenario.coast_horizon),
                      "t_end": float(scenario.t_end),
                      "stretch_scale": float(scenario.stretch_scale),
                      "speed_scale": float(scenario.speed_scale), "angle_scale": ANGLE_SCALE,
                      "knots": knots, "steps": steps, "polish_iterations": polish_iterations,
                      "restarts": n_restarts, "robust": robust, "seed": seed,
                      "validation_members": validation_members if robust >= 2 else 0}
    if fresh is not None:
        rep["problem"] |= {"fresh_m3": [float(v) for v in fresh[0]],
                           "fresh_l3": [float(v) for v in fresh[1]]}
    rep["simulate_args"] = scenario.simulate_args()
    return rep
