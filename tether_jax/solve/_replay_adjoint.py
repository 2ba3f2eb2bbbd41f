"""Reverse mode of an adaptive Dopri8 solve by replaying its accepted steps (discrete adjoint).

The forward pass is the ordinary diffrax solve (PID controller, saves at ``ts`` by
Dopri8's dense interpolation) that also records every accepted step's dense information
(``SaveAt(dense=True)``: ``t_k``, ``y_k``, ``y_{k+1}`` and the stage increments ``k_i``).
The backward pass walks those steps from the last to the first; each is a fixed-step
Dopri8 step

    (y_k, theta) -> (y_{k+1}, k_1 ... k_13),   k_i = h_k f(t_k + c_i h_k, y_k + sum_j a_ij k_j)

pulled back with ``jax.vjp`` stage by stage, at the stage states ``y_k + sum_j a_ij k_j``
formed from the recorded increments (no evaluation of the field is repeated). The saves
enter linearly: a save at ``t_j`` inside step ``k`` at the fraction ``s_j`` is
``y_k + sum_i b_i(s_j) k_i`` (diffrax's Dopri8 interpolation, 14 stage increments, the
14th ``h_k f(t_{k+1}, y_{k+1})`` -- the first of the next step rescaled by
``h_k / h_{k+1}``), so their cotangents are summed per step before the loop. The step
sizes are constants: the result is the exact gradient of the discrete map with the
accepted steps, which differs from the derivative of the adaptive solve (whose
step sequence also moves with ``theta``) by O(tolerance). diffrax's
``RecursiveCheckpointAdjoint`` holds the steps constant too: the two agree to rounding.

Memory: the recorded steps, ``max_steps x 16 x state`` (``y_k``, ``y_{k+1}``, 14
increments); no checkpoints, no recursion.
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from .._xla import division_barrier

_TAB = dfx.Dopri8.tableau
_STAGES = len(_TAB.c)  # 13 evaluations per step; the 14th increment is the next step's first
_A = np.zeros((_STAGES, _STAGES))
for _i, _row in enumerate(_TAB.a_lower[:-1]):
    _A[_i + 1, : _row.size] = _row
_C = np.concatenate([[0.0], _TAB.c[:-1]])  # stage times / h of the 13 evaluations
_B = np.asarray(_TAB.b_sol[:-1])  # y_{k+1} = y_k + sum_i _B[i] k_i (SSAL: b_14 = 0)
_INTERP = np.asarray(dfx.Dopri8.interpolation_cls.eval_coeffs)  # (14, 6), highest power first
assert _TAB.fsal and _TAB.ssal and _TAB.c[-1] == 1.0 and _TAB.b_sol[-1] == 0.0
assert np.allclose(_TAB.a_lower[-1], _B)


class ReplayAdjoint(eqx.Module):
    """Differentiate :func:`tether_jax.integrate` by replaying the accepted Dopri8 steps.

    Pass ``adjoint=ReplayAdjoint()`` to :func:`tether_jax.integrate`. Reverse mode
    (``jax.grad``, ``jax.vjp``, ``jax.jacrev``) of the saved states ``ys`` with respect to
    ``y0``, ``args`` and the arrays of ``vector_field`` when it is a pytree (an equinox
    module or a bound method of one; values it merely closes over are constants). It is
    the exact gradient of the discrete solution with the step sequence held fixed (see
    :mod:`tether_jax._replay_adjoint`), the same as diffrax's ``RecursiveCheckpointAdjoint``
    to rounding (2e-15 relative in tests/test_replay_adjoint.py).
    The save times ``ts`` get no gradient.

    Limits: solver ``"dopri8"``; the default ``SaveAt(ts=ts)`` only (no ``saveat``,
    ``event``, ``jump_ts`` or ``t0``); no forward mode (``jax.jvp``, ``jacfwd``: a
    ``TypeError``); ``jit``, ``vmap`` and ``grad`` compatible. It records ``16 x max_steps``
    states (each step's ends and stage increments): keep ``max_steps`` near the need.
    Second derivatives are not supported.

    Cost per accepted step of the backward pass: 13 ``jax.vjp`` of the vector field at the
    stages' states (formed from the recorded increments), no field evaluation, no
    step-size controller, no checkpoint recursion, so a gradient costs less than with
    ``RecursiveCheckpointAdjoint``; its time splits between the forward solve with its
    recording, the field's pullbacks and the stage loop's bookkeeping. A ``vmap`` over
    cotangents (``jax.jacrev``) runs slower per cotangent than one reverse pass. Figures
    for the slosh tow design: docs/performance.md, section "Tow design".
    """


def _save_cotangents(ts, T, n, gys):
    """Cotangents of the dense-output saves summed per step: ``(gidx, ybar, kbar)`` where
    ``gidx[k]`` is the group of step ``k`` (-1: no save in it), ``ybar[g]`` the cotangent of
    ``y_k`` and ``kbar[g]`` those of the 14 increments (leading axes ``(groups, 14)``)."""
    m = T.shape[0] - 1
    kj = jnp.clip(jnp.searchsorted(T[1:], ts, side="left"), 0, n - 1)
    t_lo, t_hi = T[kj], T[kj + 1]
    s = (ts - t_lo) / (t_hi - t_lo)
    # (14, saves): diffrax's Dopri8 interpolation y_k + sum_i b_i(s) k_i, b_i(s) = s p_i(s)
    coeffs = jax.vmap(jnp.polyval, in_axes=(0, None))(jnp.asarray(_INTERP), s) * s[None]
    first = jnp.concatenate([jnp.ones(1, bool), kj[1:] != kj[:-1]])
    g = jnp.cumsum(first) - 1
    num = ts.shape[0]
    gidx = jnp.full(m, -1, g.dtype).at[kj].set(g)
    ybar = jax.tree.map(lambda G: jax.ops.segment_sum(G, g, num_segments=num), gys)
    kbar = jax.tree.map(
        lambda G: jax.ops.segment_sum(
            coeffs.T.reshape(coeffs.shape[1], coeffs.shape[0], *([1] * (G.ndim - 1)))
            * G[:, None], g, num_segments=num),
        gys)
    return gidx, ybar, kbar


def _solve(vf, y0, ts, args, cfg, record):
    return dfx.diffeqsolve(
        dfx.ODETerm(vf), dfx.Dopri8(), ts[0], ts[-1], cfg["dt0"], y0, args=args,
        saveat=dfx.SaveAt(ts=ts, dense=record),
        stepsize_controller=dfx.PIDController(rtol=cfg["rtol"], atol=cfg["atol"]),
        max_steps=cfg["max_steps"], throw=cfg["throw"], progress_meter=cfg["meter"],
        adjoint=dfx.RecursiveCheckpointAdjoint(),
    )


@eqx.filter_custom_vjp
def replay_solve(vjp_arg, ts, cfg):
    """``diffeqsolve`` of ``(vector_field, y0, args) = vjp_arg`` saved at ``ts``, with the
    replay adjoint. ``cfg``: tolerances, ``max_steps``, ``dt0``,
    ``throw``, progress meter (a hashable tuple of pairs). Returns the diffrax solution."""
    vf, y0, args = vjp_arg
    return _solve(vf, y0, ts, args, dict(cfg), record=False)


@replay_solve.def_fwd
def _replay_fwd(perturbed, vjp_arg, ts, cfg):
    del perturbed
    vf, y0, args = vjp_arg
    sol = _solve(vf, y0, ts, args, dict(cfg), record=True)
    dense = sol.interpolation
    out = eqx.tree_at(lambda s: s.interpolation, sol, None)
    infos = (dense.infos["y0"], dense.infos["y1"], dense.infos["k"])
    return out, (dense.ts, infos, sol.stats["num_accepted_steps"])


@replay_solve.def_bwd
def _replay_bwd(residuals, grad_obj, perturbed, vjp_arg, ts, cfg):
    T, (Y0, Y1, K), n = residuals
    vf, y0, args = vjp_arg
    pv, py, pa = perturbed
    diff, static = eqx.partition((vf, args), (pv, pa))
    p0, unravel_p = ravel_pytree(diff)
    z0, unravel_y = ravel_pytree(y0)

    def field(t, z, p):
        vf_, args_ = eqx.combine(unravel_p(p), static)
        return ravel_pytree(vf_(t, unravel_y(z), args_))[0]

    gys = grad_obj.ys if grad_obj.ys is not None else jax.tree.map(lambda y: None, y0)
    gys = jax.tree.map(lambda g, y: jnp.zeros(ts.shape + y.shape, y.dtype) if g is None else g,
                       gys, y0, is_leaf=lambda x: x is None)
    gflat = jax.vmap(lambda g: ravel_pytree(g)[0])(gys)  # (saves, n)
    gidx, ybar_grp, kbar_grp = _save_cotangents(ts, T, n, gflat)
    # step sizes; a zero-length step n stands for the end, where the last step's 14th
    # increment h_{n-1} f(t_n, y_n) is pulled back (as the first stage of "step n")
    h = jnp.where(jnp.arange(T.shape[0]) < n, jnp.diff(T, append=T[-1:]), 0.0)
    A, C, B = jnp.asarray(_A), jnp.asarray(_C), jnp.asarray(_B)

    def group(k):
        gk = jnp.where(k < n, gidx[jnp.minimum(k, n - 1)], -1)
        return jax.tree.map(lambda a: jnp.where(gk >= 0, a[jnp.maximum(gk, 0)], 0.0),
                            (ybar_grp, kbar_grp))

    def body(carry):
        k, zbar_next, pbar = carry
        hk, tk = h[k], T[k]
        ydense, kbar = group(k)
        # cotangents of the stage derivatives f_i (k_i = h_k f_i); the first also carries the
        # previous step's 14th increment h_{k-1} f(t_k, y_k)
        fbar = hk * (kbar[:_STAGES] + B[:, None] * zbar_next[None])
        fbar = fbar.at[0].add(h[jnp.maximum(k - 1, 0)] * jnp.where(k > 0, 1.0, 0.0)
                              * group(jnp.maximum(k - 1, 0))[1][_STAGES])

        # the stages' states from the recorded step: y_k + sum_j a_ij k_j (at the end,
        # k = n, the final state; only its first stage is pulled back)
        j = jnp.minimum(k, n - 1)
        zk = ravel_pytree(jax.tree.map(lambda a, b: jnp.where(k < n, a[j], b[j]), Y0, Y1))[0]
        ks = jax.vmap(lambda kk: ravel_pytree(kk)[0])(
            jax.tree.map(lambda a: a[j, :_STAGES], K))
        # (the tableau's products written out, not a dot: XLA on CPU sends a dot to a
        # library call, which keeps this loop out of its one-kernel compilation, _config)
        live = jnp.where(k < n, 1.0, 0.0)
        zs = jnp.stack([zk + live * sum(float(a) * ks[m] for m, a in enumerate(row) if a)
                        if row.any() else zk for row in _A])

        barrier = division_barrier(hk)

        def rev_stage(j, c):
            i = _STAGES - 1 - j
            fbar, zbar, pbar = c
            _, pull = jax.vjp(lambda z, p: field(tk + C[i] * hk, z, p), zs[i], p0)
            zi_bar, pi_bar = pull(fbar[i])
            if barrier is not None:  # else XLA recomputes the pullback's tail in each of
                zi_bar = barrier(zi_bar)  # the update's 13 x 6 entries (_fusion)
            return fbar + hk * A[i][:, None] * zi_bar[None], zbar + zi_bar, pbar + pi_bar

        _, zbar, pbar = jax.lax.fori_loop(0, _STAGES, rev_stage,
                                          (fbar, zbar_next + ydense, pbar))
        return k - 1, zbar, pbar

    init = (n, jnp.zeros_like(z0), jnp.zeros_like(p0))
    _, zbar, pbar = jax.lax.while_loop(lambda c: c[0] >= 0, body, init)
    vbar, abar = unravel_p(pbar)
    return vbar, jax.tree.map(lambda g, q: g if q else None, unravel_y(zbar), py), abar
