"""Lagrangian mechanics by autodiff: the names of :mod:`tether_jax.mechanics`, importable
from here as well."""

from .mechanics import accelerations as accelerations
from .mechanics import constraint_force as constraint_force
from .mechanics import energy as energy
from .mechanics import generalised_force_residual as generalised_force_residual
from .mechanics import linearise as linearise
from .mechanics import mass_matrix as mass_matrix
from .mechanics import spd_solve as spd_solve
