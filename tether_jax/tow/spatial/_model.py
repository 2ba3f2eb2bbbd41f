"""The spatial slosh tow: 3-D attitude, spherical fuel pendulum, rigid/elastic/bead tether.

Same definitions as the planar models (:mod:`tether_jax.tow.planar`), extended to three
dimensions, so that motion in the orbital plane reproduces them:

- orbital frame ``S x0 y0 z0`` at the system's centre of mass, ``y0`` along the radius
  vector, ``x0`` along-track, ``z0 = x0 x y0`` the orbit normal; it rotates at
  ``w0 = sqrt(mu / r^3)`` about ``z0`` (the centre of mass is held on its circular orbit);
- tug: point mass ``m1``, thrust ``F`` along ``+x0`` (or along the tether);
- debris: rigid body ``m2``, principal inertias ``Jx`` (longitudinal body axis ``b_x``),
  ``Jy``, ``Jz`` (``b_z`` is the orbit normal when the debris lies in the plane);
- fuel: spherical pendulum ``m3``, length ``l3``, hinged at ``x3`` on ``b_x``;
- tether attached at ``x1`` on ``b_x``: ``rigid`` (inextensible, massless), ``elastic``
  (massless Kelvin-Voigt) or ``beads`` (``beads`` interior point masses of total
  ``tether_mass`` joined by ``beads + 1`` Kelvin-Voigt segments).

**Coordinates** (redundant, singularity-free), all in orbital-frame components:
``x = (d, q, e, u_1 ... u_n)``: ``d`` [m] the tug from the attachment point, ``q`` the
debris attitude quaternion (scalar first, body -> orbital), ``e`` [m] the fuel bob from
the hinge, ``u_k`` [m] bead ``k`` from the attachment point. The debris' centre of mass
follows from ``sum m_i R_i = 0`` (as eq. (3) of the planar model). Holonomic constraints
``g(x) = 0``: ``|q| = 1``, ``|e| = l3`` and, for the rigid tether, ``|d| = l1``.

**Equations of motion** by autodiff, never typed: the Lagrangian ``L(x, x')`` (kinetic
energy in the rotating frame with the debris' inertial angular velocity
``Omega = omega_rel + A^T w0 z0``; gravity ``paper`` or ``exact`` as in the planar
models), the generalised forces ``Q`` (thrust, tether), and constraint mechanics
``M x'' + C^T lambda = f``, ``C x'' = -(d/dt C) x'`` with ``M = d2L/dx'2``,
``f = dL/dx - (d2L/dx' dx) x' + Q``, ``C = dg/dx`` (one linear solve per evaluation).
The multiplier of ``|d| = l1`` is the rigid tether's tension.

**Tether law**: each segment of rest length ``ls`` (``l1`` or ``l1 / (beads + 1)``)
carries ``T = EA s / ls + c s' / ls`` while it is *taut*, ``0`` while *slack*, where
``s`` is its stretch and ``c`` the damping ``tether_damping``. A segment is taut when
``g = EA s / ls + min(0, c s' / ls) > 0`` (i.e. ``s > 0`` and the Kelvin-Voigt force is
positive: it never pushes, and a slack line transmits nothing even while it closes fast;
for ``c = 0`` this is ``T = EA max(0, s) / ls``). The switch is located exactly: the
integration runs in segments, each with the taut/slack mode of every tether segment
fixed (smooth vector field), and a diffrax event on ``g`` ends it. An event is seen at
step ends only, so a slack segment (free flight, long steps) could step over a brief
contact; each slack segment's solve also stops just after every maximum of its stretch
(``s' = -GRAZE_RATE``), and when the stretch is positive there the segment is re-run to
end at that point, so that its last step brackets the contact's start. (A slack dip
shorter than a step of a *taut* segment is not guarded: taut steps resolve the tether's
axial oscillation.)
"""

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..._xla import CLASSIC_EMITTERS
from ..._misc import format_range
from . import _lean as _spatial_lean
from .._gravity import tidal_f
from .._params import TowParams
from .._thrust import ThrustProfile

