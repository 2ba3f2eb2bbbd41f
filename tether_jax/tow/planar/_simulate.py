"""Simulation of the slosh tow: one entry point, :func:`simulate`, for every model."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ... import mechanics as lg
from ..._config import require_x64
from ..._xla import division_barrier
from ...solve import integrate
from . import _lean
from ._models import MODELS, PaperTow, make_model
from .._params import TowParams
from .._thrust import ThrustProfile

MODEL_NAMES = (*MODELS, "linear")
"""Names accepted by :func:`simulate`'s ``model``: the nonlinear fidelities of
:func:`tether_jax.tow.make_model` and ``"linear"`` (the linearised equations about q = 0)."""


class TowResult(eqx.Module):
    """A slosh-tow trajectory.

    Attributes:
        ts: save times [s], shape ``(times,)``.
        q: ``(theta, alpha, phi)`` [rad], shape ``(times, 3)``.
        qd: their rates [rad/s], shape ``(times, 3)``.
        tension: tether tension [N], ``(times,)``; ``<= 0`` means slack.
        radius: geocentric distance of the centre of mass [m], ``(times,)`` (constant
            except for the ``orbit`` model).
        orbit_angle: polar angle of the centre of mass, the frame's rotation [rad].
        min_tension: ``min(tension)`` over the save times [N].
        slack: ``True`` when the tension is ``<= 0`` at any save time.
        success: ``True`` when the solver reached ``t_end``.
        num_steps, num_accepted_steps, num_rejected_steps: solver statistics (zero for
            the analytic ``linear`` model).
    """

    ts: Float[Array, " times"]
    q: Float[Array, "times 3"]
    qd: Float[Array, "times 3"]
    tension: Float[Array, " times"]
    radius: Float[Array, " times"]
    orbit_angle: Float[Array, " times"]
    min_tension: Float[Array, ""]
    slack: Bool[Array, ""]
    success: Bool[Array, ""]
    num_steps: Int[Array, ""]
    num_accepted_steps: Int[Array, ""]
    num_rejected_steps: Int[Array, ""]


def linear_response(
    A: Float[Array, "n n"],
    G: Float[Array, "n n"],
    B: Float[Array, "n n"],
    dq0: Float[Array, " n"],
    dqd0: Float[Array, " n"],
    ts: Float[Array, " times"],
) -> tuple[Float[Array, "times n"], Float[Array, "times n"], Float[Array, "times n"]]:
    """Exact solution of ``A q'' + G q' + B q = 0`` from ``(dq0, dqd0)`` at ``ts`` [s].

    Uses the matrix exponential of the first-order system, so it holds for any
    gyroscopic ``G`` and for unstable modes. Returns ``(q, q', q'')`` shaped
    ``(times, n)``.
    """
    n = A.shape[0]
    Ainv = jnp.linalg.inv(A)
    S = jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-Ainv @ B, -Ainv @ G]])
    x0 = jnp.concatenate([dq0, dqd0])
    xs = jax.vmap(lambda t: jax.scipy.linalg.expm(S * t) @ x0)(ts)
    q, qd = xs[:, :n], xs[:, n:]
    qdd = -(q @ (Ainv @ B).T + qd @ (Ainv @ G).T)
    return q, qd, qdd


@eqx.filter_jit
def _simulate(
    params, angles0, rates0, t_end, n_out, model, rtol, atol, solver, max_steps, throw, progress,
    batched, thrust_profile,
):
    ts = jnp.linspace(0.0, t_end, n_out)
    if model == "linear":
        m = PaperTow(params)
        A, G, B = lg.linearise(m.lagrangian, m.force, jnp.zeros(3))
        q, qd, qdd = linear_response(A, G, B, angles0, rates0, ts)
        tension = jax.vmap(m.tension)(q, qd, qdd)
        radius = jnp.full_like(ts, params.orbit_radius)
        nu = params.orbital_rate * ts
        zero = jnp.zeros((), int)
        return TowResult(
            ts,
            q,
            qd,
            tension,
            radius,
            nu,
            jnp.min(tension),
            jnp.any(tension <= 0),
            jnp.all(jnp.isfinite(q)),
            zero,
            zero,
            zero,
        )
    m = make_model(params, model)

    def at(t):  # the model with the thrust of time t (the lean field takes F as an input)
        if thrust_profile is None:
            return m
        return make_model(eqx.tree_at(lambda p: p.F, params, thrust_profile(t)), model)

    def field(t, y, args):
        mt = at(t)
        if not batched:
            return mt.flat_vector_field(t, y, args)
        n = mt.n_dof
        acc = getattr(_lean, f"{mt.name}_accelerations")(y[:n], y[n:], mt.params,
                                                          mark=division_barrier(y[-1]))
        return (*y[n:], *acc)  # = mt.scalar_vector_field, computed once per member

    y0 = jnp.concatenate(m.initial_state(angles0, rates0))
    if batched:
        y0 = tuple(y0[i] for i in range(y0.shape[0]))
    sol = integrate(
        field,
        y0,
        ts,
        rtol=rtol,
        atol=atol,
        solver=solver,
        max_steps=max_steps,
        throw=throw,
        progress=progress,
    )
    ys = jnp.stack(sol.ys, axis=-1) if batched else sol.ys
    qs, qds = ys[:, : m.n_dof], ys[:, m.n_dof :]
    tension = jax.vmap(lambda t, q, qd: at(t).tension(q, qd))(ts, qs, qds)
    if m.n_orbit:
        radius, nu = qs[:, 0], qs[:, 1]
    else:
        radius = jnp.full_like(ts, params.orbit_radius)
        nu = params.orbital_rate * ts
    return TowResult(
        ts,
        m.angles(qs),
        m.angles(qds),
        tension,
        radius,
        nu,
        jnp.min(tension),
        jnp.any(tension <= 0),
        sol.success,
        sol.num_steps,
        sol.num_accepted_steps,
        sol.num_rejected_steps,
    )


def simulate(
    params: TowParams,
    angles0: Float[Array, " 3"],
    rates0: Float[Array, " 3"] | None = None,
    *,
    t_end: float = 3000.0,
    n_out: int = 301,
    model: str = "paper",
    rtol: float = 1e-11,
    atol: float = 1e-12,
    solver: str = "dopri8",
    max_steps: int = 200_000,
    throw: bool = True,
    progress: bool = False,
    batched: bool = False,
    thrust_profile: ThrustProfile | None = None,
) -> TowResult:
    """Simulate the slosh tow from initial angles.

    Args:
        params: :class:`TowParams`.
        angles0: initial ``(theta, alpha, phi)`` [rad].
        rates0: initial angle rates [rad/s] (zero by default), relative to the orbital
            frame. For the ``orbit`` model the centre of mass starts on the circular
            orbit of radius ``params.orbit_radius``.
        t_end: final time [s]; the result holds ``n_out`` equally spaced times from 0 to
            ``t_end`` inclusive.
        n_out: number of save times (static: a new value recompiles).
        model: ``"paper"``, ``"exact"``, ``"orbit"`` or ``"linear"`` (the analytic
            response of the paper model linearised about theta = alpha = phi = 0; its
            tension is the paper model's tension evaluated on the linear motion).
        rtol, atol: error control; the defaults reach about 1e-10 relative accuracy
            (measured in tests and benchmarks/bench_tow.py).
        solver: diffrax solver name (see :func:`tether_jax.integrate`). With XLA's CPU
            loops in one kernel (:mod:`tether_jax._config`) the default ``"dopri8"`` is
            also the fastest for one trajectory, and quicker to compile than
            ``"dopri8_unrolled"`` (docs/performance.md, section "Tow: current figures").
        max_steps: step budget.
        throw: raise on solver failure; pass ``False`` under ``vmap`` and read
            ``success``.
        progress: show diffrax's progress meter.
        batched: pass ``True`` when ``simulate`` is vmapped (as the sweeps do): the solver
            state is then a tuple of scalars, which XLA vectorises over the batch (a
            higher throughput than one array there); the default, one array, is fastest
            for a single trajectory (docs/performance.md, section "Tow: where the time
            goes"). Same equations; the steps agree up to rounding (static: a new value
            recompiles).
        thrust_profile: a :class:`~tether_jax.tow.ThrustProfile` ``F(t)`` [N]
            replacing the constant ``params.F`` in the equations and the tension (its
            knots are traced: new values do not recompile); not with ``"linear"``.

    Returns:
        :class:`TowResult`.

    Example:
        >>> import tether_jax as tj
        >>> res = tj.tow.simulate(tj.tow.TowParams(l1=30.0, F=2.0), [0.1, 0.3, 0.0],
        ...                       t_end=600.0, n_out=3)
        >>> bool(res.success), res.q.shape
        (True, (3, 3))
    """
    require_x64()
    if model not in MODEL_NAMES:
        raise ValueError(f"`model` must be one of {list(MODEL_NAMES)}, got {model!r}.")
    if not isinstance(n_out, int) or n_out < 2:
        raise ValueError(f"`n_out` must be an int >= 2, got {n_out!r}.")
    angles0 = jnp.asarray(angles0, dtype=float)
    rates0 = jnp.zeros(3) if rates0 is None else jnp.asarray(rates0, dtype=float)
    if angles0.shape != (3,) or rates0.shape != (3,):
        raise ValueError("`angles0` and `rates0` must have shape (3,): (theta, alpha, phi).")
    if thrust_profile is not None and model == "linear":
        raise ValueError("`thrust_profile` needs a nonlinear model (paper, exact, orbit): "
                         "the linear model is linearised about a constant thrust.")
    return _simulate(
        params,
        angles0,
        rates0,
        jnp.asarray(t_end, dtype=float),
        n_out,
        model,
        rtol,
        atol,
        solver,
        max_steps,
        throw,
        progress,
        batched,
        thrust_profile,
    )
