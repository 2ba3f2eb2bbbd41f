"""The ``burn`` manoeuvre of the spatial elastic tow: a free few-knot thrust profile
designed against the classical input shapers.

:class:`BurnScenario` (the tow, the delta-v, the uncertain fuel fill) and
:class:`BurnDesignProblem` (the burn objective, the tension floor while thrusting, the
coast distance floor); the starts, the star grid, :func:`design_burn`, :func:`refine_burn`
and :func:`burn_report`; the classical shapers (step, Posicast, ZV, ZVD, multi-mode ZVD,
bang-off-bang) in :func:`classical_profiles`. See ``docs/design.md``.
"""

from ._manoeuvre import ANGLE_SCALE as ANGLE_SCALE
from ._manoeuvre import MAX_KNOTS as MAX_KNOTS
from ._manoeuvre import MAX_SEGMENTS as MAX_SEGMENTS
from ._manoeuvre import OBJECTIVE_DEFINITION as OBJECTIVE_DEFINITION
from ._manoeuvre import BurnDesignProblem as BurnDesignProblem
from ._manoeuvre import BurnScenario as BurnScenario
from ._manoeuvre import burn_end as burn_end
from ._manoeuvre import burn_objective as burn_objective
from ._manoeuvre import burn_report as burn_report
from ._manoeuvre import burn_setup as burn_setup
from ._manoeuvre import cap_phase_ramps as cap_phase_ramps
from ._manoeuvre import closing_speed as closing_speed
from ._manoeuvre import design_burn as design_burn
from ._manoeuvre import evaluate_profile as evaluate_profile
from ._manoeuvre import free_box as free_box
from ._manoeuvre import free_profile as free_profile
from ._manoeuvre import free_start as free_start
from ._manoeuvre import fuel_fill_sample as fuel_fill_sample
from ._manoeuvre import pad_profile as pad_profile
from ._manoeuvre import polish as polish
from ._manoeuvre import refine_burn as refine_burn
from ._manoeuvre import sample_statistics as sample_statistics
from ._manoeuvre import star_grid as star_grid
from ._manoeuvre import start_candidates as start_candidates
from ._manoeuvre import window_weights as window_weights
from ._shapers import SHAPER_NAMES as SHAPER_NAMES
from ._shapers import burn_modes as burn_modes
from ._shapers import classical_profiles as classical_profiles
from ._shapers import convolve as convolve
from ._shapers import posicast as posicast
from ._shapers import shaped_profile as shaped_profile
from ._shapers import zv as zv
from ._shapers import zvd as zvd
