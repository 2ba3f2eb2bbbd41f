"""The slosh-tow equations of motion, derived from Lagrangians by autodiff.

Generalised coordinates (all models end with the three angles):

- ``theta``: angle between the tether and the debris' longitudinal axis [rad];
- ``alpha``: tether angle from ``+x0`` (along-track, the thrust direction) [rad];
- ``phi``: fuel-pendulum angle from the debris axis [rad].

The debris attitude in the orbital frame is ``theta + alpha``. For the ``orbit`` model the
coordinates are ``(r, nu, theta, alpha, phi)``: the centre of mass' geocentric distance [m]
and polar angle [rad], which define the orbital frame itself.

Each model writes a Lagrangian on *extended* coordinates ``(..., l1)``, the tether
length included: the dynamics hold ``l1`` fixed, and the generalised constraint force
that keeps it fixed is the tether tension (:meth:`AbstractTowModel.tension`).

That Lagrangian is the one definition of each model. Two evaluations derive from it: the
*lean* equations (:mod:`tether_jax.tow.planar._lean`, generated from ``lagrangian_ext`` by
``python -m tether_jax.tow.planar._generate``, see :mod:`tether_jax.mechanics.derive`), which the vector
field, the accelerations and the tension use; and the autodiff reference
(``reference_accelerations``, ``reference_tension``: :mod:`tether_jax.mechanics` at every
call), which the tests hold the lean equations to.

Positions ``R_i`` (tug, debris centre of mass, fuel) are measured from the system's
centre of mass in orbital-frame components; ``sum_i m_i R_i = 0`` is built in.

Models:

- :class:`PaperTow`: circular orbit, gravity to second order in ``R_i / r`` (the tidal /
  Hill potential, identical to the paper's (25)-(26)) and the gravity-gradient torque (16)
  with the local vertical of the centre of mass (27).
- :class:`ExactTow`: circular orbit, exact central gravity ``mu m_i / |r + R_i|`` on the
  point masses (centrifugal term of the rotating frame included), MacCullagh's
  quadrupole potential of the debris at its own distance and local vertical.
- :class:`OrbitTow`: the centre of mass on an orbit that evolves under the thrust. The
  orbital frame is the one that follows the centre of mass' radius vector (r, nu are
  coordinates), gravity as in :class:`ExactTow`; the thrust, horizontal in that frame, is
  a non-potential generalised force. This replaces the paper's osculating elements
  (10)-(15) (which carry typos, see docs/tow.md) by an exact Lagrangian formulation.
"""

import abc
import functools
from collections.abc import Callable
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ... import mechanics as lg
from . import _lean
from .._gravity import tidal_f
from .._params import TowParams


def _unit(a):
    return jnp.stack([jnp.cos(a), jnp.sin(a)])


def _cross_z(R):
    """``z x R`` for planar vectors ``R`` of shape ``(..., 2)``."""
    return jnp.stack([-R[..., 1], R[..., 0]], axis=-1)


def relative_positions(
    p: TowParams, angles: Float[Array, " 3"], l1: Float[Array, ""]
) -> Float[Array, "3 2"]:
    """Positions of tug, debris centre of mass and fuel from the system's centre of mass.

    Args:
        p: parameters (masses and geometry; ``p.l1`` is not used, ``l1`` is).
        angles: ``(theta, alpha, phi)`` [rad].
        l1: tether length [m].

    Returns:
        ``(3, 2)`` array, rows tug / debris / fuel, orbital-frame ``(x0, y0)`` [m].
    """
    theta, alpha, phi = angles[0], angles[1], angles[2]
    psi = theta + alpha
    d1 = p.x1 * _unit(psi) + l1 * _unit(alpha)  # eq (1): tug from the debris centre
    d3 = p.x3 * _unit(psi) - p.l3 * _unit(psi + phi)  # eq (2) with rho_2 -> p_3
    r2 = -(p.m1 * d1 + p.m3 * d3) / p.total_mass  # eq (3)
    return jnp.stack([r2 + d1, r2, r2 + d3])


