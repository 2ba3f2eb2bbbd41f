"""Gradient-based design of the slosh tow: tether length, thrust level and thrust ramp.

Design ``x = (l1, F, ramp_time, start_fraction)``: tether length ``l1`` [m], final thrust
``F`` [N], and a smooth thrust ramp

    F(t) = F * (rho + (1 - rho) * S(t / tau)),   S(u) = 6u^5 - 15u^4 + 10u^3 on [0, 1],

that starts at ``rho F`` (``rho = start_fraction``) and reaches ``F`` at ``t = tau``
(``ramp_time``) with zero slope and curvature at both ends (C2). The tow model
(:mod:`tether_jax.tow`) holds ``F`` constant; :class:`RampedTow` wraps it, rebuilding the
model with ``F(t)`` inside the vector field (the tension is computed the same way).

Objective (:class:`TowDesignProblem`): the time-mean of ``theta^2 + alpha^2 + phi^2``
[rad^2] over ``[0, horizon]`` (trapezoidal rule on the save grid) from the paper's
initial attitude ``(0.1, 0.3, 0)`` rad at rest -- the debris oscillation that a tow must
live with. Constraint: the tether tension ``>= T_min > 0`` at every save time, imposed
through the conservative :func:`~tether_jax.design.soft_min` of the tension
(``g = (T_min - softmin T) / T_min <= 0``). Bounds by the sigmoid reparametrisation of
:class:`~tether_jax.design.Box`. The robust version averages the objective over a batch
of fuel masses ``m3`` (``vmap`` inside the loss) and requires the tension on every member.
``model="spatial"``: the same design on the spatial tow with an elastic tether
(:func:`tether_jax.tow.simulate_spatial`; the tension is the Kelvin-Voigt tension at the
tug, located slack gives 0).
"""

import dataclasses
from collections.abc import Sequence

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..._xla import options_jit
from ...solve import ReplayAdjoint, integrate
from ...tow import ThrustRamp, TowParams, make_model
from ...tow.spatial import SpatialTow, TetherLine, simulate_spatial
from .._box import Box, soft_min
from .._problem import AbstractDesignProblem, Evaluation, evaluate_design
from .._report import design_report

TOW_NAMES = ("l1", "F", "ramp_time", "start_fraction")
"""Names of the tow design variables, in order."""

PAPER_CASE = {"l1": 30.0, "F": 2.0}
"""The paper's simulated case 1 (Table 1 debris): l1 = 30 m, F = 2 N, thrust on at t = 0."""

TOW_DESIGN_MODELS = ("paper", "exact", "spatial")
"""Models of the tow design objective (:class:`TowDesignProblem`)."""

INITIAL_ANGLES = (0.1, 0.3, 0.0)
"""The paper's initial attitude ``(theta, alpha, phi)`` [rad], at rest."""


class RampedTow(eqx.Module):
    """A tow model whose thrust follows a :class:`ThrustRamp` (wraps :func:`make_model`).

    Attributes:
        params: :class:`tether_jax.tow.TowParams` (its ``F`` is replaced by ``ramp(t)``).
        ramp: the thrust profile.
        model: ``"paper"`` or ``"exact"`` (static).
    """

    params: TowParams
    ramp: ThrustRamp
    model: str = eqx.field(static=True, default="paper")

    def at(self, t):
        """The constant-thrust model with the thrust of time ``t`` [s]."""
        return make_model(eqx.tree_at(lambda p: p.F, self.params, self.ramp(t)), self.model)

    def vector_field(self, t, y, args=None):
        """``d(q, q')/dt`` with the thrust ``F(t)``."""
        return self.at(t).vector_field(t, y, args)

    def tension(self, t, q, qd):
        """Tether tension [N] at time ``t`` (thrust ``F(t)``)."""
        return self.at(t).tension(q, qd)


class TowRun(eqx.Module):
    """A ramped-thrust tow trajectory.

    Attributes:
        ts: [s] ``(times,)``; q, qd: angles [rad] and rates [rad/s] ``(times, 3)``;
        thrust: ``F(t)`` [N]; tension: [N] ``(times,)``; success: solver reached the end.
    """

    ts: Float[Array, " times"]
    q: Float[Array, "times 3"]
    qd: Float[Array, "times 3"]
    thrust: Float[Array, " times"]
    tension: Float[Array, " times"]
    success: Array


