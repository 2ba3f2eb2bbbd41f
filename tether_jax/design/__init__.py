"""Gradient-based design on top of the models (optax, augmented Lagrangian, autodiff).

- :mod:`tether_jax.design.tow`: tether length, thrust level and a smooth thrust ramp of the
  slosh tow, minimising the debris oscillation subject to a minimum tension; nominal and
  robust (Monte-Carlo over the fuel mass inside the loss).
- :mod:`tether_jax.design.deploy`: the scenario-1 deployment law (consistent with (23) by
  construction) or scenario 2's stage-1 tension T0 and brake fraction, minimising the
  post-deployment libration subject to a minimum tension on the two-body model, verified
  on the N-mass chain with bead insertion; or on that chain with drag, the bending in the
  objective (:func:`chain_deploy_report`). Laws in ``_deploy_laws``, reports in
  ``_deploy_report``.

- :mod:`tether_jax.design.manoeuvre` and :mod:`tether_jax.design.shapers`: the ``burn``
  manoeuvre of the spatial elastic tow, a free few-knot thrust profile against the
  classical input shapers (step, Posicast, ZV, ZVD, multi-mode ZVD, bang-off-bang).

Shared machinery: :class:`Box` (bounds by reparametrisation), :func:`soft_min`,
:func:`optimise` (compiled value-and-Jacobian plus a small optax step),
:func:`check_gradient` and :func:`check_design_gradient` (central finite differences),
:func:`grid_search` (grid around an optimum, vmapped or sequential),
:func:`optimise_with_restarts` (restarted from a lower grid point) and
:func:`design_report`. See ``docs/design.md``.
"""

from ._optim import Box as Box
from ._optim import Evaluation as Evaluation
from ._optim import OptimisationResult as OptimisationResult
from ._optim import check_design_gradient as check_design_gradient
from ._optim import check_gradient as check_gradient
from ._optim import design_report as design_report
from ._optim import evaluate_design as evaluate_design
from ._optim import evaluate_with_jacobian as evaluate_with_jacobian
from ._optim import grid_search as grid_search
from ._optim import objective_and_constraints as objective_and_constraints
from ._optim import optimise as optimise
from ._optim import optimise_with_restarts as optimise_with_restarts
from ._optim import soft_min as soft_min
from ._deploy_laws import DEPLOY_NAMES as DEPLOY_NAMES
from ._deploy_laws import TENSION_NAMES as TENSION_NAMES
from ._deploy_laws import SmoothKinematicLaw as SmoothKinematicLaw
from ._deploy_laws import SmoothTensionLaw as SmoothTensionLaw
from ._deploy_laws import default_deploy_box as default_deploy_box
from ._deploy_laws import default_tension_box as default_tension_box
from ._deploy_laws import design_from_law as design_from_law
from ._deploy_laws import law_from_design as law_from_design
from ._deploy_laws import paper_deploy_design as paper_deploy_design
from ._deploy_laws import paper_tension_design as paper_tension_design
from ._deploy_laws import tension_design_from_law as tension_design_from_law
from ._deploy_laws import tension_law_from_design as tension_law_from_design
from ._deploy_report import chain_deploy_report as chain_deploy_report
from ._deploy_report import chain_metrics as chain_metrics
from ._deploy_report import chain_problem as chain_problem
from ._deploy_report import deploy_report as deploy_report
from ._deploy_report import design_from_params as design_from_params
from ._deploy_report import law_params as law_params
from ._deploy_report import resimulate as resimulate
from .deploy import DeployDesignProblem as DeployDesignProblem
from .deploy import DeployRun as DeployRun
from .deploy import SmoothInflationChain as SmoothInflationChain
from .deploy import bending_measure as bending_measure
from .deploy import deployment_summary as deployment_summary
from .deploy import libration_measure as libration_measure
from .deploy import verify_deployment as verify_deployment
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