def _masses(p):
    return jnp.stack([p.m1, p.m2, p.m3])


def _quadrupole(p, psi, n, dist):
    """MacCullagh potential of the debris' inertia tensor [J].

    ``-(mu / 2 d^3) (tr I - 3 I_nn)`` with ``n`` the unit vector from the Earth to the
    debris in orbital-frame components and the body axis at angle ``psi``.
    """
    b = _unit(psi)
    nb = jnp.dot(n, b)
    i_nn = p.Jx * nb**2 + p.Jy * (1.0 - nb**2)
    return -p.mu / (2.0 * dist**3) * (p.Jx + p.Jy + p.Jz - 3.0 * i_nn)


@functools.cache
def _lean_fn(name: str) -> Callable:
    """The generated function ``name`` of :mod:`tether_jax.tow.planar._lean` under ``jax.jit``.

    JAX then traces it once per input signature and reuses that trace wherever a program
    calls it again (diffrax traces the vector field several times per solve; the tension
    calls the accelerations once more), which shortens the tracing of a tow solve
    (docs/performance.md, section "Compile: planar tow and chain"). XLA inlines the call,
    so the compiled program computes the same values (bit-identical in the measurement
    there).
    """
    return jax.jit(getattr(_lean, name))


class AbstractTowModel(eqx.Module):
    """A slosh-tow model: a Lagrangian on extended coordinates ``(..., l1)``.

    Subclasses define :meth:`lagrangian_ext` (and :meth:`force_ext` when some force has
    no potential); everything else is derived from them: the accelerations, vector field
    and tension by the generated lean equations (:mod:`tether_jax.tow.planar._lean`), energy,
    linearisation and the ``reference_*`` methods by autodiff.
    """

    params: eqx.AbstractVar[TowParams]
    n_orbit: ClassVar[int] = 0  # leading orbit coordinates before the three angles
    name: ClassVar[str]

    @abc.abstractmethod
    def lagrangian_ext(self, qe: Array, qde: Array) -> Array:
        """Lagrangian [J] on extended coordinates ``(..., theta, alpha, phi, l1)``."""

    def force_ext(self, qe: Array, qde: Array) -> Array:
        """Non-potential generalised force on the extended coordinates."""
        return jnp.zeros_like(qe)

    # -- derived on the base, never overridden --------------------------------------
    @property
    def n_dof(self) -> int:
        return self.n_orbit + 3

    def _extend(self, q, qd):
        return jnp.append(q, self.params.l1), jnp.append(qd, 0.0)

    def lagrangian(self, q: Array, qd: Array) -> Array:
        """Lagrangian [J] on the model's coordinates, tether length held at ``l1``."""
        return self.lagrangian_ext(*self._extend(q, qd))

    def force(self, q: Array, qd: Array) -> Array:
        """Non-potential generalised force on the model's coordinates."""
        return self.force_ext(*self._extend(q, qd))[:-1]

    def mass_matrix(self, q: Array) -> Array:
        return lg.mass_matrix(self.lagrangian, q, jnp.zeros_like(q))

    def accelerations(self, q: Array, qd: Array) -> Array:
        """Generalised accelerations from Lagrange's equations (the lean equations)."""
        return jnp.stack(self.lean_accelerations(q, qd))

    def lean_accelerations(self, q, qd) -> tuple[Array, ...]:
        """The accelerations as a tuple of scalars (:mod:`tether_jax.tow.planar._lean`).

        ``q``, ``qd``: sequences (or 1-D arrays) of the model's coordinates and rates.
        """
        return _lean_fn(f"{self.name}_accelerations")(q, qd, self.params)

    def reference_accelerations(self, q: Array, qd: Array) -> Array:
        """Accelerations by autodiff of the Lagrangian (the reference of the lean ones)."""
        return lg.accelerations(self.lagrangian, self.force, q, qd)

    def vector_field(self, t, y: tuple[Array, Array], args=None) -> tuple[Array, Array]:
        """``d(q, qd)/dt`` for diffrax; ``t`` [s] does not enter (autonomous)."""
        q, qd = y
        return qd, self.accelerations(q, qd)

    def flat_vector_field(self, t, y: Array, args=None) -> Array:
        """``dy/dt`` for the flat state ``y = (q, qd)`` of shape ``(2 n_dof,)``.

        The layout :func:`tether_jax.tow.simulate` integrates (one array: fewer
        operations per solver step than a tuple of arrays).
        """
        n = self.n_dof
        return jnp.stack([*(y[i] for i in range(n, 2 * n)),
                          *self.lean_accelerations(y[:n], y[n:])])

    def scalar_vector_field(self, t, y: tuple[Array, ...], args=None) -> tuple[Array, ...]:
        """:meth:`flat_vector_field` on a tuple of ``2 n_dof`` scalars (the state layout
        that XLA vectorises best when a solve is vmapped)."""
        n = self.n_dof
        return (*y[n:], *self.lean_accelerations(y[:n], y[n:]))

    def tension(self, q: Array, qd: Array, qdd: Array | None = None) -> Array:
        """Tether tension [N] (positive = taut; <= 0 means the tether would go slack).

        The tension is the constraint force that keeps the tether length at ``l1``:
        ``T = -(d/dt dL/dl1' - dL/dl1 - Q_l1)`` along the motion (the lean equations;
        :meth:`reference_tension` by autodiff).
        """
        if qdd is None:
            qdd = self.lean_accelerations(q, qd)
        return _lean_fn(f"{self.name}_tension")(q, qd, qdd, self.params)[0]

    def reference_tension(self, q: Array, qd: Array, qdd: Array | None = None) -> Array:
        """:meth:`tension` by autodiff of ``lagrangian_ext`` (the reference)."""
        if qdd is None:
            qdd = self.reference_accelerations(q, qd)
        qe, qde = self._extend(q, qd)
        qdde = jnp.append(qdd, 0.0)
        k = self.n_dof
        return -lg.constraint_force(self.lagrangian_ext, self.force_ext, k, qe, qde, qdde)

    def energy(self, q: Array, qd: Array) -> Array:
        """Jacobi integral [J] (conserved for the circular-orbit models, thrust included)."""
        return lg.energy(self.lagrangian, q, qd)

    def angles(self, q: Array) -> Array:
        """``(theta, alpha, phi)`` from a coordinate vector (or a time series of them)."""
        return q[..., self.n_orbit :]

    def initial_state(self, angles0: Array, rates0: Array) -> tuple[Array, Array]:
        """Model coordinates and rates from initial angles and angle rates."""
        return jnp.asarray(angles0, float), jnp.asarray(rates0, float)

    def body_positions(self, q: Array) -> Array:
        """Tug / debris / fuel positions ``(3, 2)`` [m] in the orbital frame."""
        return relative_positions(self.params, self.angles(q), self.params.l1)


