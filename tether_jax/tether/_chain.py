"""The N-mass model (24)-(26) on a fixed-size, masked array of slots.

Layout (fixed shapes, so a whole deployment is one compiled program): ``n = num_points``
slots; slot 0 is the satellite, slot ``n-1`` the capsule. At any time the deployed chain is
``0 -> first -> first+1 -> ... -> n-1``; slots ``1 .. first-1`` are beads still on the
reel: they sit on the satellite with its velocity, their mass is counted in the satellite's
(``satellite_mass = M_sat - (n - 1 - first) m`` during a deployment; a fixed-length chain
has ``satellite_mass = M_sat``), and they get the satellite's acceleration.
A bead insertion (27)-(31) just decrements ``first`` -- no array is shifted.

Segment ``j = 1 .. n-1`` joins the point before slot ``j`` (slot 0 if ``j == first``) to
slot ``j``; segment ``first`` (satellite to first bead) is the one whose length follows the
deployment law; all others have the fixed length ``a = tether_length/(n-1)``.

All vectors are in an Earth-centred inertial frame (ECI); the atmosphere co-rotates with the
Earth and gravity is evaluated in Earth-fixed axes (MODELS.md section 2: equivalent to the
paper's Greenwich-frame equations (17)).
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from .._misc import concrete_float
from ..environment import EARTH_ROTATION_RATE, PointMassGravity, eci_to_ecef
from ._laws import AbstractDeploymentLaw, LawPhase
from ._tension import solve_tridiagonal


class ChainState(eqx.Module):
    """Positions and velocities of all slots, ECI.

    Attributes:
        position: ``(points, 3)`` [m].
        velocity: ``(points, 3)`` [m/s].
    """

    position: Float[Array, "points 3"]
    velocity: Float[Array, "points 3"]


class ChainConfig(eqx.Module):
    """Piecewise-constant data of the chain between bead insertions (the ODE ``args``).

    Attributes:
        first: slot of the first deployed point after the satellite (``n-1``: two bodies).
        satellite_mass: current satellite mass [kg] (reel included).
        tension_control: ``True`` while the first segment runs at prescribed tension.
        phase: the law's run-time data (end of a tension-controlled stage 1).
    """

    first: Int[Array, ""] = eqx.field(converter=jnp.asarray)
    satellite_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    tension_control: Bool[Array, ""] = eqx.field(converter=jnp.asarray)
    phase: LawPhase


class TetherSystem(eqx.Module):
    """The satellite-tether-capsule system (SI units; defaults: the paper's system).

    Attributes:
        satellite_mass: M1 [kg]. A deployment (Sec. 5) starts with the whole tether on
            the reel inside M1 and keeps ``M1 - k m`` after k insertions; the deployed
            chain (Sec. 4, ``law=None``) has the satellite point ``m_1 = M1`` with the
            tether's beads on top (total mass ``M1 + m' + M2``), as the paper.
        capsule_mass: M2 [kg].
        tether_length: l_max [m]; fixes the bead spacing ``a = l_max/(points-1)``.
        tether_mass: m' [kg]; bead mass ``m = m'/(points-2)``.
        tether_diameter: D [m]; bead ballistic coefficient ``c = l_max D/m'``.
        c_satellite: satellite ballistic coefficient [m^2/kg].
        c_capsule: capsule ballistic coefficient [m^2/kg] once inflated.
        c_capsule_initial: capsule ballistic coefficient [m^2/kg] before inflation.
        c_capsule_switch_length: deployed length [m] at which the capsule inflates.
        insertion_offset: lambda [m]: a bead leaves the reel when the first segment
            reaches ``a + lambda``.
        num_points: N (``N_max`` for a deployment), static: fixes array shapes.
    """

    satellite_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=6300.0)
    capsule_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=17.0)
    tether_length: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=31000.0)
    tether_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=6.0)
    tether_diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1e-3)
    c_satellite: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0016)
    c_capsule: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.289)
    c_capsule_initial: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.023)
    c_capsule_switch_length: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=3000.0)
    insertion_offset: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=2.0)
    num_points: int = eqx.field(static=True, default=2)

    def __check_init__(self):
        if not isinstance(self.num_points, int) or self.num_points < 2:
            raise ValueError(f"`num_points` (N-max) must be an int >= 2, got {self.num_points!r}.")
        for name in ("satellite_mass", "capsule_mass", "tether_length", "tether_diameter"):
            _check_positive(name, getattr(self, name))
        for name in ("c_satellite", "c_capsule", "c_capsule_initial"):
            _check_positive(name, getattr(self, name), allow_zero=True)
        _check_positive("insertion_offset (lambda)", self.insertion_offset)
        if self.num_points > 2:
            _check_positive("tether_mass", self.tether_mass)
            m = concrete_float(self.satellite_mass)
            mt = concrete_float(self.tether_mass)
            if m is not None and mt is not None and not mt < m:
                raise ValueError(f"tether_mass must be < satellite_mass, got {mt:g} >= {m:g}")
        else:
            _check_positive("tether_mass", self.tether_mass, allow_zero=True)

    @property
    def segment_length(self) -> Float[Array, ""]:
        """Bead spacing a = l_max/(N-1) [m] (the paper's formula, not its rounded 816 m)."""
        return self.tether_length / (self.num_points - 1)

    @property
    def bead_mass(self) -> Float[Array, ""]:
        """Bead mass m = m'/(N-2) [kg] (0 without beads)."""
        if self.num_points <= 2:
            return jnp.zeros_like(self.tether_mass)
        return self.tether_mass / (self.num_points - 2)

    @property
    def c_bead(self) -> Float[Array, ""]:
        """Bead ballistic coefficient c = l_max D/m' [m^2/kg] (about 5.2 for the paper)."""
        return (
            self.tether_length
            * self.tether_diameter
            / jnp.where(self.tether_mass > 0, self.tether_mass, 1.0)
        )




def _check_positive(name, value, allow_zero=False):
    v = concrete_float(value)
    if v is None:
        return
    ok = (v >= 0) if allow_zero else (v > 0)
    if not ok or v != v:
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {v:g}")


class TetherEnvironment(eqx.Module):
    """Gravity and atmosphere for the tether, with the epoch of t = 0.

    Attributes:
        gravity: any :class:`tether_jax.environment.AbstractGravity` (ECEF field).
        atmosphere: a module with ``density(r_ecef, t_j2000)`` [kg/m^3], or ``None``
            (no drag).
        epoch_j2000: the epoch of t = 0, seconds since J2000 [s].
        earth_rotation_rate: omega_E [rad/s] of the co-rotating atmosphere.
    """

    gravity: eqx.Module = eqx.field(default_factory=PointMassGravity)
    atmosphere: eqx.Module | None = None
    epoch_j2000: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)
    earth_rotation_rate: Float[Array, ""] = eqx.field(
        converter=jnp.asarray, default=EARTH_ROTATION_RATE
    )

    def gravity_eci(self, t, r):
        """Gravitational acceleration [m/s^2], ECI, at ECI positions ``(..., 3)``."""
        return self.gravity.acceleration_eci(r, self.epoch_j2000 + t)

    def density(self, t, r):
        """Air density [kg/m^3] at ECI positions (0 without an atmosphere)."""
        if self.atmosphere is None:
            return jnp.zeros(r.shape[:-1])
        tj = self.epoch_j2000 + t
        return self.atmosphere.density(eci_to_ecef(r, tj), tj)

    def accelerations(self, t, r, v, ballistic):
        """The external accelerations ``a_i`` of (15)/(17) (gravity + drag), ECI, ``(n, 3)``."""
        acc = self.gravity_eci(t, r)
        if self.atmosphere is None:
            return acc
        from ..environment import drag_acceleration

        rho = self.density(t, r)
        return acc + drag_acceleration(r, v, rho, ballistic, self.earth_rotation_rate)


