"""Gradient-based design of the deployment laws (Sazonov 2006, Sec. 3).

Scenario 1 (the default; :class:`SmoothKinematicLaw`):

Design ``x = (v0, cruise_ratio, stage1_fraction, brake_fraction)``:

- ``v0`` [m/s]: initial reel-out rate;
- ``cruise_ratio = v1 / v0`` in ``(0, 1)``: stage 1 decelerates from ``v0`` to ``v1``;
- ``stage1_fraction = (l1 - l0) / (l2 - l0)``: how much of the way to ``l2`` stage 1 takes;
- ``brake_fraction = (l4 - l3) / (l4 - l2)``: how much of the cruise is braking.

From them ``t1 = 2 (l1 - l0) / (v0 + v1)``, ``w0 = (v1 - v0) / t1 < 0`` and
``w1 = -v1^2 / (2 (l4 - l3)) < 0``, so every design inside the bounds satisfies the
conditions (23) (``0 < t1 < t2 < t3 < t4``, ``l1 < l2 < l3``) *by construction*; ``l0``,
``l2``, ``l4`` stay at the paper's values.

Objective (:class:`DeployDesignProblem`): the post-deployment libration, the time-mean of
``phi^2`` [rad^2] over ``[t4, t4 + window]`` (``phi = atan(x/z)`` of the capsule in the
orbital frame, :func:`tether_jax.tether.chain_diagnostics`); its square root times
``sqrt(2)`` is the libration amplitude of a sinusoid. Constraint: the tether tension
``>= T_min`` over the whole deployment and the window (soft-min on the output grid). The
design is optimised on the two-body model (``n_max = 2``) and verified on the N-mass model
with bead insertion (:func:`verify_deployment`).

Scenario 2 (``DeployDesignProblem(scenario="2")``; :class:`SmoothTensionLaw`): design
``x = (T0, brake_fraction)``, the stage-1 tension [N] and the same brake fraction, with
scenario 2's own ``l0 = 1`` m, ``v0 = v1 = 1`` m/s (:func:`tension_law_from_design`).
Stage 1 runs at tension ``T0`` until the reel-out rate returns to ``v1`` (an event:
``t1``, ``l1`` and their design derivatives come from the solve), then cruise and braking
as scenario 1; ``w1 = -v1^2 / (2 fb (l4 - l2))`` keeps (23) by construction. Same
objective; the constraint counts the stage-1 tension once, as ``T0`` itself.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .. import environment as envm
from .. import tether as tt
from ._optim import Box, Evaluation, soft_min

DEPLOY_NAMES = ("v0", "cruise_ratio", "stage1_fraction", "brake_fraction")
"""Names of the deployment design variables, in order."""

TENSION_NAMES = ("T0", "brake_fraction")
"""Names of the scenario-2 design variables, in order."""

SCENARIOS = ("1", "2")
"""Scenarios the design layer optimises."""


def paper_deploy_design() -> np.ndarray:
    """The paper's scenario 1 as a design: v0 = 1.5 m/s, v1 = 1 m/s, w0 = -0.0013 m/s^2,
    w1 = -0.001 m/s^2 (l0 = 1 m, l2 = 3000 m, l4 = 31000 m)."""
    law = tt.KinematicLaw()
    return design_from_law(law)


def design_from_law(law) -> np.ndarray:
    """The design vector of a concrete :class:`tether_jax.tether.KinematicLaw`."""
    v0, v1, w0, w1 = (float(law.v0), float(law.v1), float(law.w0), float(law.w1))
    l0, l2, l4 = float(law.l0), float(law.l2), float(law.l4)
    t1 = (v1 - v0) / w0
    l1 = l0 + v0 * t1 + 0.5 * w0 * t1 * t1
    brake = v1 * v1 / (-2.0 * w1)
    return np.array([v0, v1 / v0, (l1 - l0) / (l2 - l0), brake / (l4 - l2)])


def law_from_design(x: Float[Array, " 4"], *, l0=1.0, l2=3000.0, l4=31000.0):
    """The :class:`tether_jax.tether.KinematicLaw` of a design (consistent with (23)).

    Example:
        >>> law = law_from_design(jnp.asarray(paper_deploy_design()))
        >>> round(float(law.w0), 6), round(float(law.w1), 6)
        (-0.0013, -0.001)
    """
    v0, ratio, f1, fb = x[0], x[1], x[2], x[3]
    _check_fractions(("cruise_ratio", ratio), ("stage1_fraction", f1), ("brake_fraction", fb))
    v1 = ratio * v0
    t1 = 2.0 * f1 * (l2 - l0) / (v0 + v1)
    w0 = (v1 - v0) / t1
    w1 = -(v1 * v1) / (2.0 * fb * (l4 - l2))
    return tt.KinematicLaw(l0=l0, v0=v0, w0=w0, v1=v1, w1=w1, l2=l2, l4=l4)


def _check_fractions(*named) -> None:
    """Raise if a concrete design fraction lies outside the open interval (0, 1) (traced
    values pass: the :class:`Box` keeps the optimiser's designs inside)."""
    for name, v in named:
        try:
            f = float(v)
        except (jax.errors.ConcretizationTypeError, jax.errors.TracerArrayConversionError,
                TypeError):
            continue
        if not 0.0 < f < 1.0:
            raise ValueError(f"design `{name}` must lie in (0, 1), got {f!r}.")


def paper_tension_design() -> np.ndarray:
    """The paper's scenario 2 as a design: T0 = 0.025 N, brake fraction 1/56 (v1 = 1 m/s,
    w1 = -0.001 m/s^2, l2 = 3000 m, l4 = 31000 m)."""
    return tension_design_from_law(tt.TensionLaw())


def tension_design_from_law(law) -> np.ndarray:
    """The design vector ``(T0, brake_fraction)`` of a concrete
    :class:`tether_jax.tether.TensionLaw`."""
    v1, w1, l2, l4 = (float(law.v1), float(law.w1), float(law.l2), float(law.l4))
    return np.array([float(law.tension), v1 * v1 / (-2.0 * w1) / (l4 - l2)])


def tension_law_from_design(x: Float[Array, " 2"], *, l0=1.0, v0=1.0, v1=1.0, l2=3000.0,
                            l4=31000.0):
    """The :class:`tether_jax.tether.TensionLaw` of a design ``(T0 [N], brake_fraction)``.

    ``w1 = -v1^2 / (2 fb (l4 - l2))``, so ``l3 = l4 - fb (l4 - l2) > l2`` for every
    ``fb < 1`` (the part of (23) a tension law must satisfy before the run; ``t1``, ``l1``
    come from the stage-1 event).

    Example:
        >>> law = tension_law_from_design(jnp.asarray(paper_tension_design()))
        >>> round(float(law.tension), 6), round(float(law.w1), 6)
        (0.025, -0.001)
    """
    _check_fractions(("brake_fraction", x[1]))
    w1 = -(v1 * v1) / (2.0 * x[1] * (l4 - l2))
    return tt.TensionLaw(tension=x[0], l0=l0, v0=v0, v1=v1, w1=w1, l2=l2, l4=l4)


def _ramp_integrals(s, eps):
    """``H``, ``int H`` and ``int int H`` of the quintic smooth step ``H`` centred on
    ``s = 0`` with width ``eps`` (``H = 0`` before, 1 after)."""
    u = jnp.clip(s / eps + 0.5, 0.0, 1.0)
    after = jnp.maximum(s - 0.5 * eps, 0.0)
    h = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    i1 = eps * u**4 * (2.5 + u * (-3.0 + u)) + after
    i2 = (eps * eps * u**5 * (0.5 - 0.5 * u + u * u / 7.0)
          + 0.5 * eps * after + 0.5 * after * after)
    return h, i1, i2


def _smooth_brake(t, t3, t4, w1, eps):
    """Contributions ``(dl, dl', dl'')`` of stage 4 (``l'' = w1`` on ``[t3, t4]``) with
    both jumps of ``l''`` spread over ``eps`` seconds: added to the cruise
    ``l1 + v1 (t - t1)``. Zero before ``t3 - eps/2``; from ``t4 + eps/2`` on,
    ``dl = w1 (t4 - t3) (t - (t3 + t4)/2)`` and ``dl' = w1 (t4 - t3)``, as for the sharp
    brake (the ``eps^2/56`` offsets of the two windows cancel)."""
    h3, a3, b3 = _ramp_integrals(t - t3, eps)
    h4, a4, b4 = _ramp_integrals(t - t4, eps)
    return w1 * (b3 - b4), w1 * (a3 - a4), w1 * (h3 - h4)


class SmoothKinematicLaw(tt.AbstractDeploymentLaw):
    """Scenario 1 (a :class:`tether_jax.tether.KinematicLaw`) with each jump of ``l''``
    (at ``t1``, ``t3``, ``t4``) spread over ``smoothing`` seconds by a C2 smooth step.

    The smooth step is antisymmetric about the switch, so ``l'`` equals the paper law's
    outside the windows and ``l`` differs from it by at most ``|w| smoothing^2/56``
    (below 1 cm for the paper's law and 20 s). Why: with switches at design-dependent
    times and diffrax's step locations carrying no derivative, a sharp switch hides its
    timing derivative from autodiff; a smooth one does not (checked against central
    differences in the tests). ``stage_times`` gives no jump times (nothing to land on).

    Attributes:
        law: the :class:`tether_jax.tether.KinematicLaw` being smoothed.
        smoothing: window width [s] (must be shorter than every stage).
    """

    law: tt.KinematicLaw
    smoothing: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=20.0)

    def initial_length(self):
        return self.law.l0

    def initial_rate(self):
        return self.law.v0

    def initial_phase(self):
        return self.law.initial_phase()

    def switch_times(self) -> Float[Array, " 4"]:
        """``t1 .. t4`` [s] of the underlying law."""
        return self.law.stage_times(self.law.initial_phase())

    def profile(self, t, phase):
        k = self.law
        t1, _, t3, t4 = (self.switch_times()[i] for i in range(4))
        eps = self.smoothing
        h1, a1, b1 = _ramp_integrals(t - t1, eps)
        bl, bv, ba = _smooth_brake(t, t3, t4, k.w1, eps)
        l = k.l0 + k.v0 * t + k.w0 * (0.5 * t * t - b1) + bl
        ldot = k.v0 + k.w0 * (t - a1) + bv
        lddot = k.w0 * (1.0 - h1) + ba
        return l, ldot, lddot


