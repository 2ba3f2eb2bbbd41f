"""Gradient-based design of the scenario-1 deployment law (Sazonov 2006, Sec. 3).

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
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .. import environment as envm
from .. import tether as tt
from ._optim import Box, Evaluation, soft_min

DEPLOY_NAMES = ("v0", "cruise_ratio", "stage1_fraction", "brake_fraction")
"""Names of the deployment design variables, in order."""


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
    v1 = ratio * v0
    t1 = 2.0 * f1 * (l2 - l0) / (v0 + v1)
    w0 = (v1 - v0) / t1
    w1 = -(v1 * v1) / (2.0 * fb * (l4 - l2))
    return tt.KinematicLaw(l0=l0, v0=v0, w0=w0, v1=v1, w1=w1, l2=l2, l4=l4)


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
        h3, a3, b3 = _ramp_integrals(t - t3, eps)
        h4, a4, b4 = _ramp_integrals(t - t4, eps)
        l = k.l0 + k.v0 * t + k.w0 * (0.5 * t * t - b1) + k.w1 * (b3 - b4)
        ldot = k.v0 + k.w0 * (t - a1) + k.w1 * (a3 - a4)
        lddot = k.w0 * (1.0 - h1) + k.w1 * (h3 - h4)
        return l, ldot, lddot


def default_deploy_box() -> Box:
    """Bounds: v0 in [0.5, 3] m/s, v1/v0 in [0.2, 0.95], stage-1 fraction in [0.05, 0.98],
    brake fraction in [0.002, 0.95] (log-scaled).

    The brake-fraction floor keeps the braking stage (``2 fb (l4 - l2) / v1`` seconds) at
    39 s or longer even at the box's fastest cruise (``v1 = 2.85`` m/s), twice the 20 s
    smoothing window of :class:`SmoothKinematicLaw`; at the paper's ``v1 = 1`` m/s it is
    56 m of braking at ``w1 = -0.0089`` m/s^2."""
    return Box(DEPLOY_NAMES, [0.5, 0.2, 0.05, 0.002], [3.0, 0.95, 0.98, 0.95],
               (False, False, False, True))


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
        t4: end of deployment [s]; min_tension_steps: smallest tension over every
        accepted solver step [N]; success.
    """

    t: Float[Array, " times"]
    phi: Float[Array, " times"]
    d: Float[Array, " times"]
    tension_min: Float[Array, " times"]
    post: Array
    t4: Float[Array, ""]
    min_tension_steps: Float[Array, ""]
    success: Array


