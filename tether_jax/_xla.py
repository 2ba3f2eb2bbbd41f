"""XLA-level tools shared by the models' programs: per-program compiler options and a
fusion barrier.

**Compiler options per program** (:func:`options_jit`): the spatial tow's programs
compile with XLA's classic CPU emitters.

XLA's CPU fusion emitters (MLIR-based, the default) are slow to compile the spatial tow's
solve (its KKT system, events and segment loop); the classic emitters compile it faster
and run it as fast (docs/performance.md: one solve 4.67 -> 3.36 s to compile, 54.5 / 53.3
ms to run; the burn design's forward-mode Jacobian, first call 26.3-33.4 -> 23.2-26.1 s,
103-108 -> 83-93 ms to run). Not for the planar tow, whose solve they run 1.8x slower: the
options are per program, never process-wide.

JAX takes compiler options for a top-level ``jit`` only: under a caller's trace (``jit``,
``vmap``, ``grad``) the plain program is used, and the caller passes the options to its
own ``jax.jit``. Only XLA's CPU compiler reads this option (untested on a GPU).

**A fusion barrier for XLA on CPU** (:func:`division_barrier`): a shared value computed
once, not once per fusion.

XLA on CPU fuses each output of an elementwise computation separately and duplicates
the cheap operations they share into every fusion that needs them (it does not duplicate
an "expensive" operation: a division, a transcendental). Our vector fields and their
pullbacks are long chains of scalar operations, so this can multiply the work:

- the slosh tow's lean field, vmapped, ran ~3.5x its operations (2362 HLO operations,
  its 6 sines/cosines 7 times; 1538 with the barrier, ~2.5x less time per member);
- in the replay adjoint's stage loop, the update of the 13 stages' cotangents by the
  stage's pullback ``fbar += h A[i] zbar_i`` recomputed the tail of the pullback in each
  of its 78 entries: 0.67 us per stage against 0.40 us with the barrier on ``zbar_i``.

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
