"""XLA-level tools shared by the models' programs: per-program compiler options and a
fusion barrier.

**Compiler options per program** (:func:`options_jit`): the spatial tow's programs
compile with XLA's classic CPU emitters.

XLA's CPU fusion emitters (MLIR-based, the default) are slow to compile the spatial tow's
solve (its KKT system, events and segment loop); the classic emitters compile it faster
and run it as fast, also in the burn design's programs. Not for the planar tow, whose
solve they run slower: the options are per program, never process-wide
(docs/performance.md, section "Compiler options per program").

JAX takes compiler options for a top-level ``jit`` only: under a caller's trace (``jit``,
``vmap``, ``grad``) the plain program is used, and the caller passes the options to its
own ``jax.jit``. Only XLA's CPU compiler reads this option (untested on a GPU).

**A fusion barrier for XLA on CPU** (:func:`division_barrier`): a shared value computed
once, not once per fusion.

XLA on CPU fuses each output of an elementwise computation separately and duplicates
the cheap operations they share into every fusion that needs them (it does not duplicate
an "expensive" operation: a division, a transcendental). Our vector fields and their
pullbacks are long chains of scalar operations, so this can multiply the work:

- the slosh tow's lean field, vmapped, recomputes its shared work (its sines and cosines
  among it) in the fusion of each output; with the barrier on its shared values
  (``MARK_SHARED`` in :mod:`tether_jax.tow.planar._generate`) they are computed once;
- in the replay adjoint's stage loop, the update of the 13 stages' cotangents by the
  stage's pullback ``fbar += h A[i] zbar_i`` recomputes the tail of the pullback in each
  of its 78 entries unless the barrier is on ``zbar_i``.

Figures: docs/performance.md, section "Fusion barrier".

The barrier divides by a runtime one (``1 + 0 s`` with ``s`` a runtime scalar, which XLA
cannot fold): ``x / one == x``, so the formulas are unchanged and results agree to rounding
(XLA contracts operations differently across fusions).
"""

import functools
from collections.abc import Callable

import equinox as eqx
import jax

CLASSIC_EMITTERS = {"xla_cpu_use_fusion_emitters": False}


def top_level() -> bool:
    """Whether no JAX transformation is tracing (JAX's own test for compiler options)."""
    from jax._src import core  # no public equivalent

    return core.trace_state_clean()


def options_jit(fn):
    """``eqx.filter_jit(fn)``, compiled with :data:`CLASSIC_EMITTERS` when the first
    argument asks for them (its ``compiler_options`` attribute is that dict: the spatial
    design problems and scenarios) and the call is at the top level."""
    plain = eqx.filter_jit(fn)
    tuned = eqx.filter_jit(fn, compiler_options=CLASSIC_EMITTERS)

    @functools.wraps(fn)
    def call(first, *args, **kwargs):
        classic = getattr(first, "compiler_options", None) == CLASSIC_EMITTERS
        return (tuned if classic and top_level() else plain)(first, *args, **kwargs)

    return call


def division_barrier(s) -> Callable | None:
    """``x -> x / one``, ``one = 1 + 0 s`` with ``s`` a runtime scalar, on CPU; ``None`` (no
    barrier) on other backends, whose fusion does not duplicate work this way."""
    if jax.default_backend() != "cpu":
        return None
    one = 1.0 + 0.0 * s
    return lambda x: x / one