def simulate_ramped(
    params: TowParams,
    ramp: ThrustRamp,
    angles0: Sequence[float] | Float[Array, " 3"] = INITIAL_ANGLES,
    *,
    horizon: float = 3000.0,
    n_out: int = 301,
    model: str = "paper",
    rtol: float = 1e-9,
    atol: float = 1e-10,
    max_steps: int = 16_384,
    throw: bool = False,
) -> TowRun:
    """Simulate the tow from rest at ``angles0`` with the thrust ``ramp(t)``.

    Args:
        params: tow parameters (``params.F`` is ignored).
        ramp: :class:`ThrustRamp`.
        angles0: initial ``(theta, alpha, phi)`` [rad], zero rates.
        horizon: end time [s]; ``n_out`` equally spaced save times from 0.
        model: ``"paper"`` or ``"exact"``.
        rtol, atol, max_steps, throw: as :func:`tether_jax.integrate` (dopri8).

    Returns:
        :class:`TowRun`.

    Example:
        >>> run = simulate_ramped(TowParams(l1=30.0), ThrustRamp(2.0, 200.0, 0.2),
        ...                       horizon=100.0, n_out=3)
        >>> run.q.shape, bool(run.success)
        ((3, 3), True)
    """
    if model not in ("paper", "exact"):
        raise ValueError(f"`model` must be 'paper' or 'exact' for a ramped tow, got {model!r}.")
    tow = RampedTow(params, ramp, model)
    ts = jnp.linspace(0.0, horizon, n_out)
    q0 = jnp.asarray(angles0, float)
    sol = integrate(tow.vector_field, (q0, jnp.zeros(3)), ts, rtol=rtol, atol=atol,
                    max_steps=max_steps, throw=throw)
    q, qd = sol.ys
    tension = jax.vmap(tow.tension)(sol.ts, q, qd)
    return TowRun(sol.ts, q, qd, jax.vmap(ramp)(sol.ts), tension, sol.success)


def oscillation_measure(ts: Float[Array, " times"], q: Float[Array, "times 3"]) -> Float[Array, ""]:
    """Time-mean of ``theta^2 + alpha^2 + phi^2`` [rad^2] (trapezoidal rule)."""
    s = jnp.sum(q * q, axis=-1)
    dt = jnp.diff(ts)
    return jnp.sum(0.5 * (s[1:] + s[:-1]) * dt) / (ts[-1] - ts[0])


def default_tow_box() -> Box:
    """Bounds of the tow design: l1 in [10, 200] m, F in [0.2, 3] N (log), ramp time in
    [10, 2000] s (log), start fraction in [0.01, 1]."""
    return Box(TOW_NAMES, [10.0, 0.2, 10.0, 0.01], [200.0, 3.0, 2000.0, 1.0],
               (False, True, True, False))


def _members(run, fuel_masses):
    """``run(m3)`` for every fuel mass, stacked: ``vmap`` over a Monte-Carlo batch, a plain
    call for one member. A vmapped solve of one member still pays for the batched loop
    (every branch of every step selected instead of taken), so the nominal design runs
    unvmapped (docs/performance.md, section "Tow design")."""
    if fuel_masses.shape[0] == 1:
        return jax.tree.map(lambda a: a[None], run(fuel_masses[0]))
    return jax.vmap(run)(fuel_masses)