class SmoothTensionLaw(tt.AbstractDeploymentLaw):
    """Scenario 2 (a :class:`tether_jax.tether.TensionLaw`) with the jumps of ``l''`` at
    the braking start ``t3`` and the stop ``t4`` spread over ``smoothing`` seconds, as in
    :class:`SmoothKinematicLaw`.

    Stage 1 is unchanged: tension ``T0``, free length, ended by the event ``l' = v1``,
    whose time ``t1`` and length ``l1`` (``phase``) are differentiable through the event
    (implicit function theorem). ``t3 = t1 + (l3 - l1)/v1`` and ``t4 = t3 - v1/w1`` move
    with them and with ``w1``; a sharp switch there leaves its timing derivative to the
    solver's step locations, which carry none (the sharp law's gradient check is 8x worse,
    docs/design.md), a smooth one puts it in the vector field. After ``t1``,
    ``l'`` equals the paper law's outside the two windows and ``l`` differs from it by at
    most ``|w1| smoothing^2/56`` (7 mm for ``w1 = -0.001`` m/s^2 and 20 s), and not at all
    from ``t4 + smoothing/2`` on (``l = l4``). ``stage_times`` gives no jump times.

    Attributes:
        law: the :class:`tether_jax.tether.TensionLaw` being smoothed.
        smoothing: window width [s] (must be shorter than the cruise and the braking).
    """

    law: tt.TensionLaw
    smoothing: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=20.0)

    def initial_length(self):
        return self.law.l0

    def initial_rate(self):
        return self.law.v0

    def tension_controlled(self):
        return True

    def stage1_tension(self):
        return self.law.tension

    def stage1_end_rate(self):
        return self.law.v1

    def switch_times(self, phase) -> Float[Array, " 4"]:
        """``t1 .. t4`` [s] of the underlying law for the stage-1 end ``phase``."""
        return self.law.stage_times(phase)

    def profile(self, t, phase):
        k = self.law
        _, _, t3, t4 = (self.switch_times(phase)[i] for i in range(4))
        bl, bv, ba = _smooth_brake(t, t3, t4, k.w1, self.smoothing)
        return phase.l1 + k.v1 * (t - phase.t1) + bl, k.v1 + bv, ba


