"""XLA compiler options per program: the spatial tow's programs compile with XLA's classic
CPU emitters.

XLA's CPU fusion emitters (MLIR-based, the default) are slow to compile the spatial tow's
solve (its KKT system, events and segment loop); the classic emitters compile it faster
and run it as fast (docs/performance.md: one solve 4.67 -> 3.36 s to compile, 54.5 / 53.3
ms to run; the burn design's forward-mode Jacobian, first call 26.3-33.4 -> 23.2-26.1 s,
103-108 -> 83-93 ms to run). Not for the planar tow, whose solve they run 1.8x slower: the
options are per program, never process-wide.

JAX takes compiler options for a top-level ``jit`` only: under a caller's trace (``jit``,
``vmap``, ``grad``) the plain program is used, and the caller passes the options to its
own ``jax.jit``. Only XLA's CPU compiler reads this option (untested on a GPU).
"""

import functools

import equinox as eqx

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
