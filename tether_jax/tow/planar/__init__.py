"""The planar slosh tow (Aslanov & Yudintsev): motion in the orbital plane.

Generalised coordinates ``q = (theta, alpha, phi)``; the ``paper``, ``exact`` and
``orbit`` models from Lagrangians by autodiff (lean generated fields for the solves),
stationary solutions, linearisation, natural frequencies, the paper's printed formulas,
and :func:`simulate`. See ``docs/tow.md``.
"""

from ._analysis import Linearisation as Linearisation
from ._analysis import critical_length as critical_length
from ._analysis import equilibria as equilibria
from ._analysis import equilibrium_branch as equilibrium_branch
from ._analysis import generalised_forces as generalised_forces
from ._analysis import linearise as linearise
from ._analysis import natural_frequencies as natural_frequencies
from ._analysis import omega_squared as omega_squared
from ._models import MODELS as MODELS
from ._models import AbstractTowModel as AbstractTowModel
from ._models import ExactTow as ExactTow
from ._models import OrbitTow as OrbitTow
from ._models import PaperTow as PaperTow
from ._models import make_model as make_model
from ._models import relative_positions as relative_positions
from ._printed import approximate_critical_length as approximate_critical_length
from ._printed import approximate_stationary_alpha as approximate_stationary_alpha
from ._printed import approximation_coefficients as approximation_coefficients
from ._printed import printed_matrices as printed_matrices
from ._simulate import MODEL_NAMES as MODEL_NAMES
from ._simulate import TowResult as TowResult
from ._simulate import linear_response as linear_response
from ._simulate import simulate as simulate
