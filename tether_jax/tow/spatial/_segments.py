"""The spatial tow's segment solve: taut/slack segments between located switches.

The integration of :func:`~tether_jax.tow.spatial.simulate_spatial` runs in segments, each
with the taut/slack mode of every tether segment fixed (a smooth vector field); a diffrax
event on the switching function ends a segment, a graze check guards a slack segment
against stepping over a brief contact, and each segment's extremes (largest tension,
smallest tension while thrusting, smallest tug-debris distance, first slack time) are
located between its steps (see
:mod:`tether_jax.tow.spatial._model` for the tether law).
"""

import functools

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx


def _hermite_extreme(ta, tb, fa, fb, da, db, sign):
    """Largest ``sign * f`` of the cubic Hermite interpolant on each ``[ta, tb]``.

    Returns ``(value, time)`` per interval (``sign = +1`` max, ``-1`` min); finite, and
    with finite derivatives, also where an input is not (the unused step slots: the caller
    masks them, and a reverse pass multiplies their zero cotangents by these derivatives).
    """
    fin = functools.reduce(jnp.logical_and, map(jnp.isfinite, (ta, tb, fa, fb, da, db)))
    ta, tb = jnp.where(fin, ta, 0.0), jnp.where(fin, tb, 1.0)
    fa, fb, da, db = (jnp.where(fin, v, 0.0) for v in (fa, fb, da, db))
    h = jnp.where(tb > ta, tb - ta, 1.0)
    ga, gb, ma, mb = sign * fa, sign * fb, sign * da * h, sign * db * h
    # p(s) = ga + ma s + c2 s^2 + c3 s^3 on s in [0, 1]; p'(s) = ma + 2 c2 s + 3 c3 s^2
    c2 = -3 * ga + 3 * gb - 2 * ma - mb
    c3 = 2 * ga - 2 * gb + ma + mb
    a2, a1 = 3 * c3, 2 * c2
    disc = a1**2 - 4 * a2 * ma
    pos = disc > 0
    sq = jnp.where(pos, jnp.sqrt(jnp.where(pos, disc, 1.0)), 0.0)
    lin = a2 == 0
    den = jnp.where(lin, 1.0, 2 * a2)
    r1 = jnp.where(lin, -ma / jnp.where(a1 == 0, 1.0, a1), (-a1 + sq) / den)
    r2 = jnp.where(lin, -1.0, (-a1 - sq) / den)
    cand = jnp.stack([jnp.zeros_like(ga), jnp.ones_like(ga), r1, r2], -1)
    ok = (cand >= 0) & (cand <= 1) & (disc >= 0)[..., None]
    ok = ok.at[..., :2].set(True)
    cs = jnp.where(ok, cand, 0.0)
    val = ga[..., None] + cs * (ma[..., None] + cs * (c2[..., None] + cs * c3[..., None]))
    val = jnp.where(ok, val, -jnp.inf)
    k = jnp.argmax(val, -1)
    best = jnp.take_along_axis(val, k[..., None], -1)[..., 0]
    s_best = jnp.take_along_axis(cs, k[..., None], -1)[..., 0]
    return sign * best, ta + s_best * h


def _parabola_vertex(t, f):
    """Vertex ``(value, time)`` of the parabola through three points ``t[i], f[i]``
    (the middle value and time when the three are collinear, the vertex falls outside or
    a point is not finite; derivatives finite in every case, as :func:`_hermite_extreme`)."""
    mid = f[1], t[1]
    fin = jnp.all(jnp.isfinite(f)) & jnp.all(jnp.isfinite(t)) & (t[1] > t[0]) & (t[2] > t[1])
    t, f = jnp.where(fin, t, jnp.arange(3.0)), jnp.where(fin, f, 0.0)
    d1 = (f[1] - f[0]) / (t[1] - t[0])
    d2 = (f[2] - f[1]) / (t[2] - t[1])
    c = (d2 - d1) / (t[2] - t[0])  # second divided difference
    safe = jnp.where(c == 0, 1.0, c)
    tv = 0.5 * (t[0] + t[1]) - d1 / (2 * safe)
    ok = fin & (c != 0) & (tv >= t[0]) & (tv <= t[2])
    fv = f[0] + d1 * (tv - t[0]) + c * (tv - t[0]) * (tv - t[1])
    return jnp.where(ok, fv, mid[0]), jnp.where(ok, tv, mid[1])