class TowDesignProblem(AbstractDesignProblem):
    """Objective and tension constraint of a tow design (a callable ``x -> Evaluation``),
    design ``x = (l1, F, ramp_time, start_fraction)`` in :attr:`box`.

    Attributes:
        params: tow parameters (Table 1 by default); ``l1`` and ``F`` come from ``x``.
        fuel_masses: ``m3`` values [kg] ``(members,)``: one (nominal) or a Monte-Carlo
            batch (robust design, objective averaged over it, constraint on all members).
        angles0: initial attitude [rad].
        min_tension: ``T_min`` [N] (> 0).
        softness: soft-min scale [N].
        horizon: [s]. n_out: save times (static). model: ``"paper"``, ``"exact"`` or
            ``"spatial"`` (static): the planar models, or the spatial tow
            (:func:`tether_jax.tow.simulate_spatial`) with the elastic tether ``line``, in
            the orbital plane, the tension at the tug of the Kelvin-Voigt law (0 while
            slack), paper gravity. rtol, atol, solver: as :func:`tether_jax.integrate`
            (static; the spatial model always uses its own Dopri8 with located switches).
        line: :class:`~tether_jax.tow.TetherLine` of the spatial model (``None`` for the
            planar ones; default ``TetherLine(EA=1e5)``, no damping).
        adjoint: how the solve is differentiated (static): ``"reverse"`` (default;
            ``jax.grad``/``jacrev``, diffrax's recursive checkpointing), ``"forward"``
            (``jax.jvp``/``jacfwd`` only, diffrax's ``ForwardMode``) or, planar models
            only, ``"replay"`` (``jax.grad``/``jacrev`` only,
            :class:`tether_jax.solve.ReplayAdjoint`: the accepted Dopri8 steps replayed
            backwards; ``solver`` ``"dopri8"``). The optimiser's Jacobian
            (:func:`~tether_jax.design.evaluate_with_jacobian`) uses the forward twin
            (:meth:`forward_mode`) whatever this is: with 4 design variables forward mode
            is the cheaper, for the planar and the spatial model (docs/performance.md,
            sections "Tow design" and "Burn design and spatial tow design").
    """

    params: TowParams
    fuel_masses: Float[Array, " members"]
    angles0: Float[Array, " 3"]
    min_tension: Float[Array, ""]
    softness: Float[Array, ""]
    horizon: Float[Array, ""]
    n_out: int = eqx.field(static=True)
    model: str = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    solver: str = eqx.field(static=True)
    line: TetherLine | None = None
    adjoint: str = eqx.field(static=True, default="reverse")

    def __init__(self, params: TowParams | None = None, *, fuel_masses=None,
                 angles0=INITIAL_ANGLES, min_tension: float = 0.5, softness: float | None = None,
                 horizon: float = 3000.0, n_out: int = 301, model: str = "paper",
                 rtol: float = 1e-9, atol: float = 1e-10, solver: str = "dopri8",
                 line: TetherLine | None = None, adjoint: str = "reverse"):
        self.params = TowParams() if params is None else params
        fm = self.params.m3 if fuel_masses is None else fuel_masses
        self.fuel_masses = jnp.atleast_1d(jnp.asarray(fm, float))
        if self.fuel_masses.ndim != 1:
            raise ValueError(f"`fuel_masses` must be 1-D, got shape {self.fuel_masses.shape}.")
        if not np.all(np.asarray(self.fuel_masses) > 0):
            raise ValueError("`fuel_masses` must be > 0 (a massless pendulum has a singular "
                             "mass matrix).")
        if not min_tension > 0:
            raise ValueError(f"`min_tension` must be > 0, got {min_tension}.")
        if not horizon > 0 or not isinstance(n_out, int) or n_out < 3:
            raise ValueError(f"need `horizon` > 0 and int `n_out` >= 3, got {horizon}, {n_out!r}.")
        self.angles0 = jnp.asarray(angles0, float)
        self.min_tension = jnp.asarray(float(min_tension))
        self.softness = jnp.asarray(0.02 * min_tension if softness is None else float(softness))
        self.horizon = jnp.asarray(float(horizon))
        if model not in TOW_DESIGN_MODELS:
            raise ValueError(f"`model` must be one of {list(TOW_DESIGN_MODELS)}, got {model!r}.")
        if line is not None and model != "spatial":
            raise ValueError("`line` (the elastic tether) applies to model='spatial' only.")
        self.n_out, self.model, self.rtol, self.atol = n_out, model, rtol, atol
        self.solver = solver
        if adjoint not in ("reverse", "forward", "replay"):
            raise ValueError("`adjoint` must be 'reverse', 'forward' or 'replay', got "
                             f"{adjoint!r}.")
        if adjoint == "replay" and model == "spatial":
            raise ValueError("`adjoint='replay'` applies to the planar models; the spatial "
                             "solve (located switches) takes 'reverse' or 'forward'.")
        self.adjoint = adjoint
        if model == "spatial" and line is None:
            line = TetherLine(EA=1e5, tether_damping=0.0)
        self.line = line

    def run(self, x: Float[Array, " 4"], m3=None) -> TowRun:
        """The trajectory of design ``x`` with fuel mass ``m3`` (default the first)."""
        m3 = self.fuel_masses[0] if m3 is None else m3
        p = eqx.tree_at(lambda p: (p.l1, p.m3), self.params, (x[0], jnp.asarray(m3, float)))
        ramp = ThrustRamp(x[1], x[2], x[3])
        if self.model == "spatial":
            return self._run_spatial(p, ramp)
        ts = jnp.linspace(0.0, 1.0, self.n_out) * self.horizon
        tow = RampedTow(p, ramp, self.model)
        adjoint = {"reverse": None, "forward": dfx.ForwardMode(),
                   "replay": ReplayAdjoint()}[self.adjoint]
        sol = integrate(tow.vector_field, (self.angles0, jnp.zeros(3)), ts, rtol=self.rtol,
                        atol=self.atol, solver=self.solver, max_steps=16_384, throw=False,
                        adjoint=adjoint)
        q, qd = sol.ys
        tension = jax.vmap(tow.tension)(sol.ts, q, qd)
        return TowRun(sol.ts, q, qd, jax.vmap(ramp)(sol.ts), tension, sol.success)

    def _run_spatial(self, p: TowParams, ramp: ThrustRamp) -> TowRun:
        """The spatial tow, elastic tether, from ``angles0`` in the plane at rest
        (pre-stretched by the rigid tension of ``F(0)``), thrust ``ramp(t)``."""
        a0 = jnp.concatenate([self.angles0, jnp.zeros(2)])
        res = simulate_spatial(p, a0, line=self.line, tether="elastic", thrust_profile=ramp,
                               t_end=self.horizon, n_out=self.n_out, rtol=self.rtol,
                               atol=self.atol, adjoint=self.adjoint)
        tow = SpatialTow(p, self.line, "elastic", thrust_profile=ramp)
        qd = jax.vmap(lambda x, xd: jax.jvp(lambda y: tow.angles(y)[:3], (x,), (xd,))[1])(
            res.x, res.xd)
        return TowRun(res.ts, res.angles[:, :3], qd, jax.vmap(ramp)(res.ts), res.tension,
                      res.success)

    @property
    def box(self) -> Box:
        """:func:`default_tow_box`."""
        return default_tow_box()

    @property
    def compiler_options(self) -> dict | None:
        """XLA options for the programs that run this problem (:mod:`tether_jax._xla`):
        the spatial tow's for ``model="spatial"``."""
        return SpatialTow.compiler_options if self.model == "spatial" else None

    def forward_mode(self) -> "TowDesignProblem":
        """This problem with ``adjoint="forward"`` (rebuilt by its constructor): what
        :func:`~tether_jax.design.evaluate_with_jacobian` differentiates with
        ``jax.jacfwd``."""
        return dataclasses.replace(self, adjoint="forward")

    def __call__(self, x: Float[Array, " 4"]) -> Evaluation:
        runs = _members(lambda m3: self.run(x, m3), self.fuel_masses)
        objective = jnp.mean(jax.vmap(oscillation_measure)(runs.ts, runs.q))
        tmin = soft_min(runs.tension, self.softness)
        g = (self.min_tension - tmin) / self.min_tension
        ok = jnp.all(runs.success)
        objective = jnp.where(ok, objective, jnp.inf)
        return Evaluation(objective, g[None], ok)