TETHERS = ("rigid", "elastic", "beads")
GRAVITIES = ("paper", "exact")
ADJOINTS = ("reverse", "forward")  # simulate_spatial's `adjoint`
BAUMGARTE_RATE = 0.02  # [1/s], constraint-drift damping (see SpatialTow.constraint_terms)

_f = lambda default: eqx.field(converter=jnp.asarray, default=default)

# name -> (lower bound, lower bound open?, meaning)
LINE_BOUNDS: dict[str, tuple[float, bool, str]] = {
    "EA": (0.0, True, "tether axial stiffness [N]"),
    "tether_damping": (0.0, False, "tether damping coefficient c [N s]"),
    "tether_mass": (0.0, False, "tether mass [kg]"),
    "collision_radius": (0.0, False, "collision radius about the debris' centre of mass [m]"),
}


class TetherLine(eqx.Module):
    """The tether's material for the spatial tow (SI units).

    Attributes:
        EA: axial stiffness [N] (elastic and bead tethers).
        tether_damping: Kelvin-Voigt damping ``c`` [N s]: a segment of rest length
            ``ls`` adds ``c s' / ls`` to its tension while taut.
        tether_mass: total mass of the beads [kg] (bead tether only; the rigid and
            elastic tethers are massless).
        collision_radius: the tug collides when it comes within this distance of the
            debris' centre of mass [m].
        beads: number of interior beads (static; bead tether only).
    """

    EA: Float[Array, ""] = _f(1.0e5)
    tether_damping: Float[Array, ""] = _f(0.0)
    tether_mass: Float[Array, ""] = _f(1.0)
    collision_radius: Float[Array, ""] = _f(5.0)
    beads: int = eqx.field(static=True, default=4)

    def __check_init__(self):
        for name, (lo, lo_open, what) in LINE_BOUNDS.items():
            try:
                v = np.asarray(getattr(self, name))
            except Exception:  # traced: cannot be checked here
                continue
            bad = ~np.isfinite(v) | ((v <= lo) if lo_open else (v < lo))
            if np.any(bad):
                raise ValueError(
                    f"`{name}` ({what}) must be finite and in {format_range(lo, lo_open, None)}; "
                    f"got {v[bad].flat[0] if v.ndim else v.item()}."
                )
        if not isinstance(self.beads, int) or isinstance(self.beads, bool) or self.beads < 1:
            raise ValueError(f"`beads` (number of tether beads) must be an int >= 1; got {self.beads!r}.")


# -- rotation helpers ----------------------------------------------------------------------


def _skew(v):
    z = jnp.zeros_like(v[0])
    return jnp.array([[z, -v[2], v[1]], [v[2], z, -v[0]], [-v[1], v[0], z]])


def quaternion_matrix(q: Float[Array, " 4"]) -> Float[Array, "3 3"]:
    """Rotation matrix (body -> orbital components) of a unit quaternion ``(w, x, y, z)``."""
    w, v = q[0], q[1:]
    return (w * w - v @ v) * jnp.eye(3) + 2.0 * jnp.outer(v, v) + 2.0 * w * _skew(v)


def _body_rate(q, qd):
    """Angular velocity relative to the orbital frame, body components [rad/s]."""
    w, v, wd, vd = q[0], q[1:], qd[0], qd[1:]
    return 2.0 * (w * vd - wd * v - jnp.cross(v, vd))


def _zcross(R):
    """``z0 x R`` for vectors of shape ``(..., 3)``."""
    return jnp.stack([-R[..., 1], R[..., 0], jnp.zeros_like(R[..., 0])], axis=-1)


