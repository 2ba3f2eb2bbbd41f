"""Gradient-based design of the deployment laws (Sazonov 2006, Sec. 3): the problem.

The designs and their laws (scenario 1: :class:`SmoothKinematicLaw`, design
:data:`DEPLOY_NAMES`; scenario 2: :class:`SmoothTensionLaw`, design :data:`TENSION_NAMES`)
are in ``_laws``; the reports (optimisation, verification, re-simulation with the paper's
sharp law as ``tether-jax deploy`` runs it) in ``_report``.

Objective (:class:`DeployDesignProblem`): the post-deployment libration, the time-mean of
``phi^2`` [rad^2] over ``[t4, t4 + window]`` (``phi = atan(x/z)`` of the capsule in the
orbital frame, :func:`tether_jax.tether.chain_diagnostics`); its square root times
``sqrt(2)`` is the libration amplitude of a sinusoid. On the N-mass chain
(``n_max > 2``) ``bending_weight`` adds the time-mean of the bending angle
``beta = 4 d / l4`` squared over the same window (:func:`bending_measure`; ``d`` the chain
deviation, ``l4`` the final length; ``4 d / l`` is the end slope of a parabolic arc of sag
``d`` on a chord ``l``). Constraint: the tether tension ``>= T_min`` over the whole
deployment and the window (soft-min on the output grid). Scenario 2 counts its stage-1
tension once, as ``T0`` itself, on the two-body model.

With an atmosphere the capsule's ballistic coefficient jumps when the deployed length
crosses 3000 m (its inflation): a switch at a design-dependent time. ``inflation_width``
spreads it over that many metres of deployed length (:class:`SmoothInflationChain`), so
that autodiff sees its timing (the sharp switch's gradient is 2 % off, docs/design.md).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ... import environment as envm
from ... import tether as tt
from .._box import Box, soft_min
from .._problem import AbstractDesignProblem, Evaluation
from ._laws import (
    DEPLOY_NAMES,
    SCENARIOS,
    TENSION_NAMES,
    SmoothKinematicLaw,
    SmoothTensionLaw,
    _ramp_integrals,
    default_deploy_box,
    default_tension_box,
    law_from_design,
    tension_law_from_design,
)


def design_environment(orbit=None, *, drag: bool = False) -> "tt.TetherEnvironment":
    """J2 gravity; with ``drag`` also the exponential atmosphere of the deploy CLI's
    defaults (7.248e-11 kg/m^3 at 250 km, H = 45.546 km).

    The two-body design runs without drag by default: the capsule's ballistic coefficient
    jumps when the deployed length crosses 3000 m (its inflation), a switch at a
    design-dependent time whose timing derivative autodiff through the solver does not
    see; the chain design smooths it (:class:`SmoothInflationChain`). The two-body report
    re-checks both laws with drag (``with_drag``)."""
    orbit = tt.OrbitParams() if orbit is None else orbit
    atm = envm.ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3) if drag else None
    return tt.default_environment(orbit, gravity=envm.J2Gravity(), atmosphere=atm)


class SmoothInflationChain(tt.BeadChain):
    """The :class:`tether_jax.tether.BeadChain` with the capsule's inflation (its
    ballistic coefficient from ``c_capsule_initial`` to ``c_capsule`` at the deployed
    length ``c_capsule_switch_length``) spread over ``inflation_width`` metres of length by
    the C2 quintic smooth step centred on the switch length.

    Outside ``switch length +- width/2`` it equals the sharp chain. Why: the switch time
    moves with the design, and diffrax's step locations carry no derivative, so a sharp
    switch hides its timing derivative from autodiff (measured: 2.1e-2 relative gradient
    error on the 4-point chain with drag, 3.0e-4 smoothed over 20 m; docs/design.md).

    Attributes:
        inflation_width: [m], > 0 (20 m is 20 s at the paper's 1 m/s cruise).
    """

    inflation_width: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=20.0)

    def ballistic(self, t, y, config):
        s = self.system
        if self.law is None:
            return super().ballistic(t, y, config)
        l_law = self.law_length(t, config)[0]
        length = jnp.where(config.tension_control, self.deployed_length(t, y, config), l_law)
        h, _, _ = _ramp_integrals(length - s.c_capsule_switch_length, self.inflation_width)
        c_cap = s.c_capsule_initial + (s.c_capsule - s.c_capsule_initial) * h
        n = self.num_points
        return jnp.concatenate([s.c_satellite[None], jnp.full((n - 2,), s.c_bead), c_cap[None]])


class DeployRun(eqx.Module):
    """Diagnostics of one deployment run on the design's output grid.

    Attributes:
        t: [s]; phi: libration angle [rad]; d: chain deviation [m]; tension_min: smallest
        segment tension [N] (all ``(times,)``); post: mask of the post-deployment window;
        stage1: mask of the outputs in a tension-controlled stage 1 (scenario 2; all
        ``False`` in scenario 1); t1, l1: end of stage 1 [s, m]; t4: end of deployment
        [s]; l4: final length [m]; min_tension_steps: smallest tension over every accepted
        solver step [N]; success.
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
    l4: Float[Array, ""]
    min_tension_steps: Float[Array, ""]
    success: Array


class DeployDesignProblem(AbstractDesignProblem):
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
    tensions differ from ``T0``, and the soft-min runs over the whole grid and the smallest
    tension over every accepted solver step (the chain's minimum falls between grid
    points). A run whose stage 1 has not
    ended by ``stage1_horizon`` is a failure (``success = False``, objective ``inf``).

    Attributes:
        environment: :class:`tether_jax.tether.TetherEnvironment`.
        orbit: :class:`tether_jax.tether.OrbitParams`.
        min_tension: ``T_min`` [N]; softness: soft-min scale [N]; window: post-deployment
        window [s]; smoothing: switch window [s]; stage1_horizon: scenario 2's search
        horizon for ``t1`` [s]; scenario: ``"1"`` or ``"2"`` (static); n_deploy, n_post:
        output times during / after deployment (static); n_max: points of the chain
        (static; 2 = two-body model); rtol, atol (static); bending_weight: weight of
        :func:`bending_measure` in the objective (0: libration only); inflation_width:
        smoothing of the capsule's inflation [m] (static; ``None``: the sharp switch of
        :class:`tether_jax.tether.BeadChain`).
    """

    environment: tt.TetherEnvironment
    orbit: tt.OrbitParams
    min_tension: Float[Array, ""]
    softness: Float[Array, ""]
    window: Float[Array, ""]
    smoothing: Float[Array, ""]
    stage1_horizon: Float[Array, ""]
    bending_weight: Float[Array, ""]
    scenario: str = eqx.field(static=True)
    n_deploy: int = eqx.field(static=True)
    n_post: int = eqx.field(static=True)
    n_max: int = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    inflation_width: float | None = eqx.field(static=True)

    def __init__(self, *, environment=None, orbit=None, min_tension: float = 0.02,
                 softness: float | None = None, window: float = 5400.0, n_deploy: int = 200,
                 n_post: int = 100, n_max: int = 2, rtol: float = 1e-8, atol: float = 1e-7,
                 smoothing: float = 20.0, scenario: str = "1", stage1_horizon: float = 4000.0,
                 bending_weight: float = 0.0, inflation_width: float | None = None):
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
        if not (np.isfinite(bending_weight) and bending_weight >= 0):
            raise ValueError(f"`bending_weight` must be finite and >= 0, got {bending_weight}.")
        if inflation_width is not None and not (np.isfinite(inflation_width)
                                                and inflation_width > 0):
            raise ValueError(f"`inflation_width` must be None or finite and > 0 [m], "
                             f"got {inflation_width}.")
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
        self.bending_weight = jnp.asarray(float(bending_weight))
        self.inflation_width = None if inflation_width is None else float(inflation_width)

    @property
    def names(self) -> tuple[str, ...]:
        """Design variable names of the scenario."""
        return DEPLOY_NAMES if self.scenario == "1" else TENSION_NAMES

    @property
    def box(self) -> Box:
        """Bounds of the scenario's design: :func:`default_deploy_box` or
        :func:`default_tension_box`."""
        return default_deploy_box() if self.scenario == "1" else default_tension_box()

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
        if self.inflation_width is not None:
            model = SmoothInflationChain(model.system, model.environment, model.law,
                                         model.baumgarte_rate, self.inflation_width)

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
                         res.phase.t1, res.phase.l1, t4, law.law.l4, res.min_tension,
                         res.success & ended)

    def __call__(self, x: Float[Array, " vars"]) -> Evaluation:
        r = self.run(x)
        objective = libration_measure(r)
        if self.n_max > 2:  # the two-body model does not bend
            objective = objective + self.bending_weight * bending_measure(r)
        if self.n_max > 2:  # every segment, on the grid and at every accepted step
            t_low = soft_min(jnp.append(r.tension_min, r.min_tension_steps), self.softness)
        elif self.scenario == "1":
            t_low = soft_min(r.tension_min, self.softness)
        else:  # two-body stage 1: the one segment's tension is T0 itself
            after = jnp.where(r.stage1, jnp.inf, r.tension_min)
            t_low = soft_min(jnp.concatenate([x[:1], after]), self.softness)
        g = (self.min_tension - t_low) / self.min_tension
        objective = jnp.where(r.success, objective, jnp.inf)
        return Evaluation(objective, g[None], r.success)


def libration_measure(run: DeployRun) -> Float[Array, ""]:
    """Time-mean of ``phi^2`` [rad^2] over the post-deployment window (trapezoidal)."""
    return _post_mean(run, run.phi**2)


def bending_measure(run: DeployRun) -> Float[Array, ""]:
    """Time-mean of ``beta^2 = (4 d / l4)^2`` [rad^2] over the post-deployment window
    (trapezoidal): the bending angle of the chain (``d`` its deviation from the chord
    [m], ``l4`` the final length [m]; 0 on the two-body model)."""
    return _post_mean(run, (4.0 * run.d / run.l4) ** 2)


def _post_mean(run: DeployRun, v):
    t = run.t
    s = jnp.where(run.post, v, 0.0)
    both = run.post[1:] & run.post[:-1]
    area = jnp.sum(jnp.where(both, 0.5 * (s[1:] + s[:-1]) * jnp.diff(t), 0.0))
    span = jnp.sum(jnp.where(both, jnp.diff(t), 0.0))
    return area / span


def deployment_summary(run: DeployRun) -> dict[str, float]:
    """Concrete numbers of a run: RMS and peak post-deployment libration [rad], RMS bending
    angle ``4 d / l4`` after deployment [rad], peak chain deviation after deployment [m],
    minimum tension on the grid and over the steps [N], end of stage 1 ``t1`` [s] and
    ``l1`` [m], t4 [s]."""
    post = np.asarray(run.post)
    phi = np.asarray(run.phi)
    return {
        "phi_rms_post": float(np.sqrt(libration_measure(run))),
        "phi_max_post": float(np.max(np.abs(phi[post]))),
        "bending_rms_post": float(np.sqrt(bending_measure(run))),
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
    return deployment_summary(run_design(problem, jnp.asarray(x, float), n_max))


@eqx.filter_jit
def run_design(problem: DeployDesignProblem, x, n_max: int) -> DeployRun:
    """:meth:`DeployDesignProblem.run` of design ``x`` with ``n_max`` points (2: the
    two-body model), compiled once per problem structure and ``n_max``."""
    return problem.run(x, n_max)