def paper_tow_design() -> np.ndarray:
    """The paper's case 1 as a design: l1 = 30 m, F = 2 N, no ramp (start fraction 1)."""
    return np.array([PAPER_CASE["l1"], PAPER_CASE["F"], 10.0, 1.0])


def tow_start_design() -> np.ndarray:
    """Default start of the optimisation: the paper's l1, F with a mild ramp inside the box."""
    return np.array([PAPER_CASE["l1"], PAPER_CASE["F"], 100.0, 0.6])


def fuel_sample(num: int, *, key, low: float = 10.0, high: float = 1000.0) -> Float[Array, " num"]:
    """``num`` fuel masses ``m3`` [kg] drawn uniformly in ``[low, high]`` (the unknown fuel
    of the issue, ``[0, 1000]`` kg, with the massless limit excluded), via
    :func:`tether_jax.studies.draw`."""
    from ...studies import Uniform, draw

    return draw({"m3": Uniform(low, high)}, num, key=key)["m3"]


def tow_report(
    *,
    steps: int = 100,
    fuel_members: int = 0,
    seed: int = 0,
    min_tension: float = 0.5,
    horizon: float = 3000.0,
    n_out: int = 301,
    learning_rate: float = 0.1,
    grid_points: int = 3,
    grid_half_width: float = 0.05,
    validation_members: int = 16,
    check: bool = True,
    x0=None,
    compare: dict | None = None,
    grid_vmap: bool = True,
    keep_runs: bool = False,
    callback=None,
    model: str = "paper",
) -> dict:
    """Optimise the tow design and record everything (see :func:`design_report`).

    Nominal design (Table 1 fuel, ``m3 = 500`` kg) when ``fuel_members == 0``; the robust
    design (objective averaged over ``fuel_members`` fuel masses drawn with ``seed``,
    tension required on every member) otherwise. Extras: ``fine_check`` (the optimum and
    the baseline re-simulated with 10x denser saves: true minimum tension) and, for the
    robust design, ``validation``: the nominal-problem objective and the mean and worst
    objective / minimum tension over ``validation_members`` fresh fuel masses, for the
    baseline, the start, the optimum and the designs in ``compare`` (``{name: x}``),
    see :func:`fuel_statistics`. ``grid_vmap``: as :func:`tether_jax.design.grid_search`
    (default: one vmapped program; ``False``: one by one, no extra compilation).
    ``keep_runs``: also return ``"runs"``, ``{"baseline": TowRun, "optimum": TowRun}`` of
    the first fuel member on the fine grid (not JSON-able; pop it before writing).
    ``model``: ``"paper"`` (default), ``"exact"`` or ``"spatial"`` (elastic tether,
    ``TetherLine(EA=1e5)``), see :class:`TowDesignProblem`.

    Returns:
        a dict (NumPy arrays, JSON-able except ``"runs"``) with the problem settings under
        ``"problem"``.
    """
    import jax.random as jr

    x0 = tow_start_design() if x0 is None else np.asarray(x0, float)
    key = jr.key(seed)
    fuel = None if fuel_members == 0 else fuel_sample(fuel_members, key=key)
    problem = TowDesignProblem(fuel_masses=fuel, min_tension=min_tension, horizon=horizon,
                               n_out=n_out, model=model)
    rep = design_report(problem, problem.box, x0, paper_tow_design(), steps=steps,
                        learning_rate=learning_rate, grid_points=grid_points,
                        grid_half_width=grid_half_width, check=check, grid_vmap=grid_vmap,
                        callback=callback)
    fine = TowDesignProblem(fuel_masses=problem.fuel_masses, min_tension=min_tension,
                            horizon=horizon, n_out=10 * (n_out - 1) + 1, model=model)
    rep["fine_check"], runs = {}, {}
    for name in ("baseline", "optimum"):
        r = _batch_runs(fine, jnp.asarray(rep[name]["x"]))
        obj = jnp.mean(jax.vmap(oscillation_measure)(r.ts, r.q))
        rep["fine_check"][name] = {"min_tension": float(jnp.min(r.tension)),
                                   "objective": float(obj)}
        runs[name] = jax.tree.map(lambda a: a[0], r)
    if keep_runs:
        rep["runs"] = runs
    rep["problem"] = {"objective": "time-mean of theta^2 + alpha^2 + phi^2 [rad^2]",
                      "horizon_s": horizon, "n_out": n_out, "min_tension_N": min_tension,
                      "angles0_rad": list(INITIAL_ANGLES), "model": problem.model,
                      "fuel_masses_kg": np.asarray(problem.fuel_masses),
                      "robust": fuel_members > 0, "seed": seed}
    if fuel_members > 0:
        val = fuel_sample(validation_members, key=jr.fold_in(key, 1))
        rep["validation"] = {"fuel_masses_kg": np.asarray(val)}
        designs = {n: rep[n]["x"] for n in ("baseline", "start", "optimum")} | dict(compare or {})
        for name, x in designs.items():
            rep["validation"][name] = fuel_statistics(x, val, min_tension=min_tension,
                                                      horizon=horizon, n_out=n_out, model=model)
    return rep