def _quadrupole3(p, A, n, dist):
    """MacCullagh potential [J]: ``-(mu / 2 d^3) (tr J - 3 n.I.n)``, ``I = A J A^T``."""
    J = jnp.stack([p.Jx, p.Jy, p.Jz])
    nb = A.T @ n
    return -p.mu / (2.0 * dist**3) * (jnp.sum(J) - 3.0 * jnp.sum(J * nb * nb))


def _dir(alpha, beta):
    cb = jnp.cos(beta)
    return jnp.stack([cb * jnp.cos(alpha), cb * jnp.sin(alpha), jnp.sin(beta)])


def _fuel_body(phi, chi):
    """Fuel bob from the hinge, body components, per unit length (planar: ``-e(phi)``)."""
    cc = jnp.cos(chi)
    return jnp.stack([-cc * jnp.cos(phi), -cc * jnp.sin(phi), jnp.sin(chi)])


def _kkt_solve(K, b, n):
    """``(x'', lambda)`` from the KKT system ``K (x'', lambda) = b`` (``n`` coordinates):
    Gaussian elimination with partial pivoting (``M`` alone is singular: a quaternion
    scaling moved with the attachment offsets leaves every position unchanged).

    In elementwise JAX operations rather than ``jnp.linalg.solve``: LAPACK is a library
    call, which keeps XLA on CPU from compiling the solver's loops into one kernel
    (:mod:`tether_jax._config`). Same algorithm as LAPACK's ``getrf``/``getrs``, as
    accurate (a 12 x 12 KKT system of condition 1.3e8: 4.1e-14 relative on the worst
    entry against a 50-digit solve, as LAPACK).
    """
    m = K.shape[0]
    idx = jnp.arange(m)
    rows = idx[:, None]

    def eliminate(j, A):
        col = jax.lax.dynamic_index_in_dim(A, j, axis=1, keepdims=False)
        p = jnp.argmax(jnp.where(idx >= j, jnp.abs(col), -1.0))
        rj = jax.lax.dynamic_index_in_dim(A, j, keepdims=False)
        rp = jax.lax.dynamic_index_in_dim(A, p, keepdims=False)
        A = jnp.where(rows == j, rp[None], jnp.where(rows == p, rj[None], A))
        f = jnp.where(idx > j, jax.lax.dynamic_index_in_dim(A, j, axis=1, keepdims=False)
                      / rp[j], 0.0)
        return A - f[:, None] * rp[None]

    def substitute(k, x):
        i = m - 1 - k
        r = jax.lax.dynamic_index_in_dim(A, i, keepdims=False)
        xi = (r[m] - jnp.sum(r[:m] * x)) / jax.lax.dynamic_index_in_dim(r, i, keepdims=False)
        return jnp.where(idx == i, xi, x)

    A = jax.lax.fori_loop(0, m - 1, eliminate, jnp.concatenate([K, b[:, None]], axis=1))
    sol = jax.lax.fori_loop(0, m, substitute, jnp.zeros(m, A.dtype))
    return sol[:n], sol[n:]


