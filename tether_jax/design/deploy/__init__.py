"""Design of the massive-tether deployment: the scenario-1 law or scenario 2's tension law.

:class:`DeployDesignProblem` minimises the post-deployment libration subject to a minimum
tension on the two-body model, verified on the N-mass chain with bead insertion
(:func:`verify_deployment`); or on that chain with drag, the bending in the objective
(:func:`chain_deploy_report`). The smooth laws and their design vectors in ``_laws``,
the reports in ``_report``. See ``docs/design.md``.
"""

from ._laws import DEPLOY_NAMES as DEPLOY_NAMES
from ._laws import SCENARIOS as SCENARIOS
from ._laws import TENSION_NAMES as TENSION_NAMES
from ._laws import SmoothKinematicLaw as SmoothKinematicLaw
from ._laws import SmoothTensionLaw as SmoothTensionLaw
from ._laws import default_deploy_box as default_deploy_box
from ._laws import default_tension_box as default_tension_box
from ._laws import design_from_law as design_from_law
from ._laws import law_from_design as law_from_design
from ._laws import paper_deploy_design as paper_deploy_design
from ._laws import paper_tension_design as paper_tension_design
from ._laws import tension_design_from_law as tension_design_from_law
from ._laws import tension_law_from_design as tension_law_from_design
from ._problem import DeployDesignProblem as DeployDesignProblem
from ._problem import DeployRun as DeployRun
from ._problem import SmoothInflationChain as SmoothInflationChain
from ._problem import bending_measure as bending_measure
from ._problem import deployment_summary as deployment_summary
from ._problem import design_environment as design_environment
from ._problem import libration_measure as libration_measure
from ._problem import run_design as run_design
from ._problem import verify_deployment as verify_deployment
from ._report import chain_deploy_report as chain_deploy_report
from ._report import chain_metrics as chain_metrics
from ._report import chain_problem as chain_problem
from ._report import deploy_report as deploy_report
from ._report import design_from_params as design_from_params
from ._report import law_params as law_params
from ._report import resimulate as resimulate