class _CircularTow(AbstractTowModel):
    """Shared kinetic energy of the two circular-orbit models."""

    def _kinetic(self, qe, qde):
        p = self.params
        w0 = p.orbital_rate
        pos = lambda x: relative_positions(p, x[:3], x[3])
        R, Rd = jax.jvp(pos, (qe,), (qde,))
        V = Rd + w0 * _cross_z(R)  # velocity relative to the non-rotating CM frame
        T = 0.5 * jnp.sum(_masses(p) * jnp.sum(V * V, axis=-1))
        T += 0.5 * p.Jz * (w0 + qde[0] + qde[1]) ** 2
        return T, R

    def lagrangian_ext(self, qe, qde):
        T, R = self._kinetic(qe, qde)
        thrust = self.params.F * R[0, 0]  # potential of the constant thrust along +x0
        return T - self._gravity(qe[0] + qe[1], R) + thrust

    @abc.abstractmethod
    def _gravity(self, psi, R):
        """Gravitational potential [J] relative to the centre of mass' own."""


class PaperTow(_CircularTow):
    """Circular orbit, tidal (Hill) gravity and torque (16)/(27): the paper's model."""

    params: TowParams
    name: ClassVar[str] = "paper"

    def _gravity(self, psi, R):
        p = self.params
        r = p.orbit_radius
        m = _masses(p)
        tidal = -p.mu / (2 * r**3) * jnp.sum(m * (3 * R[:, 1] ** 2 - jnp.sum(R * R, axis=-1)))
        return tidal + _quadrupole(p, psi, jnp.array([0.0, 1.0]), r)