def _monitor(model, t, y, mode):
    """Tension at the tug, tug-debris distance and its rate, the signed tension
    (:meth:`SpatialTow.signed_tension`) and its rate (one more evaluation of the field;
    rigid: NaN, the tension's rate would cost the KKT solve's derivative) at one state."""
    x, xd = y
    dist, ddist = jax.jvp(model.tug_debris_distance, (x,), (xd,))
    T = model.tension(t, x, xd, mode)
    if model.tether == "rigid":
        return jnp.stack([T, dist, ddist, T, jnp.full_like(T, jnp.nan)])
    xdd = model.vector_field(t, y, mode)[1]
    S, dS = jax.jvp(lambda x_, xd_: model.signed_tension(t, x_, xd_, mode), (x, xd), (xd, xdd))
    return jnp.stack([T, dist, ddist, S, dS])


THRUSTING_RTOL = 1e-9
"""A time counts as thrusting where ``F(t) >= thrust_floor (1 - THRUSTING_RTOL)``: the step
ends placed on a crossing of the floor (:meth:`ThrustProfile.crossings`) count, whatever
the rounding of ``F`` there."""


def thrusting(model, t, thrust_floor):
    """Whether the tug thrusts at ``t`` [s]: ``F(t) >= thrust_floor`` (to
    :data:`THRUSTING_RTOL`)."""
    return model.thrust(t) >= thrust_floor * (1.0 - THRUSTING_RTOL)


GRAZE_RATE = 1e-6  # [m/s]: the graze check stops a slack segment where s' = -GRAZE_RATE


def _leaf_sum(fn):
    def summed(y, args):
        f, aux = fn(y, args)
        return sum(jax.tree.leaves(f)), aux

    return summed


class _EventBisection(optx.Bisection):
    """:class:`optimistix.Bisection` for a diffrax event with several conditions: diffrax
    hands the root finder one value per condition, the triggered one's value and zeros
    (all of them scalars), and this bisects their sum."""

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        scalar = jax.ShapeDtypeStruct((), jax.tree.leaves(f_struct)[0].dtype)
        return super().init(_leaf_sum(fn), y, args, options, scalar, aux_struct, tags)

    def step(self, fn, y, args, options, state, tags):
        return super().step(_leaf_sum(fn), y, args, options, state, tags)

    def terminate(self, fn, y, args, options, state, tags):
        return super().terminate(_leaf_sum(fn), y, args, options, state, tags)


class _KnotPID(dfx.PIDController):
    """diffrax's PID controller whose proposed step sizes carry no derivative (as its own
    step-size factor): a step that ends on a thrust kink moves with that knot, and the
    steps after it shift with it instead of inheriting the derivative of its size, which
    diffrax's does, multiplied from step to step (through located switches that put the
    derivatives 0.2-0.4 % off in forward mode and 1-8 % in reverse; now within 1e-5 of
    central differences in both)."""

    def adapt_step_size(self, t0, t1, *args, **kwargs):
        keep, t0n, t1n, jump, state, result = super().adapt_step_size(t0, t1, *args, **kwargs)
        return keep, t0n, t0n + jax.lax.stop_gradient(t1n - t0n), jump, state, result


