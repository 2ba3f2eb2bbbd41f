"""The ``burn`` manoeuvre of the spatial elastic tow: a velocity change without ringing.

The spatial tow (:func:`tether_jax.tow.simulate_spatial`, elastic tether) starts at rest
in the straight configuration, off the thrust axis by the attitude ``(alpha0, beta0)``
(``theta0 = phi0 = chi0 = 0``: debris axis, tether and fuel on one line), the tether
pre-stretched by the tension of the initial thrust (the simulator's default). The tug
delivers the velocity change ``delta_v`` [m/s], the impulse of its thrust profile
divided by the nominal total mass ``M = m1 + m2 + m3``, never above ``F_max``, then
coasts (``F = 0``) to ``t_end``.

:class:`BurnScenario` holds the tow, the velocity change and the limits. The metrics of a
run (:meth:`BurnScenario.metrics`, :func:`evaluate_profile`): the objective and the closing
speed of :func:`~tether_jax.design.burn_objective` and :func:`~tether_jax.design.closing_speed`
on the coast window, and

- **min_tension**: the smallest tension while the tug is *thrusting*, ``F(t) >= F_thr =
  T_min M / (M - m1)`` (:attr:`BurnScenario.thrust_threshold`: the least thrust whose
  steady tension ``F (M - m1) / M`` reaches ``T_min``, 0.5286 N for the Table 1 bodies,
  3700 kg with a 200 kg tug, and ``T_min = 0.5`` N), located on the continuous solution
  (the simulator's ``min_tension_thrusting``: solver steps end where ``F`` crosses
  ``F_thr``, the minimum is refined between step ends), 0 where the tether is slack while
  thrusting; constraint ``>= T_min``, on the *signed* minimum (negative by how far a slack
  tether is from taut, so that the constraint has a slope there). A ramp down counts
  while ``F >= F_thr`` (a ramp's kink excites the longitudinal mode, so the tension can
  dip below its static value there: that dip counts, and so does a step down that
  slackens the tether while the tug still thrusts; the shapers' numbers are reported as
  they are);
- **min_tug_debris_distance**: the simulator's located minimum over the whole run;
  constraint: the distance from ``t_b`` to the window's end ``>= min_distance``;
- the burn ends by ``max_burn_time``.

Every profile is padded to :data:`MAX_KNOTS` knots (:func:`pad_profile`) so that all burns
share one compiled simulation; :func:`sample_statistics` runs one profile over a fuel
sample (:func:`fuel_fill_sample`: mass and fill).
"""

import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..._xla import options_jit
from ...tow import ThrustProfile, TowParams
from ...tow.spatial import SpatialTow, TetherLine, simulate_spatial
from .._box import soft_min
from ._objective import burn_end, burn_objective, closing_speed

MAX_KNOTS = 64
"""Every profile is padded to this many knots (zero thrust after its end) so that all
burns share one compiled simulation."""

MAX_SEGMENTS = 64
"""Taut/slack switch budget of a run: :func:`simulate_spatial`'s default, as ``tow
simulate`` runs it (a ringing slack tether switches twice a period)."""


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
                                thrust_profile=pad_profile(profile),
                                thrust_floor=self.thrust_threshold, t_end=self.t_end,
                                n_out=self.n_out, rtol=self.rtol, atol=self.atol,
                                max_segments=MAX_SEGMENTS, adjoint=adjoint)

    def metrics(self, profile: ThrustProfile, res) -> dict:
        """Objective, min tension while thrusting (located; and signed, the constraint's),
        closing speed, burn end, located min distance, the coast's (burn end to window
        end) soft minimum of the distance, of one run."""
        ts = res.ts
        a = res.angles
        tb = burn_end(profile)
        kw = dict(burn_end=tb, coast_gap=self.coast_gap, coast_horizon=self.coast_horizon)
        J = burn_objective(ts, res.tug_debris_distance, a[:, 0], a[:, 1], a[:, 2], a[:, 3],
                           stretch_scale=self.stretch_scale, speed_scale=self.speed_scale,
                           **kw)
        coast = (ts >= tb) & (ts <= tb + self.coast_gap + self.coast_horizon)
        D_coast = jnp.where(coast, res.tug_debris_distance, jnp.inf)
        return {"objective": J, "min_tension": jnp.maximum(res.min_tension_thrusting, 0.0),
                "closing_speed": closing_speed(ts, res.tug_debris_distance, **kw),
                "burn_end": tb,
                "min_tug_debris_distance": res.min_distance,
                "signed_min_tension": res.min_tension_thrusting,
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
