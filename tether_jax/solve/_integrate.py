"""The one diffrax wrapper every model's ``simulate`` goes through.

It fixes the solver family (adaptive, high order), the error control, the save grid,
the progress meter and the ``throw``/``success`` convention, and returns an
:class:`ODESolution` pytree. Models build their own result types on top of it.
"""

from collections.abc import Callable
from typing import Any

import diffrax as dfx
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int, PyTree

from .._config import require_x64
from ._replay_adjoint import ReplayAdjoint, replay_solve
from ._unrolled_rk import UnrolledERK

SOLVERS = {
    "dopri8": dfx.Dopri8,
    "tsit5": dfx.Tsit5,
    "dopri5": dfx.Dopri5,
    "kvaerno5": dfx.Kvaerno5,
    # the same Dopri8 with unrolled stages: for vmapped batches (see _unrolled_rk)
    "dopri8_unrolled": lambda: UnrolledERK(dfx.Dopri8()),
}


class ODESolution(eqx.Module):
    """Raw output of :func:`integrate`.

    Attributes:
        ts: save times [s], shape ``(times,)`` (with a custom ``saveat``: its structure).
        ys: state pytree, every leaf with a leading ``times`` axis.
        num_steps: accepted + rejected steps taken.
        num_accepted_steps: accepted steps.
        num_rejected_steps: rejected steps.
        success: ``True`` when the solve reached ``t1`` without error.
        event_mask: with an ``event``, diffrax's mask of which condition fired (the
            structure of the event's conditions); ``None`` without one.
    """

    ts: Float[Array, " times"] | PyTree
    ys: PyTree
    num_steps: Int[Array, ""]
    num_accepted_steps: Int[Array, ""]
    num_rejected_steps: Int[Array, ""]
    success: Bool[Array, ""]
    event_mask: PyTree = None


def _progress_meter() -> dfx.AbstractProgressMeter:
    try:
        import tqdm  # noqa: F401
    except ModuleNotFoundError:
        return dfx.TextProgressMeter()
    return dfx.TqdmProgressMeter()


def integrate(
    vector_field: Callable[[Any, PyTree, Any], PyTree],
    y0: PyTree,
    ts: Float[Array, " times"],
    args: Any = None,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    solver: str = "dopri8",
    max_steps: int = 200_000,
    dt0: float | None = None,
    throw: bool = True,
    progress: bool = False,
    adjoint: dfx.AbstractAdjoint | ReplayAdjoint | None = None,
    event: dfx.Event | None = None,
    saveat: dfx.SaveAt | None = None,
    jump_ts: Float[Array, " jumps"] | None = None,
    t0: Float[Array, ""] | None = None,
) -> ODESolution:
    """Integrate ``dy/dt = vector_field(t, y, args)`` from ``ts[0]`` to ``ts[-1]``.

    Args:
        vector_field: ``(t, y, args) -> dy/dt``.
        y0: initial state at ``ts[0]``.
        ts: increasing save times [s]; the first is the initial time.
        args: data passed to the vector field.
        rtol, atol: error-control tolerances (PID controller). The defaults give about
            1e-10 relative accuracy on the models of this package in float64.
        solver: one of ``"dopri8"`` (default), ``"tsit5"``, ``"dopri5"``, ``"kvaerno5"``,
            ``"dopri8_unrolled"`` (Dopri8 with straight-line stages: cheaper per member
            under ``vmap``, slower to compile; see :class:`UnrolledERK`).
        max_steps: step budget; exceeding it is a failure (``success=False``).
        dt0: initial step [s]; ``None`` lets diffrax choose.
        throw: raise on failure (``True``) or report it in ``success`` (use ``False``
            under ``vmap``).
        progress: show a progress meter: diffrax's tqdm bar on stderr when tqdm is
            installed (the ``studies`` extra), else its text meter on stdout.
        adjoint: diffrax adjoint; default ``RecursiveCheckpointAdjoint``; or
            :class:`ReplayAdjoint` (reverse mode by replaying the accepted steps, with no
            checkpoint recursion: faster to run and to compile on the tow design,
            docs/performance.md, section "Tow design"; ``dopri8`` with the default
            ``SaveAt(ts=ts)`` only, no forward mode; see its docstring).
        event: optional diffrax event that terminates the solve.
        saveat: a ``diffrax.SaveAt`` that replaces the default ``SaveAt(ts=ts)`` (e.g.
            the final state, or per-step values through ``SubSaveAt(steps=True, fn=...)``);
            ``ts`` then only gives the end time ``ts[-1]`` (and the start, unless ``t0``),
            and :attr:`ODESolution.ts` / ``.ys`` have ``saveat``'s structure.
        jump_ts: times [s] of known discontinuities of the vector field (steps end on
            them; the PID controller's ``jump_ts``).
        t0: start time [s] instead of ``ts[0]`` (e.g. a traced restart time after an
            event); requires ``saveat``, since the ``ts`` grid would not start at ``t0``.

    Returns:
        :class:`ODESolution`.
    """
    require_x64()
    if solver not in SOLVERS:
        raise ValueError(f"`solver` must be one of {sorted(SOLVERS)}, got {solver!r}.")
    ts = jnp.asarray(ts, dtype=float)
    if ts.ndim != 1 or ts.shape[0] < 2:
        raise ValueError(f"`ts` must be 1-D with at least 2 times, got shape {ts.shape}.")
    if t0 is not None and saveat is None:
        raise ValueError("`t0` requires `saveat` (the `ts` grid must start at the initial "
                         "time).")
    meter = _progress_meter() if progress else dfx.NoProgressMeter()
    if isinstance(adjoint, ReplayAdjoint):
        if solver != "dopri8":
            raise ValueError("`adjoint=ReplayAdjoint()` replays Dopri8 steps: `solver` must be "
                             f"'dopri8', got {solver!r}.")
        if saveat is not None or event is not None or jump_ts is not None or t0 is not None:
            raise ValueError("`adjoint=ReplayAdjoint()` supports the default `SaveAt(ts=ts)` "
                             "only: no `saveat`, `event`, `jump_ts` or `t0`.")
        cfg = (("rtol", rtol), ("atol", atol),
               ("max_steps", max_steps), ("dt0", dt0), ("throw", throw), ("meter", meter))
        sol = replay_solve((vector_field, y0, args), ts, cfg)
    else:
        sol = dfx.diffeqsolve(
            dfx.ODETerm(vector_field),
            SOLVERS[solver](),
            ts[0] if t0 is None else t0,
            ts[-1],
            dt0,
            y0,
            args=args,
            saveat=dfx.SaveAt(ts=ts) if saveat is None else saveat,
            stepsize_controller=dfx.PIDController(rtol=rtol, atol=atol, jump_ts=jump_ts),
            max_steps=max_steps,
            throw=throw,
            progress_meter=meter,
            adjoint=adjoint if adjoint is not None else dfx.RecursiveCheckpointAdjoint(),
            event=event,
        )
    stats = sol.stats
    return ODESolution(
        ts=sol.ts,
        ys=sol.ys,
        num_steps=stats["num_steps"],
        num_accepted_steps=stats["num_accepted_steps"],
        num_rejected_steps=stats["num_rejected_steps"],
        success=dfx.is_successful(sol.result),
        event_mask=sol.event_mask,
    )