def _segment_extremes(model, tm, mon, t1, thrust_floor):
    """The extremes of one segment from its monitor (:func:`_monitor`) at the segment's
    start and step ends ``tm`` (unused slots not finite, the segment ending at ``t1``):
    ``((T_max, t), (D_min, t), (S_min, t), (crossed, t_cross))``: the peak tension, the
    closest approach, the smallest signed tension while thrusting (``inf`` where the tug
    never thrusts), and the first step end with ``T <= 0`` after one with ``T > 0`` (rigid
    tether) with its located root."""
    # peak tension: the parabola through the largest value and its neighbours; closest
    # approach: the cubic Hermite on distance and rate
    valid = jnp.isfinite(tm) & (tm <= t1)
    T = jnp.where(valid, mon[:, 0], -jnp.inf)
    k = jnp.clip(jnp.argmax(T), 1, tm.shape[0] - 2)
    nb = jnp.stack([k - 1, k, k + 1])
    Tv, tTv = _parabola_vertex(tm[nb], T[nb])
    Tk, tk = T[jnp.argmax(T)], tm[jnp.argmax(T)]
    Tmax, tTmax = jnp.where(Tv > Tk, Tv, Tk), jnp.where(Tv > Tk, tTv, tk)
    ta, tb, a, b = tm[:-1], tm[1:], mon[:-1], mon[1:]
    pair = valid[:-1] & valid[1:] & (tb > ta)
    dmin, tdmin = _hermite_extreme(ta, tb, a[:, 1], b[:, 1], a[:, 2], b[:, 2], -1.0)
    dmin = jnp.where(pair, dmin, jnp.inf)
    idd = jnp.argmin(dmin)
    # smallest signed tension while thrusting, over every step whose ends both thrust
    # (each step lies on one side of the floor): the cubic Hermite on the signed
    # tension and its rate (rigid: the parabola through every three consecutive step
    # ends), so that a dip inside a step counts wherever it is
    on = valid & thrusting(model, tm, thrust_floor)
    if model.tether == "rigid":
        S = jnp.where(on, mon[:, 3], jnp.inf)
        tri = jnp.stack([tm[:-2], tm[1:-1], tm[2:]], -1)
        Sv, tSv = jax.vmap(_parabola_vertex)(tri, jnp.stack([S[:-2], S[1:-1], S[2:]], -1))
        Sc, tSc = jnp.concatenate([S, Sv]), jnp.concatenate([tm, tSv])
    else:
        Sc, tSc = _hermite_extreme(ta, tb, a[:, 3], b[:, 3], a[:, 4], b[:, 4], -1.0)
        Sc = jnp.where(pair & on[:-1] & on[1:], Sc, jnp.inf)
        # a thrusting step end next to none that thrusts (an interval of one step end)
        Sc = jnp.concatenate([Sc, jnp.where(on, mon[:, 3], jnp.inf)])
        tSc = jnp.concatenate([tSc, tm])
    ks = jnp.argmin(Sc)
    Smin, tSmin = Sc[ks], tSc[ks]
    # first step end with T <= 0 after one with T > 0 (rigid tether): parabola root
    cross = pair & (a[:, 0] > 0) & (b[:, 0] <= 0)
    ic = jnp.argmax(cross)
    tc = _first_root(tm[jnp.stack([ic, ic + 1, jnp.minimum(ic + 2, tm.shape[0] - 1)])],
                     mon[jnp.stack([ic, ic + 1, jnp.minimum(ic + 2, tm.shape[0] - 1)]), 0])
    return (Tmax, tTmax), (dmin[idd], tdmin[idd]), (Smin, tSmin), (jnp.any(cross), tc)