def default_deploy_box() -> Box:
    """Bounds: v0 in [0.5, 3] m/s, v1/v0 in [0.2, 0.95], stage-1 fraction in [0.05, 0.98],
    brake fraction in [0.002, 0.95] (log-scaled).

    The brake-fraction floor keeps the braking stage (``2 fb (l4 - l2) / v1`` seconds) at
    39 s or longer even at the box's fastest cruise (``v1 = 2.85`` m/s), twice the 20 s
    smoothing window of :class:`SmoothKinematicLaw`; at the paper's ``v1 = 1`` m/s it is
    56 m of braking at ``w1 = -0.0089`` m/s^2."""
    return Box(DEPLOY_NAMES, [0.5, 0.2, 0.05, 0.002], [3.0, 0.95, 0.98, 0.95],
               (False, False, False, True))


def default_tension_box() -> Box:
    """Bounds of the scenario-2 design: T0 in [0.005, 0.0255] N and brake fraction in
    [0.002, 0.95], both log-scaled.

    The T0 ceiling keeps stage 1 a deployment (two-body, J2, paper start): the lowest
    reel-out rate of stage 1 falls with T0 (0.83 m/s at 0.015 N, 0.10 m/s at the paper's
    0.025 N) and reaches 0 at 0.0259 N; above it the reel must wind the tether back in
    (minimum rate -0.12 m/s at 0.027 N), and above 0.02961 N the rate never returns to
    ``v1``, so stage 1 never ends (``t1`` = 2192, 2347, 4150 s at 0.025, 0.027,
    0.029 N). At the ceiling ``t1`` is about 2.2e3 s, well inside the default
    :attr:`DeployDesignProblem.stage1_horizon` (4000 s). The floor is below any useful
    ``T_min`` (the constraint, not the box, bounds T0 from below). Brake-fraction floor as
    :func:`default_deploy_box` (112 s of braking at ``v1 = 1`` m/s)."""
    return Box(TENSION_NAMES, [0.005, 0.002], [0.0255, 0.95], (True, True))


