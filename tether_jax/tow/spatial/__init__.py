"""The spatial slosh tow: 3-D attitude, spherical fuel pendulum, rigid/elastic/bead tether.

:class:`SpatialTow` (the model, equations of motion by autodiff with a lean generated
twin), :func:`simulate_spatial` (taut/slack segments with located switches, extremes
located on the continuous solution), and the linearisation about the towing equilibrium
(:func:`spatial_linearise`, :func:`spatial_frequencies`). See ``docs/spatial_tow.md``.
"""

from ._analysis import MODE_LABELS as MODE_LABELS
from ._analysis import SpatialLinearisation as SpatialLinearisation
from ._analysis import mode_labels as mode_labels
from ._analysis import spatial_frequencies as spatial_frequencies
from ._analysis import spatial_linearise as spatial_linearise
from ._model import ADJOINTS as ADJOINTS
from ._model import BAUMGARTE_RATE as BAUMGARTE_RATE
from ._model import GRAVITIES as GRAVITIES
from ._model import LINE_BOUNDS as LINE_BOUNDS
from ._model import TETHERS as TETHERS
from ._model import SpatialTow as SpatialTow
from ._model import TetherLine as TetherLine
from ._model import quaternion_matrix as quaternion_matrix
from ._segments import GRAZE_RATE as GRAZE_RATE
from ._simulate import COMPILER_OPTIONS as COMPILER_OPTIONS
from ._simulate import SpatialTowResult as SpatialTowResult
from ._simulate import simulate_spatial as simulate_spatial