@eqx.filter_jit
def solve_segments(model, y0, mode0, ts, rtol, atol, max_steps, max_segments, adjoint,
                   thrust_floor):
    t_end = ts[-1]
    n_seg = model.n_segments
    # steps end at the thrust profile's kinks (ThrustProfile.kinks; a smooth F(t) such as
    # the tow design's ThrustRamp has none): fewer steps, and the derivatives with respect
    # to the knots as accurate as the solution (rigid, 3 kinks in 150 s: 1.4e-9 off
    # instead of 9.3e-5; docs/performance.md, section "Spatial: current figures")
    # and where it crosses the thrust floor (ThrustProfile.crossings), so that every step
    # lies wholly on one side of it: the minimum tension while thrusting has a step end
    # at each end of a thrusting interval (a smooth F(t) has neither: no step ends imposed,
    # the floor resolved to the steps)
    profile = model.thrust_profile
    ctrl = _KnotPID(rtol=rtol, atol=atol)
    if hasattr(profile, "kinks") and hasattr(profile, "crossings"):
        step_ts = jnp.concatenate([profile.kinks(), profile.crossings(thrust_floor)])
        ctrl = dfx.ClipStepSizeController(ctrl, step_ts=step_ts)
    adjoint = dfx.ForwardMode() if adjoint == "forward" else dfx.RecursiveCheckpointAdjoint()
    term = dfx.ODETerm(model.vector_field)
    if n_seg:
        # one condition for all segments: the smallest mode-signed switching function;
        # it crosses zero downward when any segment changes between taut and slack.
        # Bisection on the step's dense output: with damping, g has a kink where the
        # stretch rate changes sign, on which Newton's method can cycle (it did: EA = 1e4,
        # c = 1000 N s, started slack, failed at t = 96.9 s); it stops when the bracket is
        # below 1e-9 s and |g| below 1e-9 N. flip=True: the condition decreases through the
        # root (and, in members of a vmapped batch where no event fired, diffrax hands the
        # root finder t_next - t, which has no sign change: no bracket check)
        switch = lambda t, y, args, **kw: jnp.min((2.0 * args - 1.0) * model.switching(*y))
        # the graze check: diffrax sees a condition at step ends only, and a slack segment
        # (free flight: long steps) can step over a brief contact whose two roots fall in
        # one step (it did: a 2.6 s contact, peak tension 0.01 N, inside a 3.5 s step of the
        # burn's coast: J 25 % off). Each slack segment's stretch rate s' crosses
        # -GRAZE_RATE just after each maximum of its stretch: the solve stops there, and a
        # stretch s > 0 at that stop means a contact was stepped over: the segment is re-run
        # to end at that stop, whose last step brackets the contact's start.
        graze = tuple(
            (lambda t, y, args, j=j, **kw:
             jnp.where(args[j] < 0.5, model.stretch(*y)[1][j] + GRAZE_RATE, 1.0))
            for j in range(n_seg))
        event = dfx.Event((switch, graze), _EventBisection(rtol=1e-14, atol=1e-9, flip=True),
                          direction=False)
    else:
        event = None

    def active(carry):
        t0, y, mode, done, nsteps, acc, retry = carry
        t0 = jnp.where(done, t_end, t0)
        stop = jnp.minimum(t_end, retry)  # a re-run segment ends (a step) at `retry`
        saveat = dfx.SaveAt(
            subs=[
                dfx.SubSaveAt(ts=jnp.clip(ts, t0, stop)),
                dfx.SubSaveAt(t1=True),
                dfx.SubSaveAt(t0=True, steps=True, fn=lambda t, y, m: _monitor(model, t, y, m)),
            ]
        )
        sol = dfx.diffeqsolve(
            term, dfx.Dopri8(), t0, stop, None, y, args=mode, saveat=saveat,
            stepsize_controller=ctrl, max_steps=max_steps, throw=False, event=event,
            adjoint=adjoint,
        )
        t1 = sol.ts[1][0]
        y1 = jax.tree.map(lambda a: a[0], sol.ys[1])
        ok = dfx.is_successful(sol.result) | dfx.is_event(sol.result)
        if n_seg:
            fired_switch, fired_graze = sol.event_mask
            fired_switch = fired_switch & ~done
            fired_graze = jnp.any(jnp.stack(fired_graze)) & ~done
            g1 = model.switching(*y1)
            missed = fired_graze & jnp.any((mode < 0.5) & (g1 > 0))
            rerun = missed & ~jnp.isfinite(retry)  # re-run once; after that, switch at t1
            flip = fired_switch | (missed & ~rerun)
            j = jnp.where(fired_switch, jnp.argmin(jnp.abs(g1)),
                          jnp.argmax(jnp.where(mode < 0.5, g1, -jnp.inf)))
            new_mode = jnp.where(flip, mode.at[j].set(1.0 - mode[j]), mode)
        else:
            rerun, new_mode = jnp.array(False), mode
        # save grid: the points inside [t0, t1] belong to this segment
        inside = (ts >= t0) & (ts <= t1) & ~done & ~rerun
        x_acc, xd_acc, mode_acc = acc
        x_acc = jnp.where(inside[:, None], sol.ys[0][0], x_acc)
        xd_acc = jnp.where(inside[:, None], sol.ys[0][1], xd_acc)
        mode_acc = jnp.where(inside[:, None], mode[None], mode_acc) if n_seg else mode_acc
        ext = _segment_extremes(model, sol.ts[2], sol.ys[2], t1, thrust_floor)
        (Tmax, tTmax), (dmin, tdmin), (Smin, tSmin), (crossed, tc) = ext
        empty = done | rerun  # no record: finished, or a re-run follows
        tc = jnp.where(crossed & ~empty, tc, jnp.inf)
        taut = mode[-1] > 0.5 if n_seg else jnp.array(True)
        nan = jnp.nan
        rec = (
            jnp.where(empty, nan, t0), jnp.where(empty, nan, t1), taut & ~empty,
            jnp.where(empty, nan, Tmax), jnp.where(empty, nan, tTmax),
            jnp.where(empty, nan, dmin), jnp.where(empty, nan, tdmin), tc,
            jnp.where(empty, jnp.inf, Smin), jnp.where(empty, nan, tSmin),
        )
        finished = done | (t1 >= t_end) | ~ok
        nsteps = nsteps + jnp.where(done, 0, sol.stats["num_steps"])
        # a re-run starts again from this segment's start and ends at t1
        keep = lambda new, old: jax.tree.map(lambda u, v: jnp.where(rerun, v, u), new, old)
        carry = (keep(t1, t0), keep(y1, y), new_mode, finished & ~rerun, nsteps,
                 (x_acc, xd_acc, mode_acc), jnp.where(rerun, t1, jnp.inf))
        return carry, (rec, ok | done)

    def skip(carry):  # after t_end: nothing to integrate (a real branch unless vmapped)
        nan, f = jnp.full((), jnp.nan), jnp.array(False)
        inf = jnp.full((), jnp.inf)
        return carry, ((nan, nan, f, nan, nan, nan, nan, inf, inf, nan), jnp.array(True))

    def segment(carry, _):
        return jax.lax.cond(carry[3], skip, active, carry)

    nx = y0[0].shape[0]
    nan_grid = jnp.full((ts.shape[0], nx), jnp.nan)
    acc0 = (nan_grid, nan_grid, jnp.ones((ts.shape[0], max(n_seg, 1))))
    carry0 = (ts[0], y0, mode0, jnp.array(False), jnp.zeros((), int), acc0,
              jnp.full((), jnp.inf))
    carry, (rec, oks) = jax.lax.scan(segment, carry0, None, length=max_segments)
    t_last, _, _, done, nsteps, (xs, xds, modes), _ = carry
    # the segments in order, the unused and re-run iterations' empty records last
    order = jnp.argsort(~jnp.isfinite(rec[0]), stable=True)
    rec = jax.tree.map(lambda a: a[order], rec)
    return rec, xs, xds, modes, done & jnp.all(oks) & (t_last >= t_end), nsteps


