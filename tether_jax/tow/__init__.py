"""The slosh tow: a tug towing a rigid debris with a fuel-filled cavity on a tether.

Model of Aslanov & Yudintsev ("Tethered towing of a space debris object with a
fluid-filled cavity"), equations of motion from Lagrangians by autodiff, in two
geometries that share the parameters (:class:`TowParams`) and the thrust
(:class:`ThrustProfile`, :class:`ThrustRamp`):

- :mod:`tether_jax.tow.planar`: motion in the orbital plane, ``q = (theta, alpha, phi)``;
  every name of it is also here;
- :mod:`tether_jax.tow.spatial`: 3-D attitude, spherical fuel pendulum, rigid / elastic /
  bead tether through slack and snap; its main names are also here.

Figures: :mod:`tether_jax.tow.plotting` (matplotlib).
"""

from ._params import PARAM_BOUNDS as PARAM_BOUNDS
from ._params import PARAM_NAMES as PARAM_NAMES
from ._params import TowParams as TowParams
from ._params import check_param as check_param
from ._thrust import ThrustProfile as ThrustProfile
from ._thrust import ThrustRamp as ThrustRamp
from ._thrust import smooth_step as smooth_step
from .planar import MODEL_NAMES as MODEL_NAMES
from .planar import AbstractTowModel as AbstractTowModel
from .planar import ExactTow as ExactTow
from .planar import Linearisation as Linearisation
from .planar import OrbitTow as OrbitTow
from .planar import PaperTow as PaperTow
from .planar import TowResult as TowResult
from .planar import approximate_critical_length as approximate_critical_length
from .planar import approximate_stationary_alpha as approximate_stationary_alpha
from .planar import approximation_coefficients as approximation_coefficients
from .planar import critical_length as critical_length
from .planar import equilibria as equilibria
from .planar import equilibrium_branch as equilibrium_branch
from .planar import generalised_forces as generalised_forces
from .planar import linear_response as linear_response
from .planar import linearise as linearise
from .planar import make_model as make_model
from .planar import natural_frequencies as natural_frequencies
from .planar import omega_squared as omega_squared
from .planar import printed_matrices as printed_matrices
from .planar import relative_positions as relative_positions
from .planar import simulate as simulate
from .spatial import SpatialTow as SpatialTow
from .spatial import SpatialTowResult as SpatialTowResult
from .spatial import TetherLine as TetherLine
from .spatial import simulate_spatial as simulate_spatial
from .spatial import spatial_frequencies as spatial_frequencies
