"""Design of the slosh tow: tether length, thrust level and a smooth thrust ramp.

:class:`TowDesignProblem` minimises the debris oscillation subject to a minimum tension,
nominal or robust (a batch of fuel masses inside the loss), on the planar (``paper``,
``exact``) or the spatial elastic tow. See ``docs/design.md``.
"""

from ...tow import ThrustRamp as ThrustRamp
from ...tow import smooth_step as smooth_step
from ._problem import INITIAL_ANGLES as INITIAL_ANGLES
from ._problem import PAPER_CASE as PAPER_CASE
from ._problem import TOW_DESIGN_MODELS as TOW_DESIGN_MODELS
from ._problem import TOW_NAMES as TOW_NAMES
from ._problem import RampedTow as RampedTow
from ._problem import TowDesignProblem as TowDesignProblem
from ._problem import TowRun as TowRun
from ._problem import default_tow_box as default_tow_box
from ._problem import fuel_sample as fuel_sample
from ._problem import fuel_statistics as fuel_statistics
from ._problem import oscillation_measure as oscillation_measure
from ._problem import paper_tow_design as paper_tow_design
from ._problem import simulate_ramped as simulate_ramped
from ._problem import tow_report as tow_report
from ._problem import tow_start_design as tow_start_design
