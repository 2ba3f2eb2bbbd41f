"""Mechanics shared by every model: Lagrangian mechanics by autodiff, and its symbolic twin.

- The functions here differentiate a JAX Lagrangian ``L(q, qd)`` (and a non-potential
  force ``Q(q, qd)``) at every call: mass matrix, accelerations, Jacobi integral,
  linearisation, the constraint force that holds one coordinate fixed.
- :mod:`tether_jax.mechanics.derive` derives the same equations once with SymPy and emits
  them as lean scalar JAX code (needs SymPy; only the generators of the models' lean
  fields use it).
"""

from . import _derive as derive  # noqa: F401  (a namespace: the SymPy code generation)
from ._lagrangian import Force as Force
from ._lagrangian import Lagrangian as Lagrangian
from ._lagrangian import accelerations as accelerations
from ._lagrangian import constraint_force as constraint_force
from ._lagrangian import energy as energy
from ._lagrangian import generalised_force_residual as generalised_force_residual
from ._lagrangian import linearise as linearise
from ._lagrangian import mass_matrix as mass_matrix
from ._lagrangian import spd_solve as spd_solve