def design_environment(orbit=None, *, drag: bool = False) -> "tt.TetherEnvironment":
    """J2 gravity; with ``drag`` also the exponential atmosphere of the deploy CLI's
    defaults (7.248e-11 kg/m^3 at 250 km, H = 45.546 km).

    The design runs without drag by default: the capsule's ballistic coefficient jumps
    when the deployed length crosses 3000 m (its inflation), a switch at a
    design-dependent time whose timing derivative autodiff through the solver does not
    see. The report re-checks both laws with drag (``with_drag``)."""
    orbit = tt.OrbitParams() if orbit is None else orbit
    atm = envm.ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3) if drag else None
    return tt.default_environment(orbit, gravity=envm.J2Gravity(), atmosphere=atm)


class DeployRun(eqx.Module):
    """Diagnostics of one deployment run on the design's output grid.

    Attributes:
        t: [s]; phi: libration angle [rad]; d: chain deviation [m]; tension_min: smallest
        segment tension [N] (all ``(times,)``); post: mask of the post-deployment window;
        stage1: mask of the outputs in a tension-controlled stage 1 (scenario 2; all
        ``False`` in scenario 1); t1, l1: end of stage 1 [s, m]; t4: end of deployment
        [s]; min_tension_steps: smallest tension over every accepted solver step [N];
        success.
    """

    t: Float[Array, " times"]
    phi: Float[Array, " times"]
    d: Float[Array, " times"]
    tension_min: Float[Array, " times"]
    post: Array
    stage1: Array
    t1: Float[Array, ""]
    l1: Float[Array, ""]
    t4: Float[Array, ""]
    min_tension_steps: Float[Array, ""]
    success: Array


