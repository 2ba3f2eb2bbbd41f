"""Massive-tether deployment (Sazonov 2006): N beads on weightless inextensible threads.

Models: the N-mass chain (24)-(26) with an O(N) tension solve (:class:`BeadChain`), whose
two-point case is the two-body model (15)-(17) (also written out in
:class:`TwoBodyTether`); deployment laws of scenarios 1, 2 and the family (14)/(21);
deployment with bead insertion (27)-(31) as one compiled program (:func:`deploy`);
diagnostics of Secs. 3-4 (:func:`chain_diagnostics`). See ``docs/deployment.md``.
"""

from ._chain import BeadChain as BeadChain
from ._chain import ChainConfig as ChainConfig
from ._chain import ChainState as ChainState
from ._chain import TetherEnvironment as TetherEnvironment
from ._chain import TetherSystem as TetherSystem
from ._deploy import ChainResult as ChainResult
from ._deploy import deploy as deploy
from ._deploy import insert_bead as insert_bead
from ._deploy import simulate_chain as simulate_chain
from ._diagnostics import Diagnostics as Diagnostics
from ._diagnostics import chain_diagnostics as chain_diagnostics
from ._initial import PAPER_EPOCH_UTC as PAPER_EPOCH_UTC
from ._initial import OrbitParams as OrbitParams
from ._initial import deployment_start as deployment_start
from ._initial import family_capsule as family_capsule
from ._initial import pushed_capsule as pushed_capsule
from ._initial import radial_chain as radial_chain
from ._laws import AbstractDeploymentLaw as AbstractDeploymentLaw
from ._laws import FamilyLaw as FamilyLaw
from ._laws import KinematicLaw as KinematicLaw
from ._laws import LawPhase as LawPhase
from ._laws import TensionLaw as TensionLaw
from ._laws import check_kinematic_consistency as check_kinematic_consistency
from ._scenarios import SCENARIOS as SCENARIOS
from ._scenarios import default_environment as default_environment
from ._scenarios import paper_deployed as paper_deployed
from ._scenarios import paper_deployment as paper_deployment
from ._scenarios import paper_law as paper_law
from ._tension import solve_tridiagonal as solve_tridiagonal
from ._two_body import TwoBodyTether as TwoBodyTether
