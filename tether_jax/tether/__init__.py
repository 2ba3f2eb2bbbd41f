"""Massive-tether deployment (Sazonov 2006): N beads on weightless inextensible threads.

Models: the N-mass chain (24)-(26) with an O(N) tension solve (:class:`BeadChain`), whose
two-point case is the two-body model (15)-(17) (also written out in
:class:`TwoBodyTether`); deployment laws of scenarios 1, 2 and the family (14)/(21);
deployment with bead insertion (27)-(31) as one compiled program (:func:`deploy`);
diagnostics of Secs. 3-4 (:func:`chain_diagnostics`). See ``docs/deployment.md``.
"""

from ._chain import (
    BeadChain as BeadChain,
    ChainConfig as ChainConfig,
    ChainState as ChainState,
    TetherEnvironment as TetherEnvironment,
    TetherSystem as TetherSystem,
)
from ._deploy import (
    ChainResult as ChainResult,
    deploy as deploy,
    insert_bead as insert_bead,
    simulate_chain as simulate_chain,
)
from ._diagnostics import chain_diagnostics as chain_diagnostics, Diagnostics as Diagnostics
from ._initial import (
    deployment_start as deployment_start,
    family_capsule as family_capsule,
    OrbitParams as OrbitParams,
    PAPER_EPOCH_UTC as PAPER_EPOCH_UTC,
    pushed_capsule as pushed_capsule,
    radial_chain as radial_chain,
)
from ._laws import (
    AbstractDeploymentLaw as AbstractDeploymentLaw,
    check_kinematic_consistency as check_kinematic_consistency,
    FamilyLaw as FamilyLaw,
    KinematicLaw as KinematicLaw,
    LawPhase as LawPhase,
    TensionLaw as TensionLaw,
)
from ._scenarios import (
    default_environment as default_environment,
    paper_deployed as paper_deployed,
    paper_deployment as paper_deployment,
    paper_law as paper_law,
    SCENARIOS as SCENARIOS,
)
from ._tension import solve_tridiagonal as solve_tridiagonal
from ._two_body import TwoBodyTether as TwoBodyTether
