"""Gradient-based design on top of the models (optax, augmented Lagrangian, autodiff).

One interface for every problem (:class:`AbstractDesignProblem`: a design vector in a
:class:`Box`, an objective and inequality constraints, optionally a forward-mode twin and
XLA options), one set of tools for all of them, and a subpackage per target:

- :mod:`tether_jax.design.tow`: tether length, thrust level and a smooth thrust ramp of the
  slosh tow, minimising the debris oscillation subject to a minimum tension; nominal and
  robust (Monte-Carlo over the fuel mass inside the loss).
- :mod:`tether_jax.design.deploy`: the scenario-1 deployment law (consistent with (23) by
  construction) or scenario 2's stage-1 tension T0 and brake fraction, minimising the
  post-deployment libration subject to a minimum tension on the two-body model, verified
  on the N-mass chain with bead insertion; or on that chain with drag, the bending in the
  objective (:func:`chain_deploy_report`).
- :mod:`tether_jax.design.burn`: the ``burn`` manoeuvre of the spatial elastic tow, a free
  few-knot thrust profile against the classical input shapers (step, Posicast, ZV, ZVD,
  multi-mode ZVD, bang-off-bang).

Every name of the three subpackages is also here. Shared machinery: :class:`Box` (bounds
by reparametrisation), :func:`soft_min`, :func:`optimise` (compiled value-and-Jacobian
plus a small optax step), :func:`check_gradient` and :func:`check_design_gradient`
(central finite differences), :func:`grid_search` (grid around an optimum, vmapped or
sequential), :func:`optimise_with_restarts` (restarted from a lower grid point),
:func:`polish` (BFGS with multiplier updates) and :func:`design_report`. Figures:
:mod:`tether_jax.design.plotting`. See ``docs/design.md``.
"""

from ._box import Box as Box
from ._box import soft_min as soft_min
from ._optimise import OptimisationResult as OptimisationResult
from ._optimise import check_design_gradient as check_design_gradient
from ._optimise import check_gradient as check_gradient
from ._optimise import optimise as optimise
from ._polish import polish as polish
from ._problem import AbstractDesignProblem as AbstractDesignProblem
from ._problem import Evaluation as Evaluation
from ._problem import evaluate_design as evaluate_design
from ._problem import evaluate_with_jacobian as evaluate_with_jacobian
from ._problem import objective_and_constraints as objective_and_constraints
from ._report import design_report as design_report
from ._search import grid_search as grid_search
from ._search import optimise_with_restarts as optimise_with_restarts
from .burn import ANGLE_SCALE as ANGLE_SCALE
from .burn import MAX_KNOTS as MAX_KNOTS
from .burn import MAX_SEGMENTS as MAX_SEGMENTS
from .burn import OBJECTIVE_DEFINITION as OBJECTIVE_DEFINITION
from .burn import SHAPER_NAMES as SHAPER_NAMES
from .burn import BurnDesignProblem as BurnDesignProblem
from .burn import BurnScenario as BurnScenario
from .burn import burn_end as burn_end
from .burn import burn_modes as burn_modes
from .burn import burn_objective as burn_objective
from .burn import burn_report as burn_report
from .burn import burn_setup as burn_setup
from .burn import cap_phase_ramps as cap_phase_ramps
from .burn import classical_profiles as classical_profiles
from .burn import closing_speed as closing_speed
from .burn import convolve as convolve
from .burn import design_burn as design_burn
from .burn import evaluate_profile as evaluate_profile
from .burn import free_box as free_box
from .burn import free_profile as free_profile
from .burn import free_start as free_start
from .burn import fuel_fill_sample as fuel_fill_sample
from .burn import pad_profile as pad_profile
from .burn import posicast as posicast
from .burn import refine_burn as refine_burn
from .burn import sample_statistics as sample_statistics
from .burn import shaped_profile as shaped_profile
from .burn import star_grid as star_grid
from .burn import start_candidates as start_candidates
from .burn import window_weights as window_weights
from .burn import zv as zv
from .burn import zvd as zvd
from .deploy import DEPLOY_NAMES as DEPLOY_NAMES
from .deploy import TENSION_NAMES as TENSION_NAMES
from .deploy import DeployDesignProblem as DeployDesignProblem
from .deploy import DeployRun as DeployRun
from .deploy import SmoothInflationChain as SmoothInflationChain
from .deploy import SmoothKinematicLaw as SmoothKinematicLaw
from .deploy import SmoothTensionLaw as SmoothTensionLaw
from .deploy import bending_measure as bending_measure
from .deploy import chain_deploy_report as chain_deploy_report
from .deploy import chain_metrics as chain_metrics
from .deploy import chain_problem as chain_problem
from .deploy import default_deploy_box as default_deploy_box
from .deploy import default_tension_box as default_tension_box
from .deploy import deploy_report as deploy_report
from .deploy import deployment_summary as deployment_summary
from .deploy import design_environment as design_environment
from .deploy import design_from_law as design_from_law
from .deploy import design_from_params as design_from_params
from .deploy import law_from_design as law_from_design
from .deploy import law_params as law_params
from .deploy import libration_measure as libration_measure
from .deploy import paper_deploy_design as paper_deploy_design
from .deploy import paper_tension_design as paper_tension_design
from .deploy import resimulate as resimulate
from .deploy import run_design as run_design
from .deploy import tension_design_from_law as tension_design_from_law
from .deploy import tension_law_from_design as tension_law_from_design
from .deploy import verify_deployment as verify_deployment
from .tow import INITIAL_ANGLES as INITIAL_ANGLES
from .tow import PAPER_CASE as PAPER_CASE
from .tow import TOW_DESIGN_MODELS as TOW_DESIGN_MODELS
from .tow import TOW_NAMES as TOW_NAMES
from .tow import RampedTow as RampedTow
from .tow import ThrustRamp as ThrustRamp
from .tow import TowDesignProblem as TowDesignProblem
from .tow import TowRun as TowRun
from .tow import default_tow_box as default_tow_box
from .tow import fuel_sample as fuel_sample
from .tow import fuel_statistics as fuel_statistics
from .tow import oscillation_measure as oscillation_measure
from .tow import paper_tow_design as paper_tow_design
from .tow import simulate_ramped as simulate_ramped
from .tow import smooth_step as smooth_step
from .tow import tow_report as tow_report
from .tow import tow_start_design as tow_start_design