class SpatialTow(eqx.Module):
    """The spatial slosh tow (see the module docstring for frames and coordinates).

    Attributes:
        params: :class:`TowParams` (``F`` the thrust [N], ``l1`` the tether's rest length).
        line: :class:`TetherLine` (stiffness, damping, mass, collision radius, beads).
        tether: ``"rigid"``, ``"elastic"`` or ``"beads"`` (static).
        gravity: ``"paper"`` (tidal + gravity-gradient torque) or ``"exact"`` (static).
        thrust_along_tether: thrust along the tether's last segment (tug side, pointing
            away from the debris) instead of ``+x0`` (static).
        thrust_profile: :class:`~tether_jax.tow.ThrustProfile` ``F(t)`` [N], or
            ``None`` for the constant ``params.F``.

    The thrust magnitude enters only through :meth:`thrust` ``(t)``.
    """

    params: TowParams
    line: TetherLine = TetherLine()
    tether: str = eqx.field(static=True, default="rigid")
    gravity: str = eqx.field(static=True, default="paper")
    thrust_along_tether: bool = eqx.field(static=True, default=False)
    thrust_profile: ThrustProfile | None = None
    name: ClassVar[str] = "spatial"
    compiler_options: ClassVar[dict] = CLASSIC_EMITTERS  # for its programs (_xla)

    def __check_init__(self):
        if self.tether not in TETHERS:
            raise ValueError(f"`tether` must be one of {list(TETHERS)}, got {self.tether!r}.")
        if self.gravity not in GRAVITIES:
            raise ValueError(f"`gravity` must be one of {list(GRAVITIES)}, got {self.gravity!r}.")
        if self.tether == "beads":
            try:
                mass = float(self.line.tether_mass)
            except Exception:  # traced: cannot be checked here
                mass = 1.0
            if mass <= 0:
                raise ValueError(f"`tether_mass` must be > 0 for the bead tether; got {mass}.")

    # -- sizes and layout -------------------------------------------------------------------
    @property
    def n_beads(self) -> int:
        return self.line.beads if self.tether == "beads" else 0

    @property
    def n_segments(self) -> int:
        """Tether segments carrying a Kelvin-Voigt law (0 for the rigid tether)."""
        return 0 if self.tether == "rigid" else self.n_beads + 1

    @property
    def n_coords(self) -> int:
        return 10 + 3 * self.n_beads

    def thrust(self, t) -> Float[Array, ""]:
        """Thrust magnitude [N] at time ``t`` [s] (the profile's, else ``params.F``)."""
        if self.thrust_profile is None:
            return self.params.F
        return self.thrust_profile(t)

    def _bead_mass(self):
        return self.line.tether_mass / self.n_beads if self.n_beads else jnp.zeros(())

    def total_mass(self):
        p = self.params
        extra = self.line.tether_mass if self.n_beads else 0.0
        return p.m1 + p.m2 + p.m3 + extra

    def masses(self) -> Array:
        """Point masses [kg]: tug, debris, fuel, then the beads."""
        p = self.params
        base = jnp.stack([p.m1, p.m2, p.m3])
        return jnp.concatenate([base, jnp.full(self.n_beads, self._bead_mass())])

    def _split(self, x):
        return x[0:3], x[3:7], x[7:10], x[10:].reshape(self.n_beads, 3)

    # -- kinematics ---------------------------------------------------------------------------
    def positions(self, x: Float[Array, " n"]) -> Float[Array, "bodies 3"]:
        """Tug, debris centre of mass, fuel, beads from the system's centre of mass [m]
        (orbital-frame components)."""
        p = self.params
        d, q, e, u = self._split(x)
        a = quaternion_matrix(q)[:, 0]
        off = [p.x1 * a + d, jnp.zeros(3), p.x3 * a + e]
        off = jnp.concatenate([jnp.stack(off), p.x1 * a[None] + u])
        R2 = -(self.masses() @ off) / self.total_mass()
        return off + R2[None]

    def segments(self, x: Float[Array, " n"]) -> Float[Array, "segments 3"]:
        """Tether segment vectors from the attachment point to the tug [m]."""
        d, _, _, u = self._split(x)
        nodes = jnp.concatenate([jnp.zeros((1, 3)), u, d[None]])
        return nodes[1:] - nodes[:-1]

    def rest_length(self):
        """Rest length of one tether segment [m]."""
        return self.params.l1 / max(self.n_segments, 1)

    def stretch(self, x, xd):
        """Stretch ``s`` [m] and its rate [m/s] of every tether segment."""
        s_fn = lambda x_: jnp.linalg.norm(self.segments(x_), axis=-1) - self.rest_length()
        return jax.jvp(s_fn, (x,), (xd,))

    def switching(self, x, xd):
        """``g = EA s/ls + min(0, c s'/ls)`` [N] per segment: taut iff ``g > 0``."""
        s, sd = self.stretch(x, xd)
        ls = self.rest_length()
        return self.line.EA * s / ls + jnp.minimum(0.0, self.line.tether_damping * sd / ls)

    def constraints(self, x: Float[Array, " n"]) -> Float[Array, " c"]:
        """Holonomic constraints ``g(x) = 0``: ``|q| - 1``, ``|e| - l3`` (and ``|d| - l1``)."""
        d, q, e, _ = self._split(x)
        g = [jnp.linalg.norm(q) - 1.0, jnp.linalg.norm(e) - self.params.l3]
        if self.tether == "rigid":
            g.append(jnp.linalg.norm(d) - self.params.l1)
        return jnp.stack(g)

    # -- mechanics ------------------------------------------------------------------------------
    def lagrangian(self, x: Float[Array, " n"], xd: Float[Array, " n"]) -> Float[Array, ""]:
        """``L = T - U_gravity`` [J] (thrust and tether forces are in :meth:`forces`)."""
        p = self.params
        w0 = p.orbital_rate
        R, Rd = jax.jvp(self.positions, (x,), (xd,))
        V = Rd + w0 * _zcross(R)
        T = 0.5 * jnp.sum(self.masses() * jnp.sum(V * V, axis=-1))
        q, qd = x[3:7], xd[3:7]
        A = quaternion_matrix(q)
        Om = _body_rate(q, qd) + w0 * A[2]  # A^T z0 = third row of A
        T += 0.5 * (p.Jx * Om[0] ** 2 + p.Jy * Om[1] ** 2 + p.Jz * Om[2] ** 2)
        return T - self._gravity(R, A)

    def _gravity(self, R, A):
        p = self.params
        r = p.orbit_radius
        m = self.masses()
        if self.gravity == "paper":
            tidal = -p.mu / (2 * r**3) * jnp.sum(m * (3 * R[:, 1] ** 2 - jnp.sum(R * R, -1)))
            return tidal + _quadrupole3(p, A, jnp.array([0.0, 1.0, 0.0]), r)
        U = -p.mu * jnp.sum(m * tidal_f(R, r))
        X2 = jnp.array([0.0, 1.0, 0.0]) * r + R[1]
        d2 = jnp.linalg.norm(X2)
        return U + _quadrupole3(p, A, X2 / d2, d2)

    def segment_tension(self, x, xd, mode):
        """Kelvin-Voigt tension [N] of each segment in the given taut (1) / slack (0) mode."""
        s, sd = self.stretch(x, xd)
        ls = self.rest_length()
        return mode * (self.line.EA * s + self.line.tether_damping * sd) / ls

    def _thrust_vector(self, t, x):
        F = self.thrust(t)
        if self.thrust_along_tether:
            seg = self.segments(x)[-1]
            return F * seg / jnp.linalg.norm(seg)
        return jnp.array([1.0, 0.0, 0.0]) * F

    def forces(self, t, x, xd, mode) -> Float[Array, " n"]:
        """Non-potential generalised forces: the thrust on the tug and the tether."""
        Fv = self._thrust_vector(t, x)
        Q = jax.vjp(lambda x_: self.positions(x_)[0], x)[1](Fv)[0]
        if self.n_segments:
            T = self.segment_tension(x, xd, mode)
            s_fn = lambda x_: jnp.linalg.norm(self.segments(x_), axis=-1)
            Q = Q - jax.vjp(s_fn, x)[1](T)[0]
        return Q

    def potential(self, x: Float[Array, " n"]) -> Float[Array, ""]:
        """Gravitational potential [J] relative to the centre of mass' own."""
        return self._gravity(self.positions(x), quaternion_matrix(x[3:7]))

    def equations(self, t, x, xd, mode=None):
        """``(M, f)`` of ``M x'' = f + (constraint forces)`` by d'Alembert's principle.

        Point masses: ``M = sum m_i J_i^T J_i``, ``f = -sum m_i J_i^T (J_i' x' + 2 w x R_i'
        + w x (w x R_i))`` with ``J_i = dR_i/dx`` (autodiff) and ``w = w0 z0``; the debris'
        rotation: ``G^T (J Omega' + Omega x J Omega)`` with ``Omega = G q' + A^T w``,
        ``G = dOmega/dq'``; gravity ``-dU/dx`` and :meth:`forces`. The same dynamics as
        Lagrange's equations of :meth:`lagrangian` (tested; they differ only along the
        quaternion's norm, which its constraint absorbs) at a fraction of the cost.
        """
        mode = self._mode(mode)
        w0 = self.params.orbital_rate
        m = self.masses()
        J = jax.jacfwd(self.positions)(x)  # (bodies, 3, n)
        vel = lambda x_: jax.jvp(self.positions, (x_,), (xd,))
        (R, Rd), (_, bias) = jax.jvp(vel, (x,), (xd,))
        acc = bias + 2.0 * w0 * _zcross(Rd) + w0 * w0 * _zcross(_zcross(R))
        # products and sums, not einsum's dots: see _kkt_solve
        mJ = m[:, None, None] * J
        M = jnp.sum(mJ[..., :, None] * J[..., None, :], axis=(0, 1))
        f = -jnp.sum(mJ * acc[..., None], axis=(0, 1))
        q, qd = x[3:7], xd[3:7]
        Jb = jnp.stack([self.params.Jx, self.params.Jy, self.params.Jz])
        om = lambda q_, qd_: _body_rate(q_, qd_) + w0 * quaternion_matrix(q_)[2]
        G = jax.jacfwd(om, argnums=1)(q, qd)
        Om, Om_dot0 = jax.jvp(lambda q_: om(q_, qd), (q,), (qd,))  # Omega' at q'' = 0
        M = M.at[3:7, 3:7].add(G.T @ (Jb[:, None] * G))
        f = f.at[3:7].add(-G.T @ (Jb * Om_dot0 + jnp.cross(Om, Jb * Om)))
        f = f - jax.grad(self.potential)(x) + self.forces(t, x, xd, mode)
        return M, f

    def constraint_terms(self, x, xd):
        """``(C, gamma)`` of the constraints' acceleration condition ``C x'' = -gamma``.

        ``C = dg/dx``; ``gamma = (d/dt C) x' + 2 a g' + a^2 g``: Baumgarte stabilisation
        at the rate ``a = BAUMGARTE_RATE``, so that the drift obeys
        ``g'' + 2 a g' + a^2 g = 0`` (exact motions, where ``g = g' = 0``, are unchanged).
        """
        C = jax.jacfwd(self.constraints)(x)
        gdot = lambda x_: jax.jvp(self.constraints, (x_,), (xd,))
        (g, gd), (_, gamma) = jax.jvp(gdot, (x,), (xd,))
        a = BAUMGARTE_RATE
        return C, gamma + 2.0 * a * gd + a * a * g

    def accelerations(self, t, x, xd, mode=None):
        """``(x'', lambda)``: accelerations and constraint multipliers (constraint
        force ``-C^T lambda``; the last multiplier of the rigid tether is its tension [N]).

        By autodiff at every call (the reference definition): :meth:`equations`,
        :meth:`constraint_terms` and one linear solve of the KKT system
        ``[[M, C^T], [C, 0]] (x'', lambda) = (f, -gamma)``.
        """
        return _accelerations(self, jnp.asarray(t, float), jnp.asarray(x, float),
                              jnp.asarray(xd, float), mode)

    def lean_accelerations(self, t, x, xd, mode=None):
        """:meth:`accelerations` from the KKT system generated (SymPy, CSE) from the same
        definitions (:mod:`tether_jax.tow._spatial_lean`, held to them by a test);
        rigid and elastic tethers only.

        Not the default: no faster per evaluation than the autodiff definitions, and a
        reverse-mode design program through it compiles slower (docs/performance.md,
        section "Spatial: tried, not kept").
        """
        if self.tether == "beads":
            raise ValueError("`lean_accelerations`: the bead tether has no generated "
                             "equations (tether must be 'rigid' or 'elastic').")
        fn = getattr(_spatial_lean, f"{self.tether}_{self.gravity}")
        out = fn(x, xd, self.params, self.line, self._thrust_vector(t, x), self._mode(mode))
        k = self.n_coords + (3 if self.tether == "rigid" else 2)
        K = jnp.stack(jnp.broadcast_arrays(*out[: k * k])).reshape(k, k)
        return _kkt_solve(K, jnp.stack(out[k * k:]), self.n_coords)

    def _mode(self, mode):
        return jnp.ones(self.n_segments) if mode is None else mode

    def vector_field(self, t, y, mode=None):
        """``d(x, x')/dt`` for diffrax; ``mode``: taut (1) / slack (0) per tether segment."""
        x, xd = y
        return xd, self.accelerations(t, x, xd, mode)[0]

    def tension(self, t, x, xd, mode=None) -> Float[Array, ""]:
        """Tether tension at the tug [N] (rigid: the constraint force, may be <= 0)."""
        if self.tether == "rigid":
            return self.accelerations(t, x, xd)[1][-1]
        return self.segment_tension(x, xd, self._mode(mode))[-1]

    def signed_tension(self, t, x, xd, mode=None) -> Float[Array, ""]:
        """Tension at the tug [N] where it is taut, and where it is slack the switching
        function ``g = EA s/ls + min(0, c s'/ls) <= 0`` (:meth:`switching`): continuous
        through a switch, negative by how far the tether is from taut (rigid: the
        constraint force, :meth:`tension`)."""
        if self.tether == "rigid":
            return self.tension(t, x, xd)
        s, sd = self.stretch(x, xd)
        s, sd, ls = s[-1], sd[-1], self.rest_length()
        EA, c = self.line.EA, self.line.tether_damping
        taut = self._mode(mode)[-1] > 0.5
        slack = EA * s / ls + jnp.minimum(0.0, c * sd / ls)
        return jnp.where(taut, (EA * s + c * sd) / ls, slack)

    def tug_debris_distance(self, x) -> Float[Array, ""]:
        R = self.positions(x)
        return jnp.linalg.norm(R[0] - R[1])

    def jacobi(self, t, x, xd) -> Float[Array, ""]:
        """Jacobi integral [J]: ``x'.dL/dx' - L + sum 1/2 k max(0, s)^2 - F x_tug``.

        Conserved for a constant thrust along ``+x0`` without tether damping, through
        slack and snap. Equal to the planar models' energy for planar motion.
        """
        # x'.dL/dx' = d/ds L(x, s x') at s = 1 (forward mode: the same value as
        # lagrangian.energy's gradient, quicker to compile; docs/performance.md)
        L0, xd_dL = jax.jvp(lambda s: self.lagrangian(x, s * xd), (1.0,), (1.0,))
        h = xd_dL - L0
        if self.n_segments:
            s, _ = self.stretch(x, xd)
            h += 0.5 * self.line.EA / self.rest_length() * jnp.sum(jnp.maximum(s, 0.0) ** 2)
        return h - self.thrust(t) * self.positions(x)[0, 0]

    # -- planar-compatible angles and initial state ------------------------------------------
    def angles(self, x) -> Float[Array, " 5"]:
        """``(theta, alpha, phi, beta, chi)`` [rad] of a coordinate vector.

        ``alpha``/``beta``: in-plane angle from ``+x0`` and out-of-plane angle (toward
        ``+z0``) of the chord from the attachment point to the tug; ``theta = psi - alpha``
        with ``psi`` the in-plane angle of the debris axis; ``phi``/``chi``: the fuel
        bob's angle from ``-b_x`` about ``b_z`` and out of the debris' ``b_x b_y`` plane.
        For planar motion these are the planar models' ``(theta, alpha, phi)`` and
        ``beta = chi = 0``.
        """
        d, q, e, _ = self._split(x)
        A = quaternion_matrix(q)
        psi = jnp.arctan2(A[1, 0], A[0, 0])
        alpha = jnp.arctan2(d[1], d[0])
        beta = jnp.arctan2(d[2], jnp.hypot(d[0], d[1]))
        eb = A.T @ e
        phi = jnp.arctan2(-eb[1], -eb[0])
        chi = jnp.arctan2(eb[2], jnp.hypot(eb[0], eb[1]))
        theta = jnp.mod(psi - alpha + jnp.pi, 2 * jnp.pi) - jnp.pi
        return jnp.stack([theta, alpha, phi, beta, chi])

    def place(self, angles0, rates0, chord):
        """State ``(x, x')`` from ``(theta, alpha, phi, beta, chi)`` and the rates
        ``(theta', alpha', phi', beta')`` with the tug at ``chord`` [m] from the
        attachment point (beads evenly along the straight chord, moving with it)."""
        th, al, ph, be, ch = (angles0[i] for i in range(5))
        thd, ald, phd, bed = (rates0[i] for i in range(4))
        psi, psid = th + al, thd + ald
        q = jnp.stack([jnp.cos(psi / 2), 0.0 * psi, 0.0 * psi, jnp.sin(psi / 2)])
        qd = 0.5 * psid * jnp.stack([-jnp.sin(psi / 2), 0.0 * psi, 0.0 * psi, jnp.cos(psi / 2)])
        d, dd = jax.jvp(lambda a, b: chord * _dir(a, b), (al, be), (ald, bed))
        A, Ad = jax.jvp(quaternion_matrix, (q,), (qd,))
        eb, ebd = jax.jvp(lambda f: self.params.l3 * _fuel_body(f, ch), (ph,), (phd,))
        e, ed = A @ eb, Ad @ eb + A @ ebd
        k = jnp.arange(1, self.n_beads + 1)[:, None] / (self.n_beads + 1)
        x = jnp.concatenate([d, q, e, (k * d[None]).ravel()])
        xd = jnp.concatenate([dd, qd, ed, (k * dd[None]).ravel()])
        return x, xd

    def initial_state(self, angles0, rates0, stretch0=None):
        """Initial ``(x, x')`` (see :func:`simulate_spatial` for the conventions).

        The elastic and bead tethers start stretched by ``stretch0`` [m] (total), by
        default (``None`` or NaN) ``T0 l1 / EA`` with ``T0`` the rigid tether's tension in
        the same state.
        """
        angles0 = jnp.asarray(angles0, float)
        rates0 = jnp.asarray(rates0, float)
        l1 = self.params.l1
        if self.tether == "rigid":
            return self.place(angles0, rates0, l1)
        rigid = SpatialTow(self.params, self.line, "rigid", self.gravity,
                           self.thrust_along_tether, self.thrust_profile)
        x, xd = rigid.place(angles0, rates0, l1)
        default = rigid.tension(0.0, x, xd) * l1 / self.line.EA
        stretch0 = default if stretch0 is None else jnp.where(jnp.isnan(stretch0), default, stretch0)
        return self.place(angles0, rates0, l1 + stretch0)


@eqx.filter_jit
def _accelerations(model: SpatialTow, t, x, xd, mode):
    """The body of :meth:`SpatialTow.accelerations`, under ``jit``: JAX traces it once per
    signature and reuses the trace wherever a program calls it again (a spatial solve
    does from six places: the segments' fields, the events, the monitor, the tension),
    which shortens tracing and lowering, not XLA's compile (docs/performance.md, section
    "Compile: spatial tow"). XLA inlines the call."""
    M, f = model.equations(t, x, xd, mode)
    C, gamma = model.constraint_terms(x, xd)
    m = C.shape[0]
    K = jnp.block([[M, C.T], [C, jnp.zeros((m, m))]])
    return _kkt_solve(K, jnp.concatenate([f, -gamma]), M.shape[0])
