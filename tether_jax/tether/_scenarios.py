"""The paper's set-ups: deployed chain (Secs. 3-4), scenarios 1 and 2 and the family (14)."""

import dataclasses

import jax
import jax.numpy as jnp

from ..environment import MU_EARTH, WGS84_A
from ._chain import BeadChain, ChainState, TetherEnvironment, TetherSystem
from ._initial import (
    OrbitParams,
    deployment_start,
    family_capsule,
    pushed_capsule,
    radial_chain,
)
from ._laws import AbstractDeploymentLaw, FamilyLaw, KinematicLaw, TensionLaw

SCENARIOS = ("1", "2", "family")
"""Deployment scenarios of :func:`paper_deployment` / :func:`paper_law`: ``"1"`` kinematic
law, ``"2"`` stage 1 at prescribed tension, ``"family"`` the family of solutions (14)."""


def _mu_radius(environment: TetherEnvironment):
    g = environment.gravity
    mu = getattr(g, "mu", MU_EARTH)
    radius = getattr(g, "radius", WGS84_A)
    return mu, radius


def default_environment(
    orbit: OrbitParams | None = None, gravity=None, atmosphere=None
) -> TetherEnvironment:
    """A :class:`TetherEnvironment` at the orbit's epoch (point-mass gravity, no air
    unless given)."""
    orbit = OrbitParams() if orbit is None else orbit
    kw = {} if gravity is None else {"gravity": gravity}
    return TetherEnvironment(atmosphere=atmosphere, epoch_j2000=orbit.epoch_j2000, **kw)


def paper_law(scenario: str, *, mean_motion=None, **overrides) -> AbstractDeploymentLaw:
    """The law of scenario ``"1"`` (:class:`KinematicLaw`), ``"2"`` (:class:`TensionLaw`)
    or ``"family"`` (:class:`FamilyLaw`), paper values unless overridden.

    Raises:
        ValueError: unknown scenario, or a law that violates (23).
    """
    if scenario == "1":
        return KinematicLaw(**overrides)
    if scenario == "2":
        return TensionLaw(**overrides)
    if scenario == "family":
        mm = OrbitParams().mean_motion() if mean_motion is None else mean_motion
        return FamilyLaw(mean_motion=mm, **overrides)
    raise ValueError(f"`scenario` must be one of {SCENARIOS}, got {scenario!r}.")


def paper_deployment(
    scenario: str = "1",
    n_max: int = 2,
    *,
    system: TetherSystem | None = None,
    orbit: OrbitParams | None = None,
    environment: TetherEnvironment | None = None,
    law: AbstractDeploymentLaw | None = None,
    alpha_deg=120.0,
    baumgarte_rate=0.0,
) -> tuple[BeadChain, ChainState]:
    """Model and initial slots of a deployment of Sec. 3 (``n_max = 2``) or Sec. 5.

    Scenarios 1 and 2 start from (22) (``l0``, the law's initial rate, angle ``alpha``);
    the family from (20) with ``x0 = -2 v0/(3 omega0)``, omega0 the mean motion of the
    satellite's osculating orbit.

    Args:
        scenario: ``"1"``, ``"2"`` or ``"family"``.
        n_max: N_max >= 2 (2: the two-body model of Sec. 3).
        system: :class:`TetherSystem` (its ``num_points`` is replaced by ``n_max``).
        orbit: :class:`OrbitParams`. environment: :class:`TetherEnvironment`.
        law: overrides the paper law of the scenario.
        alpha_deg: push-off angle of (22) [deg].
        baumgarte_rate: constraint stabilisation rate [1/s] (0: off).

    Returns:
        ``(model, y0)``.

    Example:
        >>> model, y0 = paper_deployment("1", n_max=4)
        >>> y0.position.shape
        (4, 3)
    """
    orbit = OrbitParams() if orbit is None else orbit
    environment = default_environment(orbit) if environment is None else environment
    system = TetherSystem() if system is None else system
    system = dataclasses.replace(system, num_points=n_max)
    mu, radius = _mu_radius(environment)
    r1, v1 = orbit.state(mu=mu, earth_radius=radius)
    if law is None:
        law = paper_law(scenario, mean_motion=orbit.mean_motion(mu, radius))
    if isinstance(law, FamilyLaw):
        x0 = law.x0
        a = system.segment_length + system.insertion_offset
        try:
            x0f, af = float(jnp.abs(x0)), float(a)
        except jax.errors.ConcretizationTypeError:  # traced law: not checked
            x0f, af = 0.0, 1.0
        if n_max > 2:
            if not x0f < af:
                raise ValueError(
                    f"n_max = {n_max} too large for the family: the bead spacing "
                    f"a + lambda = {af:.1f} m must exceed |x0| = {x0f:.1f} m"
                )
        r2, v2 = family_capsule(r1, v1, x0, law.v0, law.mean_motion)
    else:
        r2, v2 = pushed_capsule(r1, v1, law.initial_length(), law.initial_rate(), alpha_deg)
    model = BeadChain(system, environment, law, baumgarte_rate)
    return model, deployment_start(r1, v1, r2, v2, n_max)


def paper_deployed(
    num_points: int = 40,
    *,
    system: TetherSystem | None = None,
    orbit: OrbitParams | None = None,
    environment: TetherEnvironment | None = None,
    baumgarte_rate=0.0,
) -> tuple[BeadChain, ChainState]:
    """The deployed chain of Sec. 4 (N = 2: the massless-tether case (18) of Sec. 3).

    Radial initial condition with the stretching-rate corrections dv_i; fixed lengths
    ``l/(N-1)``; bead masses ``m'/(N-2)``.

    Example:
        >>> model, y0 = paper_deployed(5)
        >>> y0.position.shape
        (5, 3)
    """
    orbit = OrbitParams() if orbit is None else orbit
    environment = default_environment(orbit) if environment is None else environment
    system = TetherSystem() if system is None else system
    system = dataclasses.replace(system, num_points=num_points)
    mu, radius = _mu_radius(environment)
    r1, v1 = orbit.state(mu=mu, earth_radius=radius)
    y0 = radial_chain(r1, v1, num_points, system.tether_length)
    return BeadChain(system, environment, None, baumgarte_rate), y0
