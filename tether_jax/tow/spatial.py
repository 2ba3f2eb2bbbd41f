"""The spatial slosh tow: 3-D attitude, spherical fuel pendulum, rigid/elastic/bead tether.

Same definitions as the planar models (:mod:`tether_jax.tow.models`), extended to three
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

import functools
from typing import ClassVar

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Array, Bool, Float, Int

from .._compile import CLASSIC_EMITTERS, options_jit
from .._config import require_x64
from .._validation import format_range
from . import _spatial_lean
from .models import _tidal_f
from .params import TowParams
from .thrust import ThrustProfile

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
        thrust_profile: :class:`~tether_jax.tow.thrust.ThrustProfile` ``F(t)`` [N], or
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
    compiler_options: ClassVar[dict] = CLASSIC_EMITTERS  # for its programs (_compile)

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
        U = -p.mu * jnp.sum(m * _tidal_f(R, r))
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

        Not the default: measured no faster per evaluation (rigid 17.8 vs 13.4 us,
        elastic 10.4 vs 11.4 us), and a reverse-mode design program through it compiles
        2x slower (docs/performance.md, "Spatial tow").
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

    def tug_debris_distance(self, x) -> Float[Array, ""]:
        R = self.positions(x)
        return jnp.linalg.norm(R[0] - R[1])

    def jacobi(self, t, x, xd) -> Float[Array, ""]:
        """Jacobi integral [J]: ``x'.dL/dx' - L + sum 1/2 k max(0, s)^2 - F x_tug``.

        Conserved for a constant thrust along ``+x0`` without tether damping, through
        slack and snap. Equal to the planar models' energy for planar motion.
        """
        # x'.dL/dx' = d/ds L(x, s x') at s = 1 (forward mode: the same value as
        # lagrangian.energy's gradient, at about half its compile time)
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


# -- simulation ----------------------------------------------------------------------------------


class SpatialTowResult(eqx.Module):
    """A spatial-tow trajectory with its slack / snap record.

    Attributes:
        ts: save times [s] ``(times,)``.
        x, xd: coordinates and rates ``(times, n)`` (see :class:`SpatialTow`).
        angles: ``(theta, alpha, phi, beta, chi)`` [rad] ``(times, 5)``.
        tension: tension at the tug [N] ``(times,)`` (rigid: may be <= 0 = slack).
        tug_debris_distance: [m] ``(times,)``.
        jacobi: Jacobi integral [J] ``(times,)``.
        constraint_drift: ``max |g(x)|`` over the save times ([1] for ``|q| - 1``, [m] else).
        max_tension, max_tension_time: the largest tension [N] and when [s], located on
            the solution between solver steps (cubic Hermite on the tension and its rate).
        min_distance, min_distance_time: the smallest tug-debris distance [m], likewise.
        slack: the tension reached 0 (rigid: ``T <= 0``; elastic: a slack interval).
        slack_time: first time [s] the tension reaches 0 (NaN if never).
        collision: ``min_distance < collision_radius``.
        segment_start, segment_end, segment_taut, segment_max_tension: the integration
            segments between located switches (padded with NaN / False): start and end
            [s], whether the tug's segment is taut, the peak tension in it [N].
        num_segments: segments used; success: reached ``t_end`` (within the segment
            budget); num_steps: solver steps in all.
    """

    ts: Float[Array, " times"]
    x: Float[Array, "times n"]
    xd: Float[Array, "times n"]
    angles: Float[Array, "times 5"]
    tension: Float[Array, " times"]
    tug_debris_distance: Float[Array, " times"]
    jacobi: Float[Array, " times"]
    constraint_drift: Float[Array, ""]
    max_tension: Float[Array, ""]
    max_tension_time: Float[Array, ""]
    min_distance: Float[Array, ""]
    min_distance_time: Float[Array, ""]
    slack: Bool[Array, ""]
    slack_time: Float[Array, ""]
    collision: Bool[Array, ""]
    segment_start: Float[Array, " segs"]
    segment_end: Float[Array, " segs"]
    segment_taut: Bool[Array, " segs"]
    segment_max_tension: Float[Array, " segs"]
    num_segments: Int[Array, ""]
    success: Bool[Array, ""]
    num_steps: Int[Array, ""]


@eqx.filter_jit
def _accelerations(model: SpatialTow, t, x, xd, mode):
    """The body of :meth:`SpatialTow.accelerations`, under ``jit``: JAX traces it once per
    signature and reuses the trace wherever a program calls it again (a spatial solve
    does from six places: the segments' fields, the events, the monitor, the tension);
    the elastic case's trace and lowering took 2.1 s instead of 3.0 s, XLA's compile
    unchanged (docs/performance.md). XLA inlines the call."""
    M, f = model.equations(t, x, xd, mode)
    C, gamma = model.constraint_terms(x, xd)
    m = C.shape[0]
    K = jnp.block([[M, C.T], [C, jnp.zeros((m, m))]])
    return _kkt_solve(K, jnp.concatenate([f, -gamma]), M.shape[0])


def _hermite_extreme(ta, tb, fa, fb, da, db, sign):
    """Largest ``sign * f`` of the cubic Hermite interpolant on each ``[ta, tb]``.

    Returns ``(value, time)`` per interval (``sign = +1`` max, ``-1`` min); finite, and
    with finite derivatives, also where an input is not (the unused step slots: the caller
    masks them, and a reverse pass multiplies their zero cotangents by these derivatives).
    """
    fin = functools.reduce(jnp.logical_and, map(jnp.isfinite, (ta, tb, fa, fb, da, db)))
    ta, tb = jnp.where(fin, ta, 0.0), jnp.where(fin, tb, 1.0)
    fa, fb, da, db = (jnp.where(fin, v, 0.0) for v in (fa, fb, da, db))
    h = jnp.where(tb > ta, tb - ta, 1.0)
    ga, gb, ma, mb = sign * fa, sign * fb, sign * da * h, sign * db * h
    # p(s) = ga + ma s + c2 s^2 + c3 s^3 on s in [0, 1]; p'(s) = ma + 2 c2 s + 3 c3 s^2
    c2 = -3 * ga + 3 * gb - 2 * ma - mb
    c3 = 2 * ga - 2 * gb + ma + mb
    a2, a1 = 3 * c3, 2 * c2
    disc = a1**2 - 4 * a2 * ma
    pos = disc > 0
    sq = jnp.where(pos, jnp.sqrt(jnp.where(pos, disc, 1.0)), 0.0)
    lin = a2 == 0
    den = jnp.where(lin, 1.0, 2 * a2)
    r1 = jnp.where(lin, -ma / jnp.where(a1 == 0, 1.0, a1), (-a1 + sq) / den)
    r2 = jnp.where(lin, -1.0, (-a1 - sq) / den)
    cand = jnp.stack([jnp.zeros_like(ga), jnp.ones_like(ga), r1, r2], -1)
    ok = (cand >= 0) & (cand <= 1) & (disc >= 0)[..., None]
    ok = ok.at[..., :2].set(True)
    cs = jnp.where(ok, cand, 0.0)
    val = ga[..., None] + cs * (ma[..., None] + cs * (c2[..., None] + cs * c3[..., None]))
    val = jnp.where(ok, val, -jnp.inf)
    k = jnp.argmax(val, -1)
    best = jnp.take_along_axis(val, k[..., None], -1)[..., 0]
    s_best = jnp.take_along_axis(cs, k[..., None], -1)[..., 0]
    return sign * best, ta + s_best * h


def _parabola_vertex(t, f):
    """Vertex ``(value, time)`` of the parabola through three points ``t[i], f[i]``
    (the middle value and time when the three are collinear, the vertex falls outside or
    a point is not finite; derivatives finite in every case, as :func:`_hermite_extreme`)."""
    mid = f[1], t[1]
    fin = jnp.all(jnp.isfinite(f)) & jnp.all(jnp.isfinite(t)) & (t[1] > t[0]) & (t[2] > t[1])
    t, f = jnp.where(fin, t, jnp.arange(3.0)), jnp.where(fin, f, 0.0)
    d1 = (f[1] - f[0]) / (t[1] - t[0])
    d2 = (f[2] - f[1]) / (t[2] - t[1])
    c = (d2 - d1) / (t[2] - t[0])  # second divided difference
    safe = jnp.where(c == 0, 1.0, c)
    tv = 0.5 * (t[0] + t[1]) - d1 / (2 * safe)
    ok = fin & (c != 0) & (tv >= t[0]) & (tv <= t[2])
    fv = f[0] + d1 * (tv - t[0]) + c * (tv - t[0]) * (tv - t[1])
    return jnp.where(ok, fv, mid[0]), jnp.where(ok, tv, mid[1])


def _monitor(model, t, y, mode):
    """Tension at the tug, tug-debris distance and its rate at one state."""
    x, xd = y
    dist, ddist = jax.jvp(model.tug_debris_distance, (x,), (xd,))
    return jnp.stack([model.tension(t, x, xd, mode), dist, ddist])


GRAZE_RATE = 1e-6  # [m/s]: the graze check stops a slack segment where s' = -GRAZE_RATE


def _leaf_sum(fn):
    def summed(y, args):
        f, aux = fn(y, args)
        return sum(jax.tree.leaves(f)), aux

    return summed


class _EventBisection(optx.Bisection):
    """:class:`optimistix.Bisection` for a diffrax event with several conditions: diffrax
    hands the root finder one value per condition, the triggered one's value and zeros
    (all of them scalars), and this bisects their sum."""

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        scalar = jax.ShapeDtypeStruct((), jax.tree.leaves(f_struct)[0].dtype)
        return super().init(_leaf_sum(fn), y, args, options, scalar, aux_struct, tags)

    def step(self, fn, y, args, options, state, tags):
        return super().step(_leaf_sum(fn), y, args, options, state, tags)

    def terminate(self, fn, y, args, options, state, tags):
        return super().terminate(_leaf_sum(fn), y, args, options, state, tags)


class _KnotPID(dfx.PIDController):
    """diffrax's PID controller whose proposed step sizes carry no derivative (as its own
    step-size factor): a step that ends on a thrust kink moves with that knot, and the
    steps after it shift with it instead of inheriting the derivative of its size, which
    diffrax's does, multiplied from step to step (through located switches that put the
    derivatives 0.2-0.4 % off in forward mode and 1-8 % in reverse; now within 1e-5 of
    central differences in both)."""

    def adapt_step_size(self, t0, t1, *args, **kwargs):
        keep, t0n, t1n, jump, state, result = super().adapt_step_size(t0, t1, *args, **kwargs)
        return keep, t0n, t0n + jax.lax.stop_gradient(t1n - t0n), jump, state, result


@eqx.filter_jit
def _simulate(model, y0, mode0, ts, rtol, atol, max_steps, max_segments, adjoint):
    t_end = ts[-1]
    n_seg = model.n_segments
    # steps end at the thrust profile's kinks (ThrustProfile.kinks; a smooth F(t) such as
    # the tow design's ThrustRamp has none): rigid, 3 kinks in 150 s: 17 steps instead of
    # 90, and the derivatives with respect to the knots 1.4e-9 off instead of 9.3e-5
    kinks = getattr(model.thrust_profile, "kinks", None)
    ctrl = _KnotPID(rtol=rtol, atol=atol)
    if kinks is not None:
        ctrl = dfx.ClipStepSizeController(ctrl, step_ts=kinks())
    adjoint = dfx.ForwardMode() if adjoint == "forward" else dfx.RecursiveCheckpointAdjoint()
    term = dfx.ODETerm(model.vector_field)
    if n_seg:
        # one condition for all segments: the smallest mode-signed switching function;
        # it crosses zero downward when any segment changes between taut and slack.
        # Bisection on the step's dense output: with damping, g has a kink where the
        # stretch rate changes sign, on which Newton's method can cycle (it did: EA = 1e4,
        # c = 1000 N s, started slack, failed at t = 96.9 s); it stops when the bracket is
        # below 1e-9 s and |g| below 1e-9 N. flip=True: the condition decreases through the
        # root (and, in members of a vmapped batch where no event fired, diffrax hands the
        # root finder t_next - t, which has no sign change: no bracket check)
        switch = lambda t, y, args, **kw: jnp.min((2.0 * args - 1.0) * model.switching(*y))
        # the graze check: diffrax sees a condition at step ends only, and a slack segment
        # (free flight: long steps) can step over a brief contact whose two roots fall in
        # one step (it did: a 2.6 s contact, peak tension 0.01 N, inside a 3.5 s step of the
        # burn's coast: J 25 % off). Each slack segment's stretch rate s' crosses
        # -GRAZE_RATE just after each maximum of its stretch: the solve stops there, and a
        # stretch s > 0 at that stop means a contact was stepped over: the segment is re-run
        # to end at that stop, whose last step brackets the contact's start.
        graze = tuple(
            (lambda t, y, args, j=j, **kw:
             jnp.where(args[j] < 0.5, model.stretch(*y)[1][j] + GRAZE_RATE, 1.0))
            for j in range(n_seg))
        event = dfx.Event((switch, graze), _EventBisection(rtol=1e-14, atol=1e-9, flip=True),
                          direction=False)
    else:
        event = None

    def active(carry):
        t0, y, mode, done, nsteps, acc, retry = carry
        t0 = jnp.where(done, t_end, t0)
        stop = jnp.minimum(t_end, retry)  # a re-run segment ends (a step) at `retry`
        saveat = dfx.SaveAt(
            subs=[
                dfx.SubSaveAt(ts=jnp.clip(ts, t0, stop)),
                dfx.SubSaveAt(t1=True),
                dfx.SubSaveAt(steps=True, fn=lambda t, y, m: _monitor(model, t, y, m)),
            ]
        )
        sol = dfx.diffeqsolve(
            term, dfx.Dopri8(), t0, stop, None, y, args=mode, saveat=saveat,
            stepsize_controller=ctrl, max_steps=max_steps, throw=False, event=event,
            adjoint=adjoint,
        )
        t1 = sol.ts[1][0]
        y1 = jax.tree.map(lambda a: a[0], sol.ys[1])
        ok = dfx.is_successful(sol.result) | dfx.is_event(sol.result)
        if n_seg:
            fired_switch, fired_graze = sol.event_mask
            fired_switch = fired_switch & ~done
            fired_graze = jnp.any(jnp.stack(fired_graze)) & ~done
            g1 = model.switching(*y1)
            missed = fired_graze & jnp.any((mode < 0.5) & (g1 > 0))
            rerun = missed & ~jnp.isfinite(retry)  # re-run once; after that, switch at t1
            flip = fired_switch | (missed & ~rerun)
            j = jnp.where(fired_switch, jnp.argmin(jnp.abs(g1)),
                          jnp.argmax(jnp.where(mode < 0.5, g1, -jnp.inf)))
            new_mode = jnp.where(flip, mode.at[j].set(1.0 - mode[j]), mode)
        else:
            rerun, new_mode = jnp.array(False), mode
        # save grid: the points inside [t0, t1] belong to this segment
        inside = (ts >= t0) & (ts <= t1) & ~done & ~rerun
        x_acc, xd_acc, mode_acc = acc
        x_acc = jnp.where(inside[:, None], sol.ys[0][0], x_acc)
        xd_acc = jnp.where(inside[:, None], sol.ys[0][1], xd_acc)
        mode_acc = jnp.where(inside[:, None], mode[None], mode_acc) if n_seg else mode_acc
        # step ends of this segment: peak tension (parabola through the largest step-end
        # value and its neighbours) and closest approach (cubic Hermite on distance, rate)
        tm, mon = sol.ts[2], sol.ys[2]
        valid = jnp.isfinite(tm) & (tm <= t1)
        T = jnp.where(valid, mon[:, 0], -jnp.inf)
        k = jnp.clip(jnp.argmax(T), 1, tm.shape[0] - 2)
        nb = jnp.stack([k - 1, k, k + 1])
        Tv, tTv = _parabola_vertex(tm[nb], T[nb])
        Tk, tk = T[jnp.argmax(T)], tm[jnp.argmax(T)]
        Tmax, tTmax = jnp.where(Tv > Tk, Tv, Tk), jnp.where(Tv > Tk, tTv, tk)
        ta, tb, a, b = tm[:-1], tm[1:], mon[:-1], mon[1:]
        pair = valid[:-1] & valid[1:] & (tb > ta)
        dmin, tdmin = _hermite_extreme(ta, tb, a[:, 1], b[:, 1], a[:, 2], b[:, 2], -1.0)
        dmin = jnp.where(pair, dmin, jnp.inf)
        idd = jnp.argmin(dmin)
        # first step end with T <= 0 after one with T > 0 (rigid tether): parabola root
        cross = pair & (a[:, 0] > 0) & (b[:, 0] <= 0)
        ic = jnp.argmax(cross)
        tc = _first_root(tm[jnp.stack([ic, ic + 1, jnp.minimum(ic + 2, tm.shape[0] - 1)])],
                         mon[jnp.stack([ic, ic + 1, jnp.minimum(ic + 2, tm.shape[0] - 1)]), 0])
        empty = done | rerun  # no record: finished, or a re-run follows
        tc = jnp.where(jnp.any(cross) & ~empty, tc, jnp.inf)
        taut = mode[-1] > 0.5 if n_seg else jnp.array(True)
        nan = jnp.nan
        rec = (
            jnp.where(empty, nan, t0), jnp.where(empty, nan, t1), taut & ~empty,
            jnp.where(empty, nan, Tmax), jnp.where(empty, nan, tTmax),
            jnp.where(empty, nan, dmin[idd]), jnp.where(empty, nan, tdmin[idd]), tc,
        )
        finished = done | (t1 >= t_end) | ~ok
        nsteps = nsteps + jnp.where(done, 0, sol.stats["num_steps"])
        # a re-run starts again from this segment's start and ends at t1
        keep = lambda new, old: jax.tree.map(lambda u, v: jnp.where(rerun, v, u), new, old)
        carry = (keep(t1, t0), keep(y1, y), new_mode, finished & ~rerun, nsteps,
                 (x_acc, xd_acc, mode_acc), jnp.where(rerun, t1, jnp.inf))
        return carry, (rec, ok | done)

    def skip(carry):  # after t_end: nothing to integrate (a real branch unless vmapped)
        nan, f = jnp.full((), jnp.nan), jnp.array(False)
        return carry, ((nan, nan, f, nan, nan, nan, nan, jnp.full((), jnp.inf)), jnp.array(True))

    def segment(carry, _):
        return jax.lax.cond(carry[3], skip, active, carry)

    nx = y0[0].shape[0]
    nan_grid = jnp.full((ts.shape[0], nx), jnp.nan)
    acc0 = (nan_grid, nan_grid, jnp.ones((ts.shape[0], max(n_seg, 1))))
    carry0 = (ts[0], y0, mode0, jnp.array(False), jnp.zeros((), int), acc0,
              jnp.full((), jnp.inf))
    carry, (rec, oks) = jax.lax.scan(segment, carry0, None, length=max_segments)
    t_last, _, _, done, nsteps, (xs, xds, modes), _ = carry
    # the segments in order, the unused and re-run iterations' empty records last
    order = jnp.argsort(~jnp.isfinite(rec[0]), stable=True)
    rec = jax.tree.map(lambda a: a[order], rec)
    return rec, xs, xds, modes, done & jnp.all(oks) & (t_last >= t_end), nsteps


def _first_root(t, f):
    """Root in ``[t0, t1]`` of the parabola through three points with ``f0 > 0 >= f1``
    (the chord's root when the third point is not finite; points that are not finite are
    replaced first, so that the derivatives stay finite, as :func:`_hermite_extreme`)."""
    third = jnp.isfinite(f[2]) & jnp.isfinite(t[2])
    fin = jnp.isfinite(t) & jnp.isfinite(f)
    t, f = jnp.where(fin, t, jnp.arange(3.0)), jnp.where(fin, f, 0.0)
    d1 = (f[1] - f[0]) / jnp.where(t[1] != t[0], t[1] - t[0], 1.0)
    den = jnp.where(t[2] > t[1], t[2] - t[0], 1.0)
    c = jnp.where(t[2] > t[1], ((f[2] - f[1]) / jnp.where(t[2] > t[1], t[2] - t[1], 1.0) - d1) / den, 0.0)
    lin = t[0] - f[0] / jnp.where(d1 == 0, 1.0, d1)

    def body(_, lohi):
        lo, hi = lohi
        mid = 0.5 * (lo + hi)
        pos = f[0] + d1 * (mid - t[0]) + c * (mid - t[0]) * (mid - t[1]) > 0
        return jnp.where(pos, mid, lo), jnp.where(pos, hi, mid)

    lo, hi = jax.lax.fori_loop(0, 60, body, (t[0], t[1]))
    root = 0.5 * (lo + hi)
    return jnp.where(third, root, lin)


def simulate_spatial(
    params: TowParams,
    angles0=(0.0, 0.0, 0.0, 0.0, 0.0),
    rates0=(0.0, 0.0, 0.0, 0.0),
    *,
    line: TetherLine | None = None,
    tether: str = "rigid",
    gravity: str = "paper",
    thrust_along_tether: bool = False,
    stretch0=None,
    thrust_profile: ThrustProfile | None = None,
    t_end: float = 3000.0,
    n_out: int = 301,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_steps: int = 100_000,
    max_segments: int = 64,
    throw: bool = False,
    adjoint: str = "reverse",
) -> SpatialTowResult:
    """Simulate the spatial tow from initial angles.

    Args:
        params: :class:`TowParams`.
        angles0: ``(theta, alpha, phi, beta, chi)`` [rad] at ``t = 0``: the debris axis
            in the orbital plane at ``theta + alpha`` from ``+x0``; the tether leaving the
            attachment point at ``alpha`` in the plane and ``beta`` out of it (toward
            ``+z0``); the fuel at ``phi`` in the debris' plane and ``chi`` out of it.
        rates0: ``(theta', alpha', phi', beta')`` [rad/s]: ``theta'`` turns the debris
            about ``z0`` at fixed ``alpha, beta, phi``; everything else at rest in the
            orbital frame.
        line: :class:`TetherLine` (default values when ``None``).
        tether: ``"rigid"``, ``"elastic"`` or ``"beads"``.
        gravity: ``"paper"`` or ``"exact"``.
        thrust_along_tether: thrust along the tether instead of ``+x0``.
        stretch0: initial total stretch [m] of an elastic or bead tether (default: the
            rigid tether's tension in the same state, ``T0 l1 / EA``; NaN means the same);
            ignored for rigid.
        thrust_profile: :class:`~tether_jax.tow.thrust.ThrustProfile` ``F(t)``
            replacing the constant ``params.F`` (traced: new knot values do not recompile).
        t_end, n_out: ``n_out`` equally spaced save times from 0 to ``t_end`` [s].
        rtol, atol: error control (Dopri8).
        max_steps: step budget per segment; max_segments: budget of segments between
            taut/slack switches (static). Running out of either gives ``success=False``.
        throw: raise when the run does not reach ``t_end`` (``success=False``: segment or
            step budget, step-size failure): a ``RuntimeError`` naming the budget, or, when
            traced (inside ``jit``/``vmap``/``grad``), an :func:`equinox.error_if` error.
        adjoint: how the solve is differentiated (static): ``"reverse"`` (``jax.grad``,
            ``jacrev``, ``vjp``: diffrax's recursive checkpointing) or ``"forward"``
            (``jax.jvp``, ``jacfwd`` only: diffrax's ``ForwardMode``). The same solution;
            with few inputs forward mode is the cheaper (the burn design's Jacobian in 6
            variables: 63-74 instead of 133-188 ms, first call 18-20 instead of 42-44 s;
            docs/performance.md). A thrust profile's kinks end steps
            (:meth:`~tether_jax.tow.thrust.ThrustProfile.kinks`), so that derivatives in
            its knots are as accurate as the solution.

    Returns:
        :class:`SpatialTowResult`.

    Called outside any JAX transformation, it compiles its program with
    :data:`COMPILER_OPTIONS` (XLA's classic CPU emitters: 3.4 s to compile instead of 4.7 s,
    as fast to run); under a caller's ``jit`` or ``vmap``, pass them to that ``jax.jit``
    (the spatial design problems and sweeps do: :mod:`tether_jax._compile`).

    Example:
        >>> import tether_jax as tj
        >>> res = tj.tow.simulate_spatial(tj.tow.TowParams(l1=30.0, F=2.0),
        ...     [0.1, 0.3, 0.0, 0.05, 0.0], t_end=100.0, n_out=3)
        >>> bool(res.success), res.angles.shape
        (True, (3, 5))
    """
    require_x64()
    if not isinstance(n_out, int) or n_out < 2:
        raise ValueError(f"`n_out` must be an int >= 2, got {n_out!r}.")
    if not isinstance(max_segments, int) or max_segments < 1:
        raise ValueError(f"`max_segments` must be an int >= 1, got {max_segments!r}.")
    if adjoint not in ADJOINTS:
        raise ValueError(f"`adjoint` must be 'reverse' or 'forward', got {adjoint!r}.")
    angles0 = jnp.asarray(angles0, dtype=float)
    rates0 = jnp.asarray(rates0, dtype=float)
    if angles0.shape != (5,):
        raise ValueError("`angles0` must have shape (5,): (theta, alpha, phi, beta, chi).")
    if rates0.shape != (4,):
        raise ValueError("`rates0` must have shape (4,): (theta', alpha', phi', beta').")
    model = SpatialTow(params, TetherLine() if line is None else line, tether, gravity,
                       thrust_along_tether, thrust_profile)
    # strong float64 leaves: parameters built from Python floats (weakly typed) and from
    # arrays share one compiled program
    model = jax.tree.map(lambda a: jnp.asarray(a, float) if eqx.is_inexact_array(a) else a,
                         model)
    stretch0 = jnp.asarray(jnp.nan if stretch0 is None else stretch0, float)  # NaN: default
    # t_end and the tolerances are traced and `throw` is checked on the result, so new
    # values of any of them reuse the compiled program
    max_segments = max_segments if model.n_segments else 1
    res = _run(model, angles0, rates0, stretch0, jnp.asarray(t_end, float), n_out,
               jnp.asarray(rtol, float), jnp.asarray(atol, float), max_steps, max_segments,
               adjoint)
    if not throw:
        return res
    what = ("simulate_spatial did not reach t_end (segment budget max_segments, step budget "
            "max_steps, or a step-size failure)")
    try:
        ok = bool(res.success)
    except jax.errors.ConcretizationTypeError:  # traced (inside jit/vmap/grad)
        return eqx.error_if(res, ~res.success, what)
    if not ok:
        n, end = int(res.num_segments), float(np.nanmax(np.asarray(res.segment_end)))
        if model.n_segments and n >= max_segments:
            why = (f"the segment budget max_segments = {max_segments} (taut/slack switches) "
                   f"ran out at t = {end:g} s (or its last segment hit max_steps = "
                   f"{max_steps})")
        else:
            why = (f"the solver stopped at t = {end:g} s (step budget max_steps = {max_steps} "
                   f"per segment, or a step-size failure)")
        raise RuntimeError(f"simulate_spatial did not reach t_end = {float(t_end):g} s: {why}.")
    return res


# XLA's options for the spatial tow's programs (tether_jax._compile; figures:
# simulate_spatial's docstring and docs/performance.md)
COMPILER_OPTIONS = CLASSIC_EMITTERS


@options_jit  # the spatial tow's compiler options at the top level (_compile)
def _run(model, angles0, rates0, stretch0, t_end, n_out, rtol, atol, max_steps, max_segments,
         adjoint):
    ts = jnp.linspace(0.0, t_end, n_out)
    y0 = model.initial_state(angles0, rates0, stretch0)
    n_seg = model.n_segments
    mode0 = (model.switching(*y0) > 0).astype(float) if n_seg else jnp.ones(0)
    rec, xs, xds, modes, success, nsteps = _simulate(
        model, y0, mode0, ts, rtol, atol, max_steps, max_segments, adjoint
    )
    t0s, t1s, taut, segT, segTt, segd, segdt, tcs = rec
    slack_t = jnp.min(tcs)
    if n_seg:
        tension = jax.vmap(lambda t, x, xd, m: model.tension(t, x, xd, m))(ts, xs, xds, modes)
        # elastic: first slack segment start (the switch is located by the event)
        started = jnp.isfinite(t0s) & ~taut
        slack_t = jnp.where(jnp.any(started), t0s[jnp.argmax(started)], jnp.inf)
    else:
        tension = jax.vmap(lambda t, x, xd: model.tension(t, x, xd))(ts, xs, xds)
        slack_t = jnp.where(tension[0] <= 0, 0.0, slack_t)
    dist = jax.vmap(model.tug_debris_distance)(xs)
    jac = jax.vmap(model.jacobi)(ts, xs, xds)
    drift = jnp.max(jnp.abs(jax.vmap(model.constraints)(xs)))
    # located between step ends within each segment; the save grid adds t = 0 and the
    # segments' first steps (save times past a failure are NaN: left out)
    Tm, dm = jnp.concatenate([segT, tension]), jnp.concatenate([segd, dist])
    Tm, dm = jnp.where(jnp.isfinite(Tm), Tm, -jnp.inf), jnp.where(jnp.isfinite(dm), dm, jnp.inf)
    segTt, segdt = jnp.concatenate([segTt, ts]), jnp.concatenate([segdt, ts])
    iT, idd = jnp.argmax(Tm), jnp.argmin(dm)
    slack = jnp.isfinite(slack_t)
    return SpatialTowResult(
        ts=ts, x=xs, xd=xds, angles=jax.vmap(model.angles)(xs), tension=tension,
        tug_debris_distance=dist, jacobi=jac, constraint_drift=drift,
        max_tension=Tm[iT], max_tension_time=segTt[iT], min_distance=dm[idd],
        min_distance_time=segdt[idd], slack=slack, slack_time=jnp.where(slack, slack_t, jnp.nan),
        collision=dm[idd] < model.line.collision_radius, segment_start=t0s, segment_end=t1s,
        segment_taut=taut, segment_max_tension=segT,
        num_segments=jnp.sum(jnp.isfinite(t0s)), success=success, num_steps=nsteps,
    )
