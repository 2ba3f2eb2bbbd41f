"""The slosh tow: a tug towing a rigid debris with a fuel-filled cavity on a tether.

Model of Aslanov & Yudintsev ("Tethered towing of a space debris object with a
fluid-filled cavity"): planar motion in the orbital frame, generalised coordinates
``q = (theta, alpha, phi)``; equations of motion from Lagrangians by autodiff.
"""

from .analysis import (
    critical_length as critical_length,
    equilibrium_branch as equilibrium_branch,
    equilibria as equilibria,
    generalised_forces as generalised_forces,
    linearise as linearise,
    Linearisation as Linearisation,
    natural_frequencies as natural_frequencies,
    omega_squared as omega_squared,
)
from .models import (
    AbstractTowModel as AbstractTowModel,
    ExactTow as ExactTow,
    make_model as make_model,
    OrbitTow as OrbitTow,
    PaperTow as PaperTow,
    relative_positions as relative_positions,
)
from .params import TowParams as TowParams
from .printed import (
    approximate_critical_length as approximate_critical_length,
    approximate_stationary_alpha as approximate_stationary_alpha,
    printed_matrices as printed_matrices,
)
from .simulate import (
    linear_response as linear_response,
    MODEL_NAMES as MODEL_NAMES,
    simulate as simulate,
    TowResult as TowResult,
)