class DeployDesignProblem(eqx.Module):
    """Objective and tension constraint of a deployment design (scenario 1 or 2).

    Scenario 1: design :data:`DEPLOY_NAMES`, law :class:`SmoothKinematicLaw`; the
    constraint is the soft-min of the tension over the output grid. Scenario 2: design
    :data:`TENSION_NAMES`, law :class:`SmoothTensionLaw`. Its end of deployment ``t4``
    (hence the output grid) depends on the stage-1 event, so each run first solves up to
    ``stage1_horizon`` to find ``t1``, ``l1`` (differentiable through the event), then the
    whole deployment on the grid built from them. The stage-1 tension is exactly ``T0``,
    so on the two-body model (``n_max = 2``) the constraint's soft-min runs over ``T0``
    once plus the grid tensions after stage 1 (with every stage-1 grid point in it, the
    soft-min's ``s log k`` margin would change by a step each time a grid point crossed
    ``t1``); with more points beads may be inserted during stage 1, the other segments'
    tensions differ from ``T0``, and the soft-min runs over the whole grid. A run whose stage 1 has not
    ended by ``stage1_horizon`` is a failure (``success = False``, objective ``inf``).

    Attributes:
        environment: :class:`tether_jax.tether.TetherEnvironment`.
        orbit: :class:`tether_jax.tether.OrbitParams`.
        min_tension: ``T_min`` [N]; softness: soft-min scale [N]; window: post-deployment
        window [s]; smoothing: switch window [s]; stage1_horizon: scenario 2's search
        horizon for ``t1`` [s]; scenario: ``"1"`` or ``"2"`` (static); n_deploy, n_post:
        output times during / after deployment (static); n_max: points of the chain
        (static; 2 = two-body model); rtol, atol (static).
    """

    environment: tt.TetherEnvironment
    orbit: tt.OrbitParams
    min_tension: Float[Array, ""]
    softness: Float[Array, ""]
    window: Float[Array, ""]
    smoothing: Float[Array, ""]
    stage1_horizon: Float[Array, ""]
    scenario: str = eqx.field(static=True)
    n_deploy: int = eqx.field(static=True)
    n_post: int = eqx.field(static=True)
    n_max: int = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)

    def __init__(self, *, environment=None, orbit=None, min_tension: float = 0.02,
                 softness: float | None = None, window: float = 5400.0, n_deploy: int = 200,
                 n_post: int = 100, n_max: int = 2, rtol: float = 1e-8, atol: float = 1e-7,
                 smoothing: float = 20.0, scenario: str = "1", stage1_horizon: float = 4000.0):
        if scenario not in SCENARIOS:
            raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")
        if not min_tension > 0:
            raise ValueError(f"`min_tension` must be > 0, got {min_tension}.")
        if not window > 0:
            raise ValueError(f"`window` must be > 0, got {window}.")
        if not (np.isfinite(stage1_horizon) and stage1_horizon > 0):
            raise ValueError(f"`stage1_horizon` must be finite and > 0 [s], "
                             f"got {stage1_horizon}.")
        if not (np.isfinite(smoothing) and smoothing > 0):
            raise ValueError(f"`smoothing` must be finite and > 0 [s], got {smoothing}.")
        for name, v, lo in (("n_deploy", n_deploy, 2), ("n_post", n_post, 2), ("n_max", n_max, 2)):
            if not isinstance(v, int) or v < lo:
                raise ValueError(f"`{name}` must be an int >= {lo}, got {v!r}.")
        self.orbit = tt.OrbitParams() if orbit is None else orbit
        self.environment = design_environment(self.orbit) if environment is None else environment
        self.min_tension = jnp.asarray(float(min_tension))
        self.softness = jnp.asarray(0.02 * min_tension if softness is None else float(softness))
        self.window = jnp.asarray(float(window))
        self.smoothing = jnp.asarray(float(smoothing))
        self.stage1_horizon = jnp.asarray(float(stage1_horizon))
        self.scenario = scenario
        self.n_deploy, self.n_post, self.n_max = n_deploy, n_post, n_max
        self.rtol, self.atol = rtol, atol

    @property
    def names(self) -> tuple[str, ...]:
        """Design variable names of the scenario."""
        return DEPLOY_NAMES if self.scenario == "1" else TENSION_NAMES

    def law(self, x) -> tt.AbstractDeploymentLaw:
        """The smoothed law of design ``x`` (:class:`SmoothKinematicLaw` or
        :class:`SmoothTensionLaw`).

        Raises:
            ValueError: ``x`` is not a vector of one value per design variable.
        """
        if jnp.shape(x) != (len(self.names),):
            raise ValueError(f"scenario-{self.scenario} design `x` must have shape "
                             f"({len(self.names)},) for {self.names}, got {jnp.shape(x)}.")
        if self.scenario == "1":
            return SmoothKinematicLaw(law_from_design(x), self.smoothing)
        return SmoothTensionLaw(tension_law_from_design(x), self.smoothing)

    def _grid(self, t4):
        during = jnp.linspace(0.0, 1.0, self.n_deploy) * t4
        after = t4 + jnp.linspace(0.0, 1.0, self.n_post + 1)[1:] * self.window
        return jnp.concatenate([during, after])

    def run(self, x: Float[Array, " vars"], n_max: int | None = None) -> DeployRun:
        """Deploy with the law of design ``x`` on an ``n_max``-point chain.

        Scenario 2 solves twice with one compiled program (a two-iteration ``lax.scan``):
        on ``[0, stage1_horizon]`` for ``t1``, ``l1`` and so ``t4``, then on the grid
        built from that ``t4``."""
        n_max = self.n_max if n_max is None else n_max
        law = self.law(x)
        model, y0 = tt.paper_deployment(self.scenario, n_max=n_max, orbit=self.orbit,
                                        environment=self.environment, law=law)

        def solve(ts):
            return tt.deploy(model, y0, ts, rtol=self.rtol, atol=self.atol, throw=False)

        if self.scenario == "1":
            t4 = law.switch_times()[3] + 0.5 * self.smoothing
            ts = self._grid(t4)
            res, ended = solve(ts), jnp.asarray(True)
        else:
            def step(ts, _):
                r = solve(ts)
                t4 = law.switch_times(r.phase)[3] + 0.5 * self.smoothing
                return self._grid(t4), (r, r.success & ~r.tension_control[-1], ts, t4)

            n = self.n_deploy + self.n_post
            first = jnp.linspace(0.0, 1.0, n) * self.stage1_horizon
            _, (both, ok, grids, t4s) = jax.lax.scan(step, first, None, length=2)
            res = jax.tree.map(lambda v: v[1], both)
            ended, ts, t4 = ok[0], grids[1], t4s[0]
        diag = tt.chain_diagnostics(model, res)
        post = jnp.arange(ts.shape[0]) >= self.n_deploy - 1
        return DeployRun(ts, diag.phi, diag.d, diag.tension_min, post, res.tension_control,
                         res.phase.t1, res.phase.l1, t4, res.min_tension, res.success & ended)

    def __call__(self, x: Float[Array, " vars"]) -> Evaluation:
        r = self.run(x)
        objective = libration_measure(r)
        if self.scenario == "1" or self.n_max > 2:
            t_low = soft_min(r.tension_min, self.softness)
        else:  # two-body stage 1: the one segment's tension is T0 itself
            after = jnp.where(r.stage1, jnp.inf, r.tension_min)
            t_low = soft_min(jnp.concatenate([x[:1], after]), self.softness)
        g = (self.min_tension - t_low) / self.min_tension
        objective = jnp.where(r.success, objective, jnp.inf)
        return Evaluation(objective, g[None], r.success)


