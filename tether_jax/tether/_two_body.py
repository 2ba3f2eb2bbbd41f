"""The two-body model (15)-(16) written out directly (a cross-check of the chain at N = 2)."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._chain import ChainState, TetherEnvironment
from ._laws import AbstractDeploymentLaw, LawPhase


class TwoBodyTether(eqx.Module):
    """Satellite P1 and capsule P2 on a massless inextensible tether, eqs. (15)-(16).

    ``T = m [(r1 - r2).(w1 - w2) + |r1' - r2'|^2 - l l'' - l'^2] / |r1 - r2|`` with the
    reduced mass ``m = m1 m2/(m1 + m2)``; with ``tension`` set, ``T`` is prescribed instead
    (scenario 2, stage 1) and the length is free.

    Attributes:
        satellite_mass, capsule_mass: [kg]. c_satellite, c_capsule: [m^2/kg].
        environment: :class:`TetherEnvironment`.
        law: length law (``None``: fixed ``length``). length: [m].
        tension: prescribed tension [N] or ``None``.
    """

    satellite_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=6300.0)
    capsule_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=17.0)
    c_satellite: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0016)
    c_capsule: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.289)
    environment: TetherEnvironment = eqx.field(default_factory=TetherEnvironment)
    law: AbstractDeploymentLaw | None = None
    length: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=31000.0)
    tension: Float[Array, ""] | None = None

    def _w(self, t, y):
        c = jnp.stack([self.c_satellite, self.c_capsule])
        return self.environment.accelerations(t, y.position, y.velocity, c)

    def tether_tension(self, t, y: ChainState, phase: LawPhase | None = None) -> Float[Array, ""]:
        """T [N] from (16) (or the prescribed tension)."""
        if self.tension is not None:
            return self.tension
        if self.law is None:
            l, ld, ldd = self.length, 0.0, 0.0
        else:
            l, ld, ldd = self.law.profile(
                t, phase if phase is not None else self.law.initial_phase()
            )
        w = self._w(t, y)
        dr = y.position[0] - y.position[1]
        dv = y.velocity[0] - y.velocity[1]
        m = self.satellite_mass * self.capsule_mass / (self.satellite_mass + self.capsule_mass)
        return (
            m
            * (jnp.dot(dr, w[0] - w[1]) + jnp.dot(dv, dv) - l * ldd - ld * ld)
            / jnp.linalg.norm(dr)
        )

    def vector_field(self, t, y: ChainState, args=None) -> ChainState:
        """``d/dt (r, v)`` of (15)."""
        w = self._w(t, y)
        T = self.tether_tension(t, y, args)
        dr = y.position[1] - y.position[0]
        e = dr / jnp.linalg.norm(dr)
        acc = jnp.stack([w[0] + T * e / self.satellite_mass, w[1] - T * e / self.capsule_mass])
        return ChainState(y.velocity, acc)
