"""An explicit FSAL Runge-Kutta scheme of diffrax with its stages in straight-line code.

diffrax's :class:`~diffrax.AbstractERK` runs the stages in a loop over a ``(stages, ...)``
buffer of stage derivatives: every stage copies and re-selects the whole buffer, so a
step moves ``O(stages^2 x state)`` memory. For one small state it stays in cache; under
``jax.vmap`` the buffer is ``(members, stages, ...)`` and that traffic dominates: the
vmapped deployed chain spends more time per member-step outside its vector field than in
it (docs/performance.md, section "Chain: where the time goes"). Here the stages are
unrolled (the tableau's zeros skipped at trace time) and each evaluation of the vector
field sits in its own ``lax.cond`` branch, which XLA keeps as a fusion boundary --
without it XLA fuses across the unrolled stages and duplicates the field's work.

The price is compile time: XLA compiles the vector field once per stage. JAX traces and
lowers it once (the stages call one jitted function, :func:`_vf`), which shortens tracing
and lowering, not XLA's compilation (docs/performance.md, section "Compile: planar tow
and chain"). Use it for vmapped batches, where it pays; with XLA's CPU loops in one
kernel (:mod:`tether_jax._config`) a single solve is faster with the looped Dopri8, and
the chain's batch runs faster one member at a time per core with the looped one
(docs/performance.md, sections "Tow: current figures" and "Chain: current figures").
"""

from typing import ClassVar

import diffrax as dfx
import equinox as eqx
import equinox.internal as eqxi
import jax
import jax.numpy as jnp


@eqx.filter_jit
def _vf(terms, t, y, args):
    """``terms.vf(t, y, args)``, traced once for all the stages of a step."""
    return terms.vf(t, y, args)


class UnrolledERK(dfx.AbstractAdaptiveSolver):
    """diffrax's FSAL explicit Runge-Kutta scheme ``base`` with unrolled stages.

    Same tableau, error estimate and dense interpolation as ``base`` (results agree to
    rounding; a step sequence may differ where the controller's decision is that close).
    ODE terms only.

    Attributes:
        base: an FSAL, SSAL explicit scheme, e.g. ``diffrax.Dopri8()`` or ``Tsit5()``.

    Example:
        >>> import diffrax as dfx, jax.numpy as jnp
        >>> sol = dfx.diffeqsolve(dfx.ODETerm(lambda t, y, a: -y), UnrolledERK(dfx.Dopri8()),
        ...                       0.0, 1.0, 0.1, jnp.ones(2))
        >>> round(float(sol.ys[-1, 0]), 10)
        0.3678794412
    """

    base: dfx.AbstractERK = eqx.field(static=True)
    term_structure: ClassVar = dfx.AbstractTerm

    def __check_init__(self):
        tab = getattr(self.base, "tableau", None)
        if tab is None or not (tab.fsal and tab.ssal) or tab.a_diagonal is not None:
            raise ValueError(
                "`base` must be an explicit FSAL/SSAL diffrax Runge-Kutta scheme "
                f"(e.g. diffrax.Dopri8()), got {self.base!r}."
            )

    @property
    def interpolation_cls(self):
        return self.base.interpolation_cls

    def order(self, terms):
        return self.base.order(terms)

    def error_order(self, terms):
        return self.base.error_order(terms)

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)

    def init(self, terms, t0, t1, y0, args):
        return terms.vf(t0, y0, args)  # FSAL: the derivative at the start of the step

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        tab = self.base.tableau
        f0 = solver_state
        if made_jump is not False:  # after a jump the stored derivative is stale
            f0 = jax.lax.cond(
                eqxi.unvmap_any(made_jump), lambda: terms.vf(t0, y0, args), lambda: f0
            )
        dt = terms.contr(t0, t1)
        # a runtime predicate, so that the branches are not folded away (see module doc)
        go = eqxi.unvmap_any(jnp.isfinite(t1 - t0))
        ks = [terms.prod(f0, dt)]
        for c, row in zip(tab.c, tab.a_lower):
            yi = _combine(y0, row, ks)
            ti = t0 + float(c) * (t1 - t0)
            fi = jax.lax.cond(
                go,
                lambda y, ti=ti: _vf(terms, ti, y, args),
                lambda y: jax.tree.map(jnp.zeros_like, y),
                yi,
            )
            ks.append(terms.prod(fi, dt))
        y1 = yi  # SSAL: the last stage is evaluated at the solution
        y_error = _combine(None, tab.b_error, ks)
        k = jax.tree.map(lambda *x: jnp.stack(x), *ks)
        return y1, y_error, dict(y0=y0, y1=y1, k=k), fi, dfx.RESULTS.successful


def _combine(y0, coeffs, ks):
    """``y0 + sum_i coeffs[i] ks[i]`` leaf by leaf, the zero coefficients skipped."""
    terms = [(float(a), k) for a, k in zip(coeffs, ks) if a != 0.0]

    def leaf(y, *kk):
        acc = y
        for (a, _), kl in zip(terms, kk):
            acc = a * kl if acc is None else acc + a * kl
        return acc

    if y0 is None:
        return jax.tree.map(lambda *kk: leaf(None, *kk), *[k for _, k in terms])
    return jax.tree.map(leaf, y0, *[k for _, k in terms])
