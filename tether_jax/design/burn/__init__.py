"""The ``burn`` manoeuvre of the spatial elastic tow: a free few-knot thrust profile
designed against the classical input shapers.

The objective (:func:`burn_objective`: the ringing left on a coast window after the
burn end, :func:`burn_end`, :func:`closing_speed`); :class:`BurnScenario` (the tow, the
delta-v, the uncertain fuel fill; the metrics of a run, :func:`evaluate_profile`,
:func:`sample_statistics`) and :class:`BurnDesignProblem` (the free profile, the burn
objective, the tension floor while thrusting, the coast distance floor); the starts
(:func:`start_candidates`), :func:`design_burn`, :func:`star_grid`, :func:`refine_burn`
(with :func:`~tether_jax.design.polish`, also here) and :func:`burn_report`; the classical
shapers (step, Posicast, ZV, ZVD, multi-mode ZVD, bang-off-bang) in
:func:`classical_profiles`. See ``docs/design.md``.
"""

from .._polish import polish as polish
from ._design import design_burn as design_burn
from ._design import refine_burn as refine_burn
from ._design import star_grid as star_grid
from ._objective import ANGLE_SCALE as ANGLE_SCALE
from ._objective import OBJECTIVE_DEFINITION as OBJECTIVE_DEFINITION
from ._objective import burn_end as burn_end
from ._objective import burn_objective as burn_objective
from ._objective import closing_speed as closing_speed
from ._objective import window_weights as window_weights
from ._problem import BurnDesignProblem as BurnDesignProblem
from ._problem import free_box as free_box
from ._problem import free_profile as free_profile
from ._report import burn_report as burn_report
from ._report import burn_setup as burn_setup
from ._scenario import MAX_KNOTS as MAX_KNOTS
from ._scenario import MAX_SEGMENTS as MAX_SEGMENTS
from ._scenario import BurnScenario as BurnScenario
from ._scenario import evaluate_profile as evaluate_profile
from ._scenario import fuel_fill_sample as fuel_fill_sample
from ._scenario import pad_profile as pad_profile
from ._scenario import sample_statistics as sample_statistics
from ._shapers import SHAPER_NAMES as SHAPER_NAMES
from ._shapers import burn_modes as burn_modes
from ._shapers import classical_profiles as classical_profiles
from ._shapers import convolve as convolve
from ._shapers import posicast as posicast
from ._shapers import shaped_profile as shaped_profile
from ._shapers import zv as zv
from ._shapers import zvd as zvd
from ._starts import cap_phase_ramps as cap_phase_ramps
from ._starts import free_start as free_start
from ._starts import start_candidates as start_candidates
