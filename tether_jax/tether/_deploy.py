"""Simulation drivers: fixed-length chains and deployments with bead insertion (Sec. 5).

:func:`deploy` is one compiled program for a whole deployment: a ``lax.scan`` over the
``N_max - 2`` insertions (plus one piece for a tension-controlled stage 1, plus the final
piece), each piece a diffrax solve terminated by an event (the first segment reaching
``a + lambda``, or the reel-out rate returning to ``v1``) located by Newton's method; the
bead insertion (27)-(31) is then applied as a masked update of fixed-size arrays. It is
differentiable (event times via the implicit function theorem) and vmappable.
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, Bool, Float, Int

from .._config import require_x64
from ..solve import SOLVERS, integrate
from ._chain import BeadChain, ChainConfig, ChainState
from ._laws import LawPhase


class ChainResult(eqx.Module):
    """Output of :func:`simulate_chain` and :func:`deploy`.

    Attributes:
        ts: output times [s], ``(times,)``.
        states: :class:`ChainState` with leaves ``(times, points, 3)``, ECI.
        first: slot of the first deployed point at each output time, ``(times,)``.
        satellite_mass: [kg], ``(times,)``.
        tension_control: whether stage 1 ran at prescribed tension, ``(times,)``.
        phase: the law's run-time data at the end (``t1``, ``l1`` of stage 1).
        insertion_times: ``(points-2,)`` times [s] of the bead insertions (``inf``:
            not reached).
        min_tension: smallest segment tension [N] over every accepted step (deploy) or
            over the output grid (fixed lengths).
        max_length_error: largest ``|polyline length - prescribed law|`` [m] over the
            steps of the kinematic stages.
        num_steps: accepted + rejected steps, all pieces.
        success: every piece reached its end.
    """

    ts: Float[Array, " times"]
    states: ChainState
    first: Int[Array, " times"]
    satellite_mass: Float[Array, " times"]
    tension_control: Bool[Array, " times"]
    phase: LawPhase
    insertion_times: Float[Array, " inserts"]
    min_tension: Float[Array, ""]
    max_length_error: Float[Array, ""]
    num_steps: Int[Array, ""]
    success: Bool[Array, ""]

    @property
    def slack(self) -> Bool[Array, ""]:
        """``True`` if any tension was <= 0 (the model is then not physical)."""
        return self.min_tension <= 0.0

    def config_at(self, i) -> ChainConfig:
        """The :class:`ChainConfig` in force at output ``i``."""
        return ChainConfig(
            self.first[i], self.satellite_mass[i], self.tension_control[i], self.phase
        )


def _step_diagnostics(model: BeadChain):
    def fn(t, y, config):
        tension, _ = model.tensions_and_accelerations(t, y, config)
        active = jnp.arange(1, model.num_points) >= config.first
        tmin = jnp.min(jnp.where(active, tension, jnp.inf))
        if model.law is None:
            err = jnp.zeros(())
        else:
            law = model.law_length(t, config)[0]
            err = jnp.where(
                config.tension_control, 0.0, jnp.abs(model.deployed_length(t, y, config) - law)
            )
        return tmin, err

    return fn


@eqx.filter_jit
def simulate_chain(
    model: BeadChain,
    y0: ChainState,
    ts: Float[Array, " times"],
    *,
    rtol: float = 1e-10,
    atol: float = 1e-9,
    solver: str = "dopri8",
    max_steps: int = 200_000,
    throw: bool = True,
    progress: bool = False,
) -> ChainResult:
    """Integrate a chain with fixed configuration (no insertions), e.g. Sec. 4 (Fig. 7).

    Goes through :func:`tether_jax.solve.integrate`; tension and length diagnostics are
    taken on the output grid.

    Args:
        model: a :class:`BeadChain` (``law=None`` for fixed lengths).
        y0: initial :class:`ChainState`, ``(points, 3)`` leaves, ECI.
        ts: output times [s], the first is t0.
        rtol, atol: tolerances; solver, max_steps, throw, progress: as :func:`integrate`.

    Returns:
        :class:`ChainResult`.

    Example:
        >>> from tether_jax.tether import paper_deployed
        >>> model, y0 = paper_deployed(num_points=3)
        >>> res = simulate_chain(model, y0, jnp.linspace(0.0, 10.0, 3))
        >>> bool(res.success), bool(res.slack)
        (True, False)
    """
    require_x64()
    config = model.initial_config(first=1)
    sol = integrate(
        model.vector_field,
        y0,
        ts,
        config,
        rtol=rtol,
        atol=atol,
        solver=solver,
        max_steps=max_steps,
        throw=throw,
        progress=progress,
    )
    fn = jax.vmap(_step_diagnostics(model), in_axes=(0, 0, None))
    tmin, err = fn(sol.ts, sol.ys, config)
    nt = sol.ts.shape[0]
    return ChainResult(
        ts=sol.ts,
        states=sol.ys,
        first=jnp.full((nt,), config.first),
        satellite_mass=jnp.full((nt,), config.satellite_mass),
        tension_control=jnp.full((nt,), config.tension_control),
        phase=config.phase,
        insertion_times=jnp.full((max(model.num_points - 2, 0),), jnp.inf),
        min_tension=jnp.min(tmin),
        max_length_error=jnp.max(err),
        num_steps=sol.num_steps,
        success=sol.success,
    )


def insert_bead(
    model: BeadChain, y: ChainState, config: ChainConfig
) -> tuple[ChainState, ChainConfig]:
    """The transition from N-1 to N points, (27)-(31), as a masked update.

    The satellite ``M1`` (slot 0) splits into ``m1 = M1 - m`` and a bead ``m`` (slot
    ``first - 1``) placed at distance ``a`` from the first deployed point, with ``m1``
    moved back so that their centre of mass stays at ``R1``; velocities by (30) with
    ``u = e.(V2 - V1)`` (the actual reel-out rate) and ``Omega x e = (V2 - V1 - u e)/|R2 - R1|``;
    then each deployed point gets the correction (31) along its segment, so that every
    fixed segment has zero stretching rate. As in the paper, ``a + lambda`` and ``lambda``
    are replaced by ``|R2 - R1|`` and ``|R2 - R1| - a``.

    Args:
        model: the :class:`BeadChain`.
        y: state just before the insertion.
        config: config just before (``first >= 2``).

    Returns:
        ``(state, config)`` just after.
    """
    n = model.num_points
    s = config.first
    m = model.system.bead_mass
    a = model.system.segment_length
    M1 = config.satellite_mass
    P, V = y.position, y.velocity
    R1, V1, R2, V2 = P[0], V[0], P[s], V[s]
    d = R2 - R1
    L = jnp.linalg.norm(d)
    e = d / L
    lam = L - a
    u = jnp.dot(e, V2 - V1)
    W = (V2 - V1 - u * e) / L
    r1 = R1 - m * lam / (M1 - m) * e
    r_new = R2 - a * e
    v1 = V1 - m * lam / (M1 - m) * W - m * u / M1 * e
    v_new = V1 + lam * W + (M1 - m) * u / M1 * e
    slot = jnp.arange(n)
    # unit vectors of the (old = new) segments into each deployed slot
    prev = jnp.where((slot == s)[:, None], R1[None], jnp.roll(P, 1, axis=0))
    dd = P - prev
    dd = jnp.where((slot >= s)[:, None], dd, jnp.array([[0.0, 0.0, 1.0]]))
    ehat = dd / jnp.linalg.norm(dd, axis=-1, keepdims=True)

    def correct(v_prev, inp):
        j, ej, Vj = inp
        vp = jnp.where(j == s, v_new, v_prev)
        delta = -jnp.dot(ej, Vj - vp)
        vj = jnp.where(j >= s, Vj + ej * delta, Vj)
        return jnp.where(j >= s, vj, v_prev), vj

    _, v_corr = jax.lax.scan(correct, v_new, (slot, ehat, V))
    reel = (slot < s - 1)[:, None]
    pos = jnp.where(reel, r1[None], jnp.where((slot == s - 1)[:, None], r_new[None], P))
    vel = jnp.where(reel, v1[None], jnp.where((slot == s - 1)[:, None], v_new[None], v_corr))
    new_config = ChainConfig(s - 1, M1 - m, config.tension_control, config.phase)
    return ChainState(pos, vel), new_config


def _select(pred, a, b):
    return jax.tree.map(lambda x, y: jnp.where(pred, x, y), a, b)


def _piece_event(model: BeadChain) -> dfx.Event:
    """The events that end a piece of :func:`deploy`: the first segment reaches
    ``a + lambda`` (a bead is inserted), or a tension-controlled stage 1 reaches its end
    rate."""
    a = model.system.segment_length
    lam = model.system.insertion_offset
    v1_end = model.law.stage1_end_rate()

    def ins_cond(t, y, args, **kwargs):
        config = args
        gap = jnp.linalg.norm(y.position[config.first] - y.position[0]) - (a + lam)
        return jnp.where(config.first > 1, gap, -1.0)

    def stage_cond(t, y, args, **kwargs):
        config = args
        d = y.position[config.first] - y.position[0]
        rate = jnp.dot(d, y.velocity[config.first] - y.velocity[0]) / jnp.linalg.norm(d)
        return jnp.where(config.tension_control, rate - v1_end, -1.0)

    return dfx.Event(
        [ins_cond, stage_cond],
        root_finder=optx.Newton(rtol=1e-12, atol=1e-9),
        direction=[True, True],
    )


def _piece(model: BeadChain, ts, event: dfx.Event, solve: dict):
    """The scan body of :func:`deploy`: one piece from ``t0`` to the next event (or
    ``ts[-1]``), its save-grid rows, diagnostics, and the bead insertion or stage switch
    that ends it. ``solve``: the :func:`integrate` options."""
    n = model.num_points
    law = model.law
    t_end = ts[-1]
    step_fn = _step_diagnostics(model)

    def piece(carry, _):
        t0, y, config, out, ins_times, tmin, lerr, nsteps, ok = carry
        jumps = law.stage_times(config.phase)
        jumps = jnp.clip(jnp.where(jnp.isfinite(jumps), jumps, t_end), t0, t_end)
        jumps = jnp.where(config.tension_control, t_end, jumps)
        saveat = dfx.SaveAt(
            subs=[
                dfx.SubSaveAt(ts=jnp.clip(ts, t0, t_end)),
                dfx.SubSaveAt(t1=True),
                dfx.SubSaveAt(t0=True, steps=True, fn=step_fn),
            ]
        )
        sol = integrate(
            model.vector_field,
            y,
            ts,
            config,
            throw=False,
            event=event,
            saveat=saveat,
            jump_ts=jumps,
            t0=t0,
            **solve,
        )
        ys_grid, y_fin, (tm_steps, le_steps) = sol.ys
        t_stop = sol.ts[1][0]
        y_stop = jax.tree.map(lambda x: x[0], y_fin)
        hit_ins, hit_stage = sol.event_mask
        any_event = hit_ins | hit_stage
        valid = (ts >= t0) & ((ts < t_stop) | ~any_event)
        new_out = (
            _select(valid[:, None, None], ys_grid, out[0]),
            jnp.where(valid, config.first, out[1]),
            jnp.where(valid, config.satellite_mass, out[2]),
            jnp.where(valid, config.tension_control, out[3]),
        )
        tmin = jnp.minimum(tmin, jnp.min(jnp.where(jnp.isfinite(tm_steps), tm_steps, jnp.inf)))
        lerr = jnp.maximum(lerr, jnp.max(jnp.where(jnp.isfinite(le_steps), le_steps, 0.0)))
        # bead insertion
        y_ins, cfg_ins = insert_bead(model, y_stop, config)
        k = jnp.clip(n - 1 - config.first, 0, max(n - 3, 0))
        if n > 2:
            ins_times = jnp.where(hit_ins, ins_times.at[k].set(t_stop), ins_times)
        # end of a tension-controlled stage 1
        l_now = model.deployed_length(t_stop, y_stop, config)
        cfg_stage = ChainConfig(
            config.first, config.satellite_mass, jnp.asarray(False), LawPhase(t_stop, l_now)
        )
        y_next = _select(hit_ins, y_ins, y_stop)
        cfg_next = _select(hit_ins, cfg_ins, _select(hit_stage, cfg_stage, config))
        nsteps = nsteps + sol.num_steps
        ok = ok & (sol.success | any_event)  # an event ends a piece successfully
        return (t_stop, y_next, cfg_next, new_out, ins_times, tmin, lerr, nsteps, ok), None

    return piece


@eqx.filter_jit
def deploy(
    model: BeadChain,
    y0: ChainState,
    ts: Float[Array, " times"],
    *,
    rtol: float = 1e-10,
    atol: float = 1e-9,
    solver: str = "dopri8",
    max_steps: int = 20_000,
    throw: bool = True,
    adjoint: dfx.AbstractAdjoint | None = None,
    progress: bool = False,
) -> ChainResult:
    """Deploy the tether: two bodies at t0, a bead inserted each time the first segment
    reaches ``a + lambda``, up to ``N_max = model.num_points`` points.

    Args:
        model: a :class:`BeadChain` with a deployment law.
        y0: initial slots (see :func:`deployment_start`): satellite and reel at slot
            ``0..n-2``, capsule at ``n-1``.
        ts: increasing output times [s]; ``ts[0]`` is t0, ``ts[-1]`` the end.
        rtol, atol: error control (PID) of every piece.
        solver: a name in :data:`tether_jax.solve.SOLVERS`.
        max_steps: step budget of each piece (it also sizes the per-step diagnostics
            buffer, so a large value costs run time).
        throw: raise if a piece fails (use ``False`` under ``vmap`` and read ``success``).
        adjoint: diffrax adjoint (default ``RecursiveCheckpointAdjoint``).
        progress: a progress meter (as :func:`integrate`), one per piece: from each
            insertion or stage switch to ``ts[-1]``, ended early by the next one.

    Returns:
        :class:`ChainResult`.

    Example:
        >>> from tether_jax.tether import paper_deployment
        >>> model, y0 = paper_deployment("family", n_max=32)  # 1 km segments
        >>> res = deploy(model, y0, jnp.linspace(0.0, 1000.0, 3))
        >>> round(float(res.insertion_times[0]))  # the first bead [s]
        821
    """
    require_x64()
    if model.law is None:
        raise ValueError(
            "`model.law` must be a deployment law for `deploy`; "
            "use `simulate_chain` for fixed lengths."
        )
    if solver not in SOLVERS:
        raise ValueError(f"`solver` must be one of {sorted(SOLVERS)}, got {solver!r}.")
    ts = jnp.asarray(ts, dtype=float)
    if ts.ndim != 1 or ts.shape[0] < 2:
        raise ValueError(f"`ts` must be 1-D with at least 2 times, got shape {ts.shape}.")
    n = model.num_points
    n_pieces = (n - 2) + (1 if model.law.tension_controlled() else 0) + 1
    solve = dict(rtol=rtol, atol=atol, solver=solver, max_steps=max_steps,
                 adjoint=adjoint if adjoint is not None else dfx.RecursiveCheckpointAdjoint(),
                 progress=progress)
    piece = _piece(model, ts, _piece_event(model), solve)

    config0 = model.initial_config()
    nt = ts.shape[0]
    out0 = (
        jax.tree.map(lambda x: jnp.broadcast_to(x, (nt,) + x.shape), y0),
        jnp.full((nt,), config0.first),
        jnp.full((nt,), config0.satellite_mass),
        jnp.full((nt,), config0.tension_control),
    )
    carry0 = (
        ts[0],
        y0,
        config0,
        out0,
        jnp.full((max(n - 2, 0),), jnp.inf),
        jnp.asarray(jnp.inf),
        jnp.asarray(0.0),
        jnp.asarray(0),
        jnp.asarray(True),
    )
    carry, _ = jax.lax.scan(piece, carry0, None, length=n_pieces)
    _, _, config, out, ins_times, tmin, lerr, nsteps, ok = carry
    if throw:
        tmin = eqx.error_if(
            tmin,
            ~ok,
            "deploy: a solver piece failed (step budget or "
            "a non-finite state); pass throw=False to inspect.",
        )
    return ChainResult(
        ts=ts,
        states=out[0],
        first=out[1],
        satellite_mass=out[2],
        tension_control=out[3],
        phase=config.phase,
        insertion_times=ins_times,
        min_tension=tmin,
        max_length_error=lerr,
        num_steps=nsteps,
        success=ok,
    )
