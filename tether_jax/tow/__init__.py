"""The slosh tow: a tug towing a rigid debris with a fuel-filled cavity on a tether.

Model of Aslanov & Yudintsev ("Tethered towing of a space debris object with a
fluid-filled cavity"): planar motion in the orbital frame, generalised coordinates
``q = (theta, alpha, phi)``; equations of motion from Lagrangians by autodiff.
"""

from .analysis import Linearisation as Linearisation
from .analysis import critical_length as critical_length
from .analysis import equilibria as equilibria
from .analysis import equilibrium_branch as equilibrium_branch
from .analysis import generalised_forces as generalised_forces
from .analysis import linearise as linearise
from .analysis import natural_frequencies as natural_frequencies
from .analysis import omega_squared as omega_squared
from .models import AbstractTowModel as AbstractTowModel
from .models import ExactTow as ExactTow
from .models import OrbitTow as OrbitTow
from .models import PaperTow as PaperTow
from .models import make_model as make_model
from .models import relative_positions as relative_positions
from .params import TowParams as TowParams
from .printed import approximate_critical_length as approximate_critical_length
from .printed import approximate_stationary_alpha as approximate_stationary_alpha
from .printed import printed_matrices as printed_matrices
from .simulate import MODEL_NAMES as MODEL_NAMES
from .simulate import TowResult as TowResult
from .simulate import linear_response as linear_response
from .simulate import simulate as simulate
from .spatial import SpatialTow as SpatialTow
from .spatial import SpatialTowResult as SpatialTowResult
from .spatial import TetherLine as TetherLine
from .spatial import simulate_spatial as simulate_spatial
