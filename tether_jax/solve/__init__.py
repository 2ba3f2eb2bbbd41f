"""The diffrax wrapper of the models with a fixed save grid, and its adjoints.

:func:`integrate` fixes the solver family (adaptive, high order), the error control, the
save grid, the progress meter and the ``throw``/``success`` convention, and returns an
:class:`ODESolution` pytree; the planar tow, the bead chain and the sweeps' oscillator
run through it. The spatial tow calls :func:`diffrax.diffeqsolve` itself: its solve runs
in taut/slack segments with events (:mod:`tether_jax.tow.spatial`).

:class:`ReplayAdjoint` is a reverse-mode adjoint that replays the forward steps;
:class:`UnrolledERK` is diffrax's explicit Runge-Kutta with unrolled stages, for vmapped
batches.
"""

from ._integrate import ODESolution as ODESolution
from ._integrate import SOLVERS as SOLVERS
from ._integrate import integrate as integrate
from ._replay_adjoint import ReplayAdjoint as ReplayAdjoint
from ._unrolled_rk import UnrolledERK as UnrolledERK