def libration_measure(run: DeployRun) -> Float[Array, ""]:
    """Time-mean of ``phi^2`` [rad^2] over the post-deployment window (trapezoidal)."""
    t = run.t
    s = jnp.where(run.post, run.phi**2, 0.0)
    both = run.post[1:] & run.post[:-1]
    area = jnp.sum(jnp.where(both, 0.5 * (s[1:] + s[:-1]) * jnp.diff(t), 0.0))
    span = jnp.sum(jnp.where(both, jnp.diff(t), 0.0))
    return area / span


def deployment_summary(run: DeployRun) -> dict[str, float]:
    """Concrete numbers of a run: RMS and peak post-deployment libration [rad], peak chain
    deviation after deployment [m], minimum tension on the grid and over the steps [N],
    end of stage 1 ``t1`` [s] and ``l1`` [m], t4 [s]."""
    post = np.asarray(run.post)
    phi = np.asarray(run.phi)
    return {
        "phi_rms_post": float(np.sqrt(libration_measure(run))),
        "phi_max_post": float(np.max(np.abs(phi[post]))),
        "d_max_post": float(np.max(np.asarray(run.d)[post])),
        "tension_min_grid": float(np.min(np.asarray(run.tension_min))),
        "tension_min_steps": float(run.min_tension_steps),
        "t1": float(run.t1),
        "l1": float(run.l1),
        "t4": float(run.t4),
        "success": bool(run.success),
    }


def verify_deployment(problem: DeployDesignProblem, x, n_max: int = 10) -> dict[str, float]:
    """Run design ``x`` on the N-mass chain with bead insertion (``n_max`` points) and
    return :func:`deployment_summary` (the chain's own output grid and tolerances)."""
    if not isinstance(n_max, int) or n_max < 3:
        raise ValueError(f"`n_max` must be an int >= 3 for the N-mass check, got {n_max!r}.")
    return deployment_summary(_run_n(problem, jnp.asarray(x, float), n_max))