class ExactTow(_CircularTow):
    """Circular orbit, exact point-mass gravity and the debris quadrupole at its position."""

    params: TowParams
    name: ClassVar[str] = "exact"

    def _gravity(self, psi, R):
        p = self.params
        r = p.orbit_radius
        V = -p.mu * jnp.sum(_masses(p) * tidal_f(R, r))
        X2 = jnp.array([0.0, 1.0]) * r + R[1]
        d2 = jnp.linalg.norm(X2)
        return V + _quadrupole(p, psi, X2 / d2, d2)


class OrbitTow(AbstractTowModel):
    """The centre of mass on an orbit that evolves under the thrust (coordinates r, nu).

    ``L = M/2 (r'^2 + r^2 nu'^2) + 1/2 sum m_i |R_i' + nu' z x R_i|^2
    + Jz/2 (nu' + theta' + alpha')^2 + mu M / r + mu sum m_i f(R_i) - V_quad``
    (cross terms vanish because ``sum m_i R_i = 0``). The thrust ``F`` acts on the tug
    along ``+x0`` (horizontal, against the orbital velocity): ``Q_nu = -F (r + y_1)``,
    ``Q_r = 0``, ``Q_k = F dx_1/dq_k`` for the relative coordinates.
    """

    params: TowParams
    n_orbit: ClassVar[int] = 2
    name: ClassVar[str] = "orbit"

    def lagrangian_ext(self, qe, qde):
        p = self.params
        r, rd, nud = qe[0], qde[0], qde[1]
        pos = lambda x: relative_positions(p, x[2:5], x[5])
        R, Rd = jax.jvp(pos, (qe,), (qde,))
        V = Rd + nud * _cross_z(R)
        M = p.total_mass
        T = 0.5 * M * (rd**2 + r**2 * nud**2)
        T += 0.5 * jnp.sum(_masses(p) * jnp.sum(V * V, axis=-1))
        T += 0.5 * p.Jz * (nud + qde[2] + qde[3]) ** 2
        X2 = jnp.array([0.0, 1.0]) * r + R[1]
        d2 = jnp.linalg.norm(X2)
        U = -p.mu * M / r - p.mu * jnp.sum(_masses(p) * tidal_f(R, r))
        U += _quadrupole(p, qe[2] + qe[3], X2 / d2, d2)
        return T - U

    def force_ext(self, qe, qde):
        p = self.params
        x1 = lambda x: relative_positions(p, x[2:5], x[5])[0, 0]
        Q = p.F * jax.grad(x1)(qe)
        y1 = relative_positions(p, qe[2:5], qe[5])[0, 1]
        return Q.at[1].add(-p.F * (qe[0] + y1))

    def initial_state(self, angles0, rates0):
        p = self.params
        q = jnp.concatenate(
            [jnp.stack([p.orbit_radius, jnp.zeros(())]), jnp.asarray(angles0, float)]
        )
        qd = jnp.concatenate(
            [jnp.stack([jnp.zeros(()), p.orbital_rate]), jnp.asarray(rates0, float)]
        )
        return q, qd


MODELS: dict[str, type[AbstractTowModel]] = {
    "paper": PaperTow,
    "exact": ExactTow,
    "orbit": OrbitTow,
}


def make_model(params: TowParams, model: str = "paper") -> AbstractTowModel:
    """The model called ``model`` (``"paper"``, ``"exact"`` or ``"orbit"``) for ``params``."""
    if model not in MODELS:
        raise ValueError(f"`model` must be one of {sorted(MODELS)}, got {model!r}.")
    return MODELS[model](params)
