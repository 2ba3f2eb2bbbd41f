"""Initial conditions of the paper: orbit (Sec. 3), (18), (20), (22) and the radial chain
of Sec. 4. All vectors ECI.

The orbit: osculating inertial Kepler elements at the ascending node (MODELS.md section 2:
only that reading gives a 262 x 304 km orbit). The paper's "longitude of the ascending
node" is read as an Earth-fixed (Greenwich) longitude at the epoch, so the inertial RAAN is
``node_longitude + ERA(epoch)``; with point-mass, J2 gravity and the exponential
atmosphere the choice has no effect (both are axisymmetric).
"""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..environment import (
    MU_EARTH,
    WGS84_A,
    earth_rotation_angle,
    kepler_to_rv,
    orbital_frame,
    utc_to_j2000_seconds,
)
from ._chain import ChainState

PAPER_EPOCH_UTC = "1999-09-10T04:15:01.43+03:00"
"""t = 0 of the paper: 04:15:01.43 Moscow decree time (UTC+3), 10 Sep 1999."""


class OrbitParams(eqx.Module):
    """Initial orbit of the satellite (defaults: the paper's, Sec. 3).

    Attributes:
        perigee_height, apogee_height: above a sphere of ``earth_radius`` [m].
        inclination_deg: [deg]. node_longitude_deg: Greenwich longitude of the ascending
            node at the epoch [deg]. arg_perigee_deg: argument of latitude of perigee [deg].
        epoch_utc: ISO 8601 epoch of t = 0 (static string).
    """

    perigee_height: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=262e3)
    apogee_height: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=304e3)
    inclination_deg: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=62.8)
    node_longitude_deg: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=-152.7)
    arg_perigee_deg: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=107.0)
    epoch_utc: str = eqx.field(static=True, default=PAPER_EPOCH_UTC)

    @property
    def epoch_j2000(self) -> float:
        """The epoch, seconds since J2000 [s]."""
        return utc_to_j2000_seconds(self.epoch_utc)

    def mean_motion(self, mu=MU_EARTH, earth_radius=WGS84_A) -> Float[Array, ""]:
        """omega0 = sqrt(mu/a^3) [rad/s] of the osculating orbit."""
        a = earth_radius + 0.5 * (self.perigee_height + self.apogee_height)
        return jnp.sqrt(mu / a**3)

    def state(self, mu=MU_EARTH, earth_radius=WGS84_A):
        """``(r1, v1)`` ECI [m, m/s] of the satellite at t = 0 (ascending node)."""
        deg = math.pi / 180.0
        raan = self.node_longitude_deg * deg + earth_rotation_angle(self.epoch_j2000)
        w = self.arg_perigee_deg * deg
        return kepler_to_rv(
            self.perigee_height,
            self.apogee_height,
            self.inclination_deg * deg,
            raan,
            w,
            -w,
            mu=mu,
            earth_radius=earth_radius,
        )


def radial_chain(r1, v1, num_points: int, length) -> ChainState:
    """Sec. 4 (cf. (18)): N points on the radius below the satellite, no stretching rate.

    ``r_i = k_i r1``, ``v_i = k_i v1 + dv_i r1/|r1|`` with ``k_i = 1 - (i-1) l/((N-1)|r1|)``
    and ``dv_i`` fixed by ``(r_i - r_{i-1}).(v_i - v_{i-1}) = 0``; the recursion of the paper
    has the closed form ``dv_i = (1 - k_i) (v1 . r1/|r1|)``. The construction is the same
    in the Greenwich and inertial frames (the map is linear and the correction radial).

    Args:
        r1, v1: satellite state, ECI, ``(3,)``.
        num_points: N >= 2 (N = 2 is (18)).
        length: total length l [m].

    Returns:
        :class:`ChainState` with ``(N, 3)`` arrays.
    """
    rn = jnp.linalg.norm(r1)
    u = r1 / rn
    k = 1.0 - jnp.arange(num_points) * length / ((num_points - 1) * rn)
    dv = (1.0 - k) * jnp.dot(v1, u)
    return ChainState(k[:, None] * r1[None], k[:, None] * v1[None] + dv[:, None] * u[None])


def pushed_capsule(r1, v1, l0, l0_rate, alpha_deg):
    """(22): the capsule pushed off at ``l0`` with rate ``l0_rate`` in the orbital plane.

    ``r2 = r1 + l0 (e_x cos a - e_z sin a)``, ``v2 = v1 + l0' (e_x cos a - e_z sin a)`` with
    the frame (19) of ``(r1, v1)``, inertial velocities (the Greenwich form differs by
    ``omega_E l0 ~ 7e-5 m/s``).
    """
    f = orbital_frame(r1, v1)
    a = alpha_deg * math.pi / 180.0
    d = f[0] * jnp.cos(a) - f[2] * jnp.sin(a)
    return r1 + l0 * d, v1 + l0_rate * d


def family_capsule(r1, v1, x0, v0, mean_motion):
    """(20): the start of the family (14): ``r2 = r1 + x0 e_x``, ``v2 = v1 + e_z (v0 - w0 x0)``.

    Inertial form: the paper's last term ``-x0 (omega_E x e_x)`` converts it to the
    Greenwich frame and is absent here.
    """
    f = orbital_frame(r1, v1)
    return r1 + x0 * f[0], v1 + (v0 - mean_motion * x0) * f[2]


def deployment_start(r1, v1, r2, v2, num_points: int) -> ChainState:
    """Slots for a deployment: satellite and reel beads at ``(r1, v1)``, capsule last."""
    pos = jnp.concatenate([jnp.broadcast_to(r1, (num_points - 1, 3)), r2[None]])
    vel = jnp.concatenate([jnp.broadcast_to(v1, (num_points - 1, 3)), v2[None]])
    return ChainState(pos, vel)