class DeployDesignProblem(eqx.Module):
    """Objective and tension constraint of a scenario-1 deployment design.

    Attributes:
        environment: :class:`tether_jax.tether.TetherEnvironment`.
        orbit: :class:`tether_jax.tether.OrbitParams`.
        min_tension: ``T_min`` [N]; softness: soft-min scale [N]; window: post-deployment
        window [s]; n_deploy, n_post: output times during / after deployment (static);
        n_max: points of the chain (static; 2 = two-body model); rtol, atol (static).
    """

    environment: tt.TetherEnvironment
    orbit: tt.OrbitParams
    min_tension: Float[Array, ""]
    softness: Float[Array, ""]
    window: Float[Array, ""]
    smoothing: Float[Array, ""]
    n_deploy: int = eqx.field(static=True)
    n_post: int = eqx.field(static=True)
    n_max: int = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)

    def __init__(self, *, environment=None, orbit=None, min_tension: float = 0.02,
                 softness: float | None = None, window: float = 5400.0, n_deploy: int = 200,
                 n_post: int = 100, n_max: int = 2, rtol: float = 1e-8, atol: float = 1e-7,
                 smoothing: float = 20.0):
        if not min_tension > 0:
            raise ValueError(f"`min_tension` must be > 0, got {min_tension}.")
        if not window > 0:
            raise ValueError(f"`window` must be > 0, got {window}.")
        for name, v, lo in (("n_deploy", n_deploy, 2), ("n_post", n_post, 2), ("n_max", n_max, 2)):
            if not isinstance(v, int) or v < lo:
                raise ValueError(f"`{name}` must be an int >= {lo}, got {v!r}.")
        self.orbit = tt.OrbitParams() if orbit is None else orbit
        self.environment = design_environment(self.orbit) if environment is None else environment
        self.min_tension = jnp.asarray(float(min_tension))
        self.softness = jnp.asarray(0.02 * min_tension if softness is None else float(softness))
        self.window = jnp.asarray(float(window))
        self.smoothing = jnp.asarray(float(smoothing))
        self.n_deploy, self.n_post, self.n_max = n_deploy, n_post, n_max
        self.rtol, self.atol = rtol, atol

    def run(self, x: Float[Array, " 4"], n_max: int | None = None) -> DeployRun:
        """Deploy with the law of design ``x`` on an ``n_max``-point chain."""
        n_max = self.n_max if n_max is None else n_max
        law = SmoothKinematicLaw(law_from_design(x), self.smoothing)
        model, y0 = tt.paper_deployment("1", n_max=n_max, orbit=self.orbit,
                                        environment=self.environment, law=law)
        t4 = law.switch_times()[3] + 0.5 * self.smoothing
        during = jnp.linspace(0.0, 1.0, self.n_deploy) * t4
        after = t4 + jnp.linspace(0.0, 1.0, self.n_post + 1)[1:] * self.window
        ts = jnp.concatenate([during, after])
        res = tt.deploy(model, y0, ts, rtol=self.rtol, atol=self.atol, throw=False)
        diag = tt.chain_diagnostics(model, res)
        post = jnp.arange(ts.shape[0]) >= self.n_deploy - 1
        return DeployRun(ts, diag.phi, diag.d, diag.tension_min, post, t4, res.min_tension,
                         res.success)

    def __call__(self, x: Float[Array, " 4"]) -> Evaluation:
        r = self.run(x)
        objective = libration_measure(r)
        g = (self.min_tension - soft_min(r.tension_min, self.softness)) / self.min_tension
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
    t4 [s]."""
    post = np.asarray(run.post)
    phi = np.asarray(run.phi)
    return {
        "phi_rms_post": float(np.sqrt(libration_measure(run))),
        "phi_max_post": float(np.max(np.abs(phi[post]))),
        "d_max_post": float(np.max(np.asarray(run.d)[post])),
        "tension_min_grid": float(np.min(np.asarray(run.tension_min))),
        "tension_min_steps": float(run.min_tension_steps),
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
    steps: int = 60,
    min_tension: float = 0.02,
    window: float = 5400.0,
    learning_rate: float = 0.05,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    verify_n_max: int = 10,
    check: bool = True,
    x0=None,
    grid_vmap: bool = False,
    rel_step: float = 1e-3,
    callback=None,
) -> dict:
    """Optimise the scenario-1 law on the two-body model and record everything.

    See :func:`tether_jax.design.design_report`; the start is the paper's law unless
    ``x0`` is given. Extras: ``laws`` (v0, w0, v1, w1 and the stage times of the baseline
    and the optimum), ``two_body`` (:func:`deployment_summary` of both) and, when
    ``verify_n_max >= 3``, ``n_mass`` (the same on the ``verify_n_max``-point chain with
    bead insertion) and ``with_drag`` (two-body, the atmosphere on). ``grid_vmap``: as
    :func:`tether_jax.design.grid_search` (default: sequential, no extra compilation).
    ``rel_step``: finite-difference step of the gradient check (relative). With adaptive
    steps the objective is smooth only to about ``1e-5`` relative at rtol 1e-8 (step-size
    jitter), so smaller steps measure that noise, not the gradient (docs/design.md).

    Returns:
        a JSON-able dict (NumPy arrays) with the problem settings under ``"problem"``.
    """
    from ._optim import design_report

    box = default_deploy_box()
    base = paper_deploy_design()
    x0 = base if x0 is None else np.asarray(x0, float)
    problem = DeployDesignProblem(min_tension=min_tension, window=window)
    rep = design_report(problem, box, x0, base, steps=steps, learning_rate=learning_rate,
                        grid_points=grid_points, grid_half_width=grid_half_width, check=check,
                        grid_vmap=grid_vmap, rel_step=rel_step, callback=callback)
    rep["laws"], rep["two_body"], rep["n_mass"], rep["with_drag"] = {}, {}, {}, {}
    drag_problem = DeployDesignProblem(min_tension=min_tension, window=window,
                                       environment=design_environment(drag=True))
    for name in ("baseline", "optimum"):
        x = jnp.asarray(rep[name]["x"])
        law = law_from_design(x)
        rep["laws"][name] = {k: float(getattr(law, k)) for k in ("v0", "w0", "v1", "w1", "l0",
                                                                 "l2", "l4")}
        rep["laws"][name]["stage_times_s"] = np.asarray(law.stage_times(law.initial_phase()))
        rep["two_body"][name] = deployment_summary(_run_n(problem, x, 2))
        rep["with_drag"][name] = deployment_summary(_run_n(drag_problem, x, 2))
        if verify_n_max >= 3:
            rep["n_mass"][name] = verify_deployment(problem, x, verify_n_max)
    rep["problem"] = {"objective": "time-mean of phi^2 over [t4, t4 + window] [rad^2]",
                      "window_s": window, "min_tension_N": min_tension,
                      "two_body_n_max": 2, "verify_n_max": verify_n_max,
                      "environment": "J2 gravity, no drag (with_drag: exponential "
                                     "atmosphere 7.248e-11 kg/m^3 at 250 km, H = 45.546 km)",
                      "smoothing_s": float(problem.smoothing), "rtol": problem.rtol}
    return rep