def _first_root(t, f):
    """Root in ``[t0, t1]`` of the parabola through three points with ``f0 > 0 >= f1``
    (the chord's root when the third point is not finite; points that are not finite are
    replaced first, so that the derivatives stay finite, as :func:`_hermite_extreme`)."""
    third = jnp.isfinite(f[2]) & jnp.isfinite(t[2])
    fin = jnp.isfinite(t) & jnp.isfinite(f)
    t, f = jnp.where(fin, t, jnp.arange(3.0)), jnp.where(fin, f, 0.0)
    d1 = (f[1] - f[0]) / jnp.where(t[1] != t[0], t[1] - t[0], 1.0)
    den = jnp.where(t[2] > t[1], t[2] - t[0], 1.0)
    c = jnp.where(t[2] > t[1], ((f[2] - f[1]) / jnp.where(t[2] > t[1], t[2] - t[1], 1.0) - d1) / den, 0.0)
    lin = t[0] - f[0] / jnp.where(d1 == 0, 1.0, d1)

    def body(_, lohi):
        lo, hi = lohi
        mid = 0.5 * (lo + hi)
        pos = f[0] + d1 * (mid - t[0]) + c * (mid - t[0]) * (mid - t[1]) > 0
        return jnp.where(pos, mid, lo), jnp.where(pos, hi, mid)

    lo, hi = jax.lax.fori_loop(0, 60, body, (t[0], t[1]))
    root = 0.5 * (lo + hi)
    return jnp.where(third, root, lin)
