"""The gradient design of the burn: a free few-knot thrust profile.

:class:`BurnDesignProblem` optimises a free profile of ``knots`` thrust values at free
knot times (:func:`free_profile`; ``F_k = F_max s_k``, ``s_k`` in ``[F_thr / F_max, 1]``:
every knot thrusting, so the optimiser cannot escape the tension constraint below the
threshold; segment durations ``tau u_k / sum u``, ``u_k`` in ``[0.2, 5]``, :func:`free_box`;
the last knot at ``F = 0``) whose duration ``tau`` is fixed by the impulse, so the velocity
change holds exactly; nominal or robust (objective averaged over a Monte-Carlo of fuel mass
``m3`` and fill -- the fuel pendulum's length ``l3`` -- with ``vmap`` inside the loss,
constraints on every member).
"""

import dataclasses
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ...tow import ThrustProfile
from ...tow.spatial import ADJOINTS, SpatialTow
from .._box import Box, soft_min
from .._problem import AbstractDesignProblem, Evaluation
from ._scenario import BurnScenario, pad_profile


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


class BurnDesignProblem(AbstractDesignProblem):
    """Objective and constraints of the free burn profile (``x -> Evaluation``), design
    ``x = (s_0 .. s_{k-1}, u_1 .. u_k)`` in :attr:`box`.

    Constraints (``<= 0``): ``(T_min - softmin T_thrusting) / T_min`` (``T_thrusting``:
    each member's located signed minimum tension while ``F >= F_thr``, the run's
    ``min_tension_thrusting``: a dip between saves or a slack interval while thrusting
    cannot escape it; continuous in the knots, whose thrusts are all above ``F_thr``, so
    that only the final ramp's crossing moves), ``(D_min - softmin
    D_coast) / D_min`` (the coast: burn end to window end), ``(t_burn - max_burn_time) /
    max_burn_time``; the soft minima span every fuel member. ``m3``, ``l3``: the members
    (one = nominal). ``max_burn_time`` [s]: the latest end of the burn (default and at
    most the scenario's, whose run horizon covers its window). ``adjoint``: how the runs
    are differentiated (static; :func:`~tether_jax.tow.simulate_spatial`'s ``"reverse"``
    or ``"forward"``); the optimiser's Jacobian
    (:func:`~tether_jax.design.evaluate_with_jacobian`) uses the forward twin
    (:meth:`forward_mode`) whatever this is: with 3 knots (6 variables) it is the cheaper
    to run and to compile (docs/performance.md, section "Burn design and spatial tow
    design").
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

    @property
    def box(self) -> Box:
        """:func:`free_box` of the knots, ``s_k`` floored at ``F_thr / F_max``
        (:attr:`BurnScenario.thrust_threshold`)."""
        return free_box(self.knots, float(self.scenario.thrust_threshold / self.scenario.F_max))

    def profile(self, x) -> ThrustProfile:
        """The thrust profile of design ``x`` (:func:`free_profile`)."""
        return free_profile(self.scenario, x, self.knots)

    def forward_mode(self) -> "BurnDesignProblem":
        """This problem with ``adjoint="forward"`` (rebuilt by its constructor): what
        :func:`~tether_jax.design.evaluate_with_jacobian` differentiates with
        ``jax.jacfwd``."""
        return dataclasses.replace(self, adjoint="forward")

    def __call__(self, x) -> Evaluation:
        sc = self.scenario
        prof = self.profile(x)
        padded = pad_profile(prof)
        out = jax.vmap(lambda a, b: sc.metrics(padded, sc.run(prof, a, b, self.adjoint)))(
            self.m3, self.l3)
        T = soft_min(out["signed_min_tension"], 0.02 * sc.min_tension)
        D = soft_min(out["soft_min_coast_distance"], 0.01 * sc.min_distance)
        g = jnp.stack([(sc.min_tension - T) / sc.min_tension,
                       (sc.min_distance - D) / sc.min_distance,
                       (prof.t[-1] - self.max_burn_time) / self.max_burn_time])
        ok = jnp.all(out["success"])
        J = jnp.where(ok, jnp.mean(out["objective"]), jnp.inf)
        return Evaluation(J, g, ok)
