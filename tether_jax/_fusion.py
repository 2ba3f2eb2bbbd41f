"""A fusion barrier for XLA on CPU: a shared value computed once, not once per fusion.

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

from collections.abc import Callable

import jax


def division_barrier(s) -> Callable | None:
    """``x -> x / one``, ``one = 1 + 0 s`` with ``s`` a runtime scalar, on CPU; ``None`` (no
    barrier) on other backends, whose fusion does not duplicate work this way."""
    if jax.default_backend() != "cpu":
        return None
    one = 1.0 + 0.0 * s
    return lambda x: x / one