def fuel_statistics(x, fuel_masses, *, min_tension: float = 0.5, horizon: float = 3000.0,
                    n_out: int = 301, model: str = "paper") -> dict[str, float]:
    """Design ``x`` over a set of fuel masses: mean and worst objective, worst minimum
    tension [N] on the save grid, the fraction of members with tension below
    ``min_tension``, and the nominal (``m3 = 500`` kg) objective."""
    prob = TowDesignProblem(fuel_masses=fuel_masses, min_tension=min_tension, horizon=horizon,
                            n_out=n_out, model=model)
    r = _batch_runs(prob, jnp.asarray(x, float))
    obj = np.asarray(jax.vmap(oscillation_measure)(r.ts, r.q))
    tmin = np.asarray(jnp.min(r.tension, axis=1))
    nominal = TowDesignProblem(min_tension=min_tension, horizon=horizon, n_out=n_out,
                               model=model)
    return {"mean_objective": float(np.mean(obj)), "worst_objective": float(np.max(obj)),
            "worst_min_tension": float(np.min(tmin)),
            "fraction_below_min_tension": float(np.mean(tmin < min_tension)),
            "nominal_objective": float(evaluate_design(nominal, jnp.asarray(x, float)).objective)}


@options_jit
def _batch_runs(problem: TowDesignProblem, x) -> TowRun:
    return jax.vmap(problem.run, in_axes=(None, 0))(x, problem.fuel_masses)