@eqx.filter_jit
def _run_n(problem: DeployDesignProblem, x, n_max: int) -> DeployRun:
    return problem.run(x, n_max)


def deploy_report(
    *,
    scenario: str = "1",
    steps: int = 300,
    min_tension: float = 0.02,
    window: float = 5400.0,
    learning_rate: float = 0.05,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    verify_n_max: int = 10,
    check: bool = True,
    x0=None,
    grid_vmap: bool = True,
    rel_step: float = 1e-3,
    callback=None,
) -> dict:
    """Optimise the scenario-1 (default) or scenario-2 law on the two-body model and
    record everything.

    See :func:`tether_jax.design.design_report`; the start is the paper's law of the
    scenario unless ``x0`` is given (bounds :func:`default_deploy_box`,
    :func:`default_tension_box`). Extras: ``laws`` (the law's parameters and stage times
    ``t1..t4`` [s] of the baseline and the optimum; scenario 2's from the two-body run's
    stage-1 event), ``two_body`` (:func:`deployment_summary` of both) and, when
    ``verify_n_max >= 3``, ``n_mass`` (the same on the ``verify_n_max``-point chain with
    bead insertion) and ``with_drag`` (two-body, the atmosphere on). ``grid_vmap``: as
    :func:`tether_jax.design.grid_search` (default: one vmapped program; ``False``: one
    by one, no extra compilation).
    ``rel_step``: finite-difference step of the gradient check (relative). With adaptive
    steps the objective is smooth only to about ``1e-5`` relative at rtol 1e-8 (step-size
    jitter), so smaller steps measure that noise, not the gradient (docs/design.md).

    Returns:
        a JSON-able dict (NumPy arrays) with the problem settings under ``"problem"``.

    Raises:
        ValueError: unknown ``scenario``.
    """
    from ._optim import design_report

    if scenario not in SCENARIOS:
        raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")
    box = default_deploy_box() if scenario == "1" else default_tension_box()
    base = paper_deploy_design() if scenario == "1" else paper_tension_design()
    x0 = base if x0 is None else np.asarray(x0, float)
    problem = DeployDesignProblem(min_tension=min_tension, window=window, scenario=scenario)
    rep = design_report(problem, box, x0, base, steps=steps, learning_rate=learning_rate,
                        grid_points=grid_points, grid_half_width=grid_half_width, check=check,
                        grid_vmap=grid_vmap, rel_step=rel_step, callback=callback)
    rep["laws"], rep["two_body"], rep["n_mass"], rep["with_drag"] = {}, {}, {}, {}
    drag_problem = DeployDesignProblem(min_tension=min_tension, window=window,
                                       environment=design_environment(drag=True),
                                       scenario=scenario)
    for name in ("baseline", "optimum"):
        x = jnp.asarray(rep[name]["x"])
        rep["two_body"][name] = deployment_summary(_run_n(problem, x, 2))
        if scenario == "1":
            law = law_from_design(x)
            keys, phase = ("v0", "w0", "v1", "w1", "l0", "l2", "l4"), law.initial_phase()
        else:
            law = tension_law_from_design(x)
            keys = ("tension", "v0", "v1", "w1", "l0", "l2", "l4")
            phase = tt.LawPhase(rep["two_body"][name]["t1"], rep["two_body"][name]["l1"])
        rep["laws"][name] = {k: float(getattr(law, k)) for k in keys}
        rep["laws"][name]["stage_times_s"] = np.asarray(law.stage_times(phase))
        rep["with_drag"][name] = deployment_summary(_run_n(drag_problem, x, 2))
        if verify_n_max >= 3:
            rep["n_mass"][name] = verify_deployment(problem, x, verify_n_max)
    rep["problem"] = {"scenario": scenario,
                      "objective": "time-mean of phi^2 over [t4, t4 + window] [rad^2]",
                      "window_s": window, "min_tension_N": min_tension,
                      "two_body_n_max": 2, "verify_n_max": verify_n_max,
                      "environment": "J2 gravity, no drag (with_drag: exponential "
                                     "atmosphere 7.248e-11 kg/m^3 at 250 km, H = 45.546 km)",
                      "smoothing_s": float(problem.smoothing), "rtol": problem.rtol}
    if scenario == "2":
        rep["problem"]["stage1_horizon_s"] = float(problem.stage1_horizon)
    return rep