class BeadChain(eqx.Module):
    """The N-mass tether (24)-(26) with a prescribed first-segment law and masked slots.

    Attributes:
        system: :class:`TetherSystem` (``num_points`` = N or N_max).
        environment: :class:`TetherEnvironment`.
        law: deployment law of the total length; ``None`` for fixed lengths (Sec. 4).
        baumgarte_rate: constraint stabilisation rate k [1/s]; 0 (default) is the paper's
            acceleration-level enforcement only. With k > 0 each constraint
            ``g = (|r_{i+1} - r_i|^2 - l_i^2)/2`` obeys ``g'' + 2 k g' + k^2 g = 0``.
    """

    system: TetherSystem
    environment: TetherEnvironment = eqx.field(default_factory=TetherEnvironment)
    law: AbstractDeploymentLaw | None = None
    baumgarte_rate: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)

    @property
    def num_points(self) -> int:
        return self.system.num_points

    def initial_config(self, first: int | None = None) -> ChainConfig:
        """Config at t = 0: two bodies for a deployment, the full chain for fixed lengths."""
        n = self.num_points
        if first is None:
            first = n - 1 if self.law is not None else 1
        # a deployment (Sec. 5) pays the beads out of the satellite, m_1 = M1 - k m after k
        # insertions; the deployed chain (Sec. 4, no law) has m_1 = M1 with the beads on top
        reel = n - 1 - first if self.law is not None else 0
        sat = self.system.satellite_mass - reel * self.system.bead_mass
        tc = self.law.tension_controlled() if self.law is not None else False
        phase = self.law.initial_phase() if self.law is not None else LawPhase(0.0, 0.0)
        return ChainConfig(jnp.asarray(first, dtype=int), sat, jnp.asarray(tc), phase)

    def masses(self, config: ChainConfig) -> Float[Array, " points"]:
        """Point masses [kg] of all slots (reel beads carry their own mass too)."""
        n = self.num_points
        s = self.system
        return jnp.concatenate(
            [config.satellite_mass[None], jnp.full((n - 2,), s.bead_mass), s.capsule_mass[None]]
        )

    def law_length(self, t, config: ChainConfig):
        """Prescribed total length and its derivatives ``(l, l', l'')`` at ``t``."""
        if self.law is None:
            return (self.system.tether_length, jnp.zeros(()), jnp.zeros(()))
        return self.law.profile(t, config.phase)

    def first_target(self, t, config: ChainConfig):
        """Prescribed length of the first segment and its derivatives."""
        l, ld, ldd = self.law_length(t, config)
        fixed = (self.num_points - 1 - config.first) * self.system.segment_length
        return l - fixed, ld, ldd

    def _segments(self, y: ChainState, config: ChainConfig):
        """Segment vectors ``dr``, ``dv`` (head minus tail), lengths and unit vectors.

        The tail of segment ``j`` is slot 0 for ``j == first``, slot ``j-1`` otherwise:
        selected with ``where`` from shifted slices (no gather, which XLA on CPU runs as a
        scalar loop; this is the chain's hot path).
        """
        n = self.num_points
        j = jnp.arange(1, n)
        active = j >= config.first
        is_first = (j == config.first)[:, None]
        dr = y.position[1:] - jnp.where(is_first, y.position[:1], y.position[:-1])
        dv = y.velocity[1:] - jnp.where(is_first, y.velocity[:1], y.velocity[:-1])
        dr_safe = jnp.where(active[:, None], dr, jnp.array([[0.0, 0.0, 1.0]]))
        length = jnp.sqrt(jnp.sum(dr_safe * dr_safe, axis=-1))
        e = dr_safe / length[:, None]
        return j, active, dr, dv, length, e

    def deployed_length(self, t, y: ChainState, config: ChainConfig):
        """Length [m] of the polyline satellite -> capsule."""
        _, active, _, _, length, _ = self._segments(y, config)
        return jnp.sum(jnp.where(active, length, 0.0))

    def ballistic(self, t, y: ChainState, config: ChainConfig) -> Float[Array, " points"]:
        """Ballistic coefficients [m^2/kg] of all slots; the capsule inflates at a length."""
        n = self.num_points
        s = self.system
        if self.law is None:
            length = s.tether_length
        else:
            l_law = self.law_length(t, config)[0]
            length = jnp.where(config.tension_control, self.deployed_length(t, y, config), l_law)
        c_cap = jnp.where(length >= s.c_capsule_switch_length, s.c_capsule, s.c_capsule_initial)
        if self.law is None:
            c_cap = s.c_capsule
        return jnp.concatenate([s.c_satellite[None], jnp.full((n - 2,), s.c_bead), c_cap[None]])

    def tensions_and_accelerations(self, t, y: ChainState, config: ChainConfig):
        """Solve (26) and return ``(T, acc)``.

        Returns:
            ``T``: ``(points-1,)`` tension [N] of segment ``j = 1..points-1`` (0 for
            segments not deployed); ``acc``: ``(points, 3)`` accelerations [m/s^2], ECI.
        """
        n = self.num_points
        masses = self.masses(config)
        a_ext = self.environment.accelerations(
            t, y.position, y.velocity, self.ballistic(t, y, config)
        )
        j, active, dr, dv, length, e = self._segments(y, config)
        is_first = j == config.first
        da = a_ext[1:] - jnp.where(is_first[:, None], a_ext[:1], a_ext[:-1])
        l1, l1d, l1dd = self.first_target(t, config)
        lt = jnp.where(is_first, l1, self.system.segment_length)
        ltd = jnp.where(is_first, l1d, 0.0)
        target = jnp.where(is_first, l1 * l1dd + l1d * l1d, 0.0)
        k = self.baumgarte_rate
        g = 0.5 * (length**2 - lt**2)
        gd = jnp.sum(dr * dv, axis=-1) - lt * ltd
        stab = 2.0 * k * gd + k * k * g
        rhs = jnp.sum(e * da, axis=-1) + (jnp.sum(dv * dv, axis=-1) - target + stab) / length
        m_head = masses[1:]
        m_tail = jnp.where(is_first, masses[0], masses[:-1])
        diag = 1.0 / m_head + 1.0 / m_tail
        cos_next = jnp.sum(e[1:] * e[:-1], axis=-1)  # e_j . e_{j+1}, j = 1 .. n-2
        zero = jnp.zeros((1,))
        lower = jnp.where(active & ~is_first, -jnp.concatenate([zero, cos_next]) / m_tail, 0.0)
        upper = jnp.where(active & (j < n - 1), -jnp.concatenate([cos_next, zero]) / m_head, 0.0)
        # prescribed tension on the first segment (scenario 2, stage 1)
        tc = config.tension_control & is_first
        t0 = self.law.stage1_tension() if self.law is not None else 0.0
        diag = jnp.where(active & ~tc, diag, 1.0)
        lower = jnp.where(tc, 0.0, lower)
        upper = jnp.where(tc, 0.0, upper)
        rhs = jnp.where(active, jnp.where(tc, t0, rhs), 0.0)
        tension = solve_tridiagonal(lower, diag, upper, rhs)
        # segment j pulls slot j back (-f_j) and its tail forward: slot j-1 (+f_j) or,
        # for the first segment, the satellite; inactive segments carry T = 0 exactly.
        # Shifted slices instead of a scatter-add (the hot path).
        f = tension[:, None] * e
        f_into_tail = jnp.where(is_first[1:, None], 0.0, f[1:])
        force = jnp.concatenate(
            [
                jnp.sum(jnp.where(is_first[:, None], f, 0.0), axis=0, keepdims=True),
                jnp.concatenate([f_into_tail, jnp.zeros((1, 3))]) - f,
            ]
        )
        acc = a_ext + force / masses[:, None]
        slot = jnp.arange(n)
        on_reel = (slot > 0) & (slot < config.first)
        acc = jnp.where(on_reel[:, None], acc[:1], acc)
        return tension, acc

    def vector_field(self, t, y: ChainState, config: ChainConfig) -> ChainState:
        """``d/dt (r, v)`` of (24) with the tensions of (26)."""
        _, acc = self.tensions_and_accelerations(t, y, config)
        return ChainState(position=y.velocity, velocity=acc)

    def point_weights(self, config: ChainConfig) -> Float[Array, " points"]:
        """Masses [kg] with the reel slots zeroed (their mass is in the satellite's)."""
        slot = jnp.arange(self.num_points)
        on_reel = (slot > 0) & (slot < config.first)
        return jnp.where(on_reel, 0.0, self.masses(config))

    def momentum(self, y: ChainState, config: ChainConfig) -> Float[Array, " 3"]:
        """Total linear momentum [kg m/s], ECI."""
        return jnp.sum(self.point_weights(config)[:, None] * y.velocity, axis=0)

    def energy(self, t, y: ChainState, config: ChainConfig) -> Float[Array, ""]:
        """Kinetic + point-mass potential energy [J], ECI (a first integral only for
        point-mass gravity, no drag and fixed lengths). Uses the gravity's ``mu``."""
        w = self.point_weights(config)
        mu = self.environment.gravity.mu
        r = jnp.linalg.norm(y.position, axis=-1)
        return jnp.sum(w * (0.5 * jnp.sum(y.velocity**2, axis=-1) - mu / r))
