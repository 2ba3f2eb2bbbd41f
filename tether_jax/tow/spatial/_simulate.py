"""The spatial tow's entry point: :func:`simulate_spatial` and its result."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from ..._config import require_x64
from ..._misc import concrete_float
from ..._xla import CLASSIC_EMITTERS, options_jit
from .._params import TowParams
from .._thrust import ThrustProfile
from ._model import ADJOINTS, SpatialTow, TetherLine
from ._segments import solve_segments, thrusting


class SpatialTowResult(eqx.Module):
    """A spatial-tow trajectory with its slack / snap record.

    Attributes:
        ts: save times [s] ``(times,)``.
        x, xd: coordinates and rates ``(times, n)`` (see :class:`SpatialTow`).
        angles: ``(theta, alpha, phi, beta, chi)`` [rad] ``(times, 5)``.
        tension: tension at the tug [N] ``(times,)`` (rigid: may be <= 0 = slack).
        tug_debris_distance: [m] ``(times,)``.
        jacobi: Jacobi integral [J] ``(times,)``.
        constraint_drift: ``max |g(x)|`` over the save times ([1] for ``|q| - 1``, [m] else).
        max_tension, max_tension_time: the largest tension [N] and when [s], located on
            the solution between solver steps (the parabola through the largest step-end
            value and its neighbours) and over the save times.
        min_tension_thrusting, min_tension_thrusting_time: the smallest *signed* tension at
            the tug [N] (:meth:`SpatialTow.signed_tension`: the tension where the tug's
            segment is taut, the switching function ``<= 0`` where it is slack; rigid: the
            constraint force) while the tug thrusts (``F(t) >= thrust_floor``), and when
            [s]: located like ``max_tension``, with solver steps ending where ``F``
            crosses the floor, so that a dip between saves or a slack interval while
            thrusting cannot be missed (``< 0``: slack while thrusting, a tension of 0;
            NaN where the tug never thrusts).
        min_distance, min_distance_time: the smallest tug-debris distance [m] and when [s],
            located between solver steps (cubic Hermite on the distance and its rate).
        slack: the tension reached 0 (rigid: ``T <= 0``; elastic: a slack interval).
        slack_time: first time [s] the tension reaches 0 (NaN if never).
        collision: ``min_distance < collision_radius``.
        segment_start, segment_end, segment_taut, segment_max_tension: the integration
            segments between located switches (padded with NaN / False): start and end
            [s], whether the tug's segment is taut, the peak tension in it [N].
        num_segments: segments used; success: reached ``t_end`` (within the segment
            budget); num_steps: solver steps in all.
    """

    ts: Float[Array, " times"]
    x: Float[Array, "times n"]
    xd: Float[Array, "times n"]
    angles: Float[Array, "times 5"]
    tension: Float[Array, " times"]
    tug_debris_distance: Float[Array, " times"]
    jacobi: Float[Array, " times"]
    constraint_drift: Float[Array, ""]
    max_tension: Float[Array, ""]
    max_tension_time: Float[Array, ""]
    min_tension_thrusting: Float[Array, ""]
    min_tension_thrusting_time: Float[Array, ""]
    min_distance: Float[Array, ""]
    min_distance_time: Float[Array, ""]
    slack: Bool[Array, ""]
    slack_time: Float[Array, ""]
    collision: Bool[Array, ""]
    segment_start: Float[Array, " segs"]
    segment_end: Float[Array, " segs"]
    segment_taut: Bool[Array, " segs"]
    segment_max_tension: Float[Array, " segs"]
    num_segments: Int[Array, ""]
    success: Bool[Array, ""]
    num_steps: Int[Array, ""]


def simulate_spatial(
    params: TowParams,
    angles0=(0.0, 0.0, 0.0, 0.0, 0.0),
    rates0=(0.0, 0.0, 0.0, 0.0),
    *,
    line: TetherLine | None = None,
    tether: str = "rigid",
    gravity: str = "paper",
    thrust_along_tether: bool = False,
    stretch0=None,
    thrust_profile: ThrustProfile | None = None,
    thrust_floor: float = 0.0,
    t_end: float = 3000.0,
    n_out: int = 301,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_steps: int = 100_000,
    max_segments: int = 64,
    throw: bool = False,
    adjoint: str = "reverse",
) -> SpatialTowResult:
    """Simulate the spatial tow from initial angles.

    Args:
        params: :class:`TowParams`.
        angles0: ``(theta, alpha, phi, beta, chi)`` [rad] at ``t = 0``: the debris axis
            in the orbital plane at ``theta + alpha`` from ``+x0``; the tether leaving the
            attachment point at ``alpha`` in the plane and ``beta`` out of it (toward
            ``+z0``); the fuel at ``phi`` in the debris' plane and ``chi`` out of it.
        rates0: ``(theta', alpha', phi', beta')`` [rad/s]: ``theta'`` turns the debris
            about ``z0`` at fixed ``alpha, beta, phi``; everything else at rest in the
            orbital frame.
        line: :class:`TetherLine` (default values when ``None``).
        tether: ``"rigid"``, ``"elastic"`` or ``"beads"``.
        gravity: ``"paper"`` or ``"exact"``.
        thrust_along_tether: thrust along the tether instead of ``+x0``.
        stretch0: initial total stretch [m] of an elastic or bead tether (default: the
            rigid tether's tension in the same state, ``T0 l1 / EA``; NaN means the same);
            ignored for rigid.
        thrust_profile: :class:`~tether_jax.tow.ThrustProfile` ``F(t)``
            replacing the constant ``params.F`` (traced: new knot values do not recompile).
        thrust_floor: the thrust [N] at and above which the tug counts as thrusting for
            ``min_tension_thrusting`` (traced; default 0: the whole run). Located to the
            step for a smooth ``F(t)`` (a callable without ``kinks``/``crossings``).
        t_end, n_out: ``n_out`` equally spaced save times from 0 to ``t_end`` [s].
        rtol, atol: error control (Dopri8).
        max_steps: step budget per segment; max_segments: budget of segments between
            taut/slack switches (static). Running out of either gives ``success=False``.
        throw: raise when the run does not reach ``t_end`` (``success=False``: segment or
            step budget, step-size failure): a ``RuntimeError`` naming the budget, or, when
            traced (inside ``jit``/``vmap``/``grad``), an :func:`equinox.error_if` error.
        adjoint: how the solve is differentiated (static): ``"reverse"`` (``jax.grad``,
            ``jacrev``, ``vjp``: diffrax's recursive checkpointing) or ``"forward"``
            (``jax.jvp``, ``jacfwd`` only: diffrax's ``ForwardMode``). The same solution;
            with few inputs forward mode is the cheaper to run and to compile (the burn
            design's Jacobian in 6 variables: docs/performance.md, section "Burn design
            and spatial tow design"). A thrust profile's kinks end steps
            (:meth:`~tether_jax.tow.ThrustProfile.kinks`), so that derivatives in
            its knots are as accurate as the solution.

    Returns:
        :class:`SpatialTowResult`.

    Called outside any JAX transformation, it compiles its program with
    :data:`COMPILER_OPTIONS` (XLA's classic CPU emitters: faster to compile, as fast to
    run; docs/performance.md, section "Compile: spatial tow"); under a caller's ``jit``
    or ``vmap``, pass them to that ``jax.jit`` (the spatial design problems and sweeps
    do: :mod:`tether_jax._xla`).

    Example:
        >>> import tether_jax as tj
        >>> res = tj.tow.simulate_spatial(tj.tow.TowParams(l1=30.0, F=2.0),
        ...     [0.1, 0.3, 0.0, 0.05, 0.0], t_end=100.0, n_out=3)
        >>> bool(res.success), res.angles.shape
        (True, (3, 5))
    """
    require_x64()
    if not isinstance(n_out, int) or n_out < 2:
        raise ValueError(f"`n_out` must be an int >= 2, got {n_out!r}.")
    if not isinstance(max_segments, int) or max_segments < 1:
        raise ValueError(f"`max_segments` must be an int >= 1, got {max_segments!r}.")
    if adjoint not in ADJOINTS:
        raise ValueError(f"`adjoint` must be 'reverse' or 'forward', got {adjoint!r}.")
    floor = concrete_float(thrust_floor)
    if floor is not None and not (np.isfinite(floor) and floor >= 0):
        raise ValueError(f"`thrust_floor` must be in [0, inf) N, got {thrust_floor!r}.")
    angles0 = jnp.asarray(angles0, dtype=float)
    rates0 = jnp.asarray(rates0, dtype=float)
    if angles0.shape != (5,):
        raise ValueError("`angles0` must have shape (5,): (theta, alpha, phi, beta, chi).")
    if rates0.shape != (4,):
        raise ValueError("`rates0` must have shape (4,): (theta', alpha', phi', beta').")
    model = SpatialTow(params, TetherLine() if line is None else line, tether, gravity,
                       thrust_along_tether, thrust_profile)
    # strong float64 leaves: parameters built from Python floats (weakly typed) and from
    # arrays share one compiled program
    model = jax.tree.map(lambda a: jnp.asarray(a, float) if eqx.is_inexact_array(a) else a,
                         model)
    stretch0 = jnp.asarray(jnp.nan if stretch0 is None else stretch0, float)  # NaN: default
    # t_end and the tolerances are traced and `throw` is checked on the result, so new
    # values of any of them reuse the compiled program
    max_segments = max_segments if model.n_segments else 1
    res = _run(model, angles0, rates0, stretch0, jnp.asarray(t_end, float), n_out,
               jnp.asarray(rtol, float), jnp.asarray(atol, float), max_steps, max_segments,
               adjoint, jnp.asarray(thrust_floor, float))
    if not throw:
        return res
    what = ("simulate_spatial did not reach t_end (segment budget max_segments, step budget "
            "max_steps, or a step-size failure)")
    try:
        ok = bool(res.success)
    except jax.errors.ConcretizationTypeError:  # traced (inside jit/vmap/grad)
        return eqx.error_if(res, ~res.success, what)
    if not ok:
        n, end = int(res.num_segments), float(np.nanmax(np.asarray(res.segment_end)))
        if model.n_segments and n >= max_segments:
            why = (f"the segment budget max_segments = {max_segments} (taut/slack switches) "
                   f"ran out at t = {end:g} s (or its last segment hit max_steps = "
                   f"{max_steps})")
        else:
            why = (f"the solver stopped at t = {end:g} s (step budget max_steps = {max_steps} "
                   f"per segment, or a step-size failure)")
        raise RuntimeError(f"simulate_spatial did not reach t_end = {float(t_end):g} s: {why}.")
    return res


# XLA's options for the spatial tow's programs (tether_jax._xla; figures:
# simulate_spatial's docstring and docs/performance.md)
COMPILER_OPTIONS = CLASSIC_EMITTERS


@options_jit  # the spatial tow's compiler options at the top level (_xla)
def _run(model, angles0, rates0, stretch0, t_end, n_out, rtol, atol, max_steps, max_segments,
         adjoint, thrust_floor):
    ts = jnp.linspace(0.0, t_end, n_out)
    y0 = model.initial_state(angles0, rates0, stretch0)
    n_seg = model.n_segments
    mode0 = (model.switching(*y0) > 0).astype(float) if n_seg else jnp.ones(0)
    rec, xs, xds, modes, success, nsteps = solve_segments(
        model, y0, mode0, ts, rtol, atol, max_steps, max_segments, adjoint, thrust_floor
    )
    t0s, t1s, taut, segT, segTt, segd, segdt, tcs, segS, segSt = rec
    slack_t = jnp.min(tcs)
    if n_seg:
        tension = jax.vmap(lambda t, x, xd, m: model.tension(t, x, xd, m))(ts, xs, xds, modes)
        # elastic: first slack segment start (the switch is located by the event)
        started = jnp.isfinite(t0s) & ~taut
        slack_t = jnp.where(jnp.any(started), t0s[jnp.argmax(started)], jnp.inf)
        signed = jax.vmap(lambda t, x, xd, m: model.signed_tension(t, x, xd, m))(
            ts, xs, xds, modes)
    else:
        tension = jax.vmap(lambda t, x, xd: model.tension(t, x, xd))(ts, xs, xds)
        slack_t = jnp.where(tension[0] <= 0, 0.0, slack_t)
        signed = tension
    dist = jax.vmap(model.tug_debris_distance)(xs)
    jac = jax.vmap(model.jacobi)(ts, xs, xds)
    drift = jnp.max(jnp.abs(jax.vmap(model.constraints)(xs)))
    # located between step ends within each segment; the save grid adds t = 0 and the
    # segments' first steps (save times past a failure are NaN: left out)
    Tm, dm = jnp.concatenate([segT, tension]), jnp.concatenate([segd, dist])
    Tm, dm = jnp.where(jnp.isfinite(Tm), Tm, -jnp.inf), jnp.where(jnp.isfinite(dm), dm, jnp.inf)
    segTt, segdt = jnp.concatenate([segTt, ts]), jnp.concatenate([segdt, ts])
    iT, idd = jnp.argmax(Tm), jnp.argmin(dm)
    Sm = jnp.concatenate([segS, jnp.where(thrusting(model, ts, thrust_floor), signed, jnp.inf)])
    Sm = jnp.where(jnp.isnan(Sm), jnp.inf, Sm)
    iS = jnp.argmin(Sm)
    S_ok = jnp.isfinite(Sm[iS])
    slack = jnp.isfinite(slack_t)
    return SpatialTowResult(
        ts=ts, x=xs, xd=xds, angles=jax.vmap(model.angles)(xs), tension=tension,
        tug_debris_distance=dist, jacobi=jac, constraint_drift=drift,
        max_tension=Tm[iT], max_tension_time=segTt[iT],
        min_tension_thrusting=jnp.where(S_ok, Sm[iS], jnp.nan),
        min_tension_thrusting_time=jnp.where(S_ok, jnp.concatenate([segSt, ts])[iS], jnp.nan),
        min_distance=dm[idd],
        min_distance_time=segdt[idd], slack=slack, slack_time=jnp.where(slack, slack_t, jnp.nan),
        collision=dm[idd] < model.line.collision_radius, segment_start=t0s, segment_end=t1s,
        segment_taut=taut, segment_max_tension=segT,
        num_segments=jnp.sum(jnp.isfinite(t0s)), success=success, num_steps=nsteps,
    )
