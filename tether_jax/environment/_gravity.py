"""Gravity models: point mass, J2, full spherical harmonics (fully normalised).

Every model maps Earth-fixed positions ``(..., 3)`` [m] to the gravitational acceleration
[m/s^2] in Earth-fixed axes, central term included. :meth:`AbstractGravity.acceleration_eci`
wraps the ECI <-> ECEF rotation for callers that integrate in ECI.
"""

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._misc import concrete
from ._util import check_positive
from ._frames import MU_EARTH, ecef_to_eci, eci_to_ecef


class AbstractGravity(eqx.Module):
    """A gravity field evaluated in Earth-fixed (ECEF) coordinates."""

    @abc.abstractmethod
    def acceleration(self, r_ecef: Float[ArrayLike, "... 3"]) -> Float[Array, "... 3"]:
        """Gravitational acceleration [m/s^2], ECEF axes, at ECEF positions [m] ``(..., 3)``."""

    def acceleration_eci(self, r_eci: Float[ArrayLike, "... 3"],
                         t_j2000: Float[ArrayLike, "..."]) -> Float[Array, "... 3"]:
        """Acceleration [m/s^2] in ECI axes at ECI positions [m] and time [s since J2000]."""
        return ecef_to_eci(self.acceleration(eci_to_ecef(r_eci, t_j2000)), t_j2000)


class PointMassGravity(AbstractGravity):
    """Central field ``a = -mu r / |r|^3``.

    Attributes:
        mu: gravitational parameter [m^3/s^2].

    Example:
        >>> PointMassGravity().acceleration(jnp.array([7e6, 0.0, 0.0]))[0]
        Array(-8.13470289..., dtype=float64)
    """

    mu: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=MU_EARTH)

    def __check_init__(self):
        check_positive("mu", self.mu)

    def acceleration(self, r_ecef):
        r = jnp.asarray(r_ecef, dtype=float)
        rn = jnp.linalg.norm(r, axis=-1, keepdims=True)
        return -self.mu * r / rn**3


class J2Gravity(AbstractGravity):
    """Central term plus the J2 zonal term (closed form).

    ``U = mu/r [1 - J2 (R/r)^2 (3 sin^2(lat) - 1)/2]``, ``a = grad U``.

    Attributes:
        mu: gravitational parameter [m^3/s^2].
        radius: reference radius R [m].
        j2: unnormalised J2 = -sqrt(5) * C20bar [-].
    """

    mu: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=MU_EARTH)
    radius: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=6378137.0)
    j2: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.08262668e-3)

    def __check_init__(self):
        check_positive("mu", self.mu)
        check_positive("radius", self.radius)

    def acceleration(self, r_ecef):
        r = jnp.asarray(r_ecef, dtype=float)
        r2 = jnp.sum(r * r, axis=-1, keepdims=True)
        rn = jnp.sqrt(r2)
        z2 = r[..., 2:3] ** 2 / r2
        k = 1.5 * self.j2 * self.mu * self.radius**2 / (r2 * r2 * rn)
        pert = k * r * (5.0 * z2 - _lift(jnp.array([1.0, 1.0, 3.0]), r.ndim))
        return -self.mu * r / (r2 * rn) + pert


def _recursion_tables(nmax: int):
    """Numeric coefficients of the normalised V/W recursion up to degree ``nmax + 1``."""
    n1 = nmax + 2  # V, W are needed to degree nmax + 1
    a = np.zeros((n1, n1))
    b = np.zeros((n1, n1))
    diag = np.zeros(n1)
    for n in range(1, n1):
        diag[n] = np.sqrt(3.0) if n == 1 else np.sqrt((2 * n + 1) / (2 * n))
        for m in range(n):
            a[n, m] = np.sqrt((2 * n - 1) * (2 * n + 1) / ((n - m) * (n + m)))
            if n >= 2:
                b[n, m] = np.sqrt((2 * n + 1) * (n + m - 1) * (n - m - 1)
                                  / ((2 * n - 3) * (n + m) * (n - m)))
    # acceleration factors for the term (n, m), n, m <= nmax
    up = np.zeros((nmax + 1, nmax + 1))
    down = np.zeros((nmax + 1, nmax + 1))
    zf = np.zeros((nmax + 1, nmax + 1))
    for n in range(nmax + 1):
        q = (2 * n + 1) / (2 * n + 3)
        for m in range(n + 1):
            if m == 0:
                up[n, m] = np.sqrt(q * (n + 1) * (n + 2) / 2.0)
            else:
                up[n, m] = 0.5 * np.sqrt(q * (n + m + 1) * (n + m + 2))
                k = 2.0 if m == 1 else 1.0
                down[n, m] = 0.5 * np.sqrt(k * q * (n - m + 1) * (n - m + 2))
            zf[n, m] = np.sqrt(q * (n + m + 1) * (n - m + 1))
    return a, b, diag, up, down, zf


def _lift(x, ndim: int):
    """Give ``x`` leading unit axes so that it has ``ndim`` axes (explicit broadcasting)."""
    x = jnp.asarray(x)
    return x.reshape((1,) * (ndim - x.ndim) + x.shape)


def _vw(r: Float[Array, "p 3"], radius, nmax: int):
    """Fully normalised V_nm, W_nm (Montenbruck & Gill 3.29-3.30, normalised), n, m <= nmax+1.

    ``r`` is a flat batch ``(p, 3)``; returns arrays shaped ``(nmax + 2, nmax + 2, p)``
    indexed ``[n, m, point]`` (points last, so that XLA vectorises over them). One
    ``lax.scan`` step per degree, vectorised over the order m.
    """
    a, b, diag, *_ = _recursion_tables(nmax)
    n1 = nmax + 2
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    r2 = x * x + y * y + z * z
    rho = radius / r2
    xt, yt, zt, rt = x * rho, y * rho, z * rho, radius * rho
    eye = np.eye(n1)
    v0 = jnp.zeros((n1,) + x.shape).at[0].set(radius / jnp.sqrt(r2))
    w0 = jnp.zeros_like(v0)

    def step(carry, coef):
        v1, v2, w1, w2 = carry
        an, bn, dn, en, prev = coef  # an, bn: (n1,); dn: scalar; en, prev: one-hot (n1,)
        vd = jnp.sum(v1 * prev[:, None], axis=0)  # V_{n-1, n-1}
        wd = jnp.sum(w1 * prev[:, None], axis=0)
        v_diag = dn * (xt * vd - yt * wd)
        w_diag = dn * (xt * wd + yt * vd)
        vn = an[:, None] * zt[None] * v1 - bn[:, None] * rt[None] * v2 + en[:, None] * v_diag[None]
        wn = an[:, None] * zt[None] * w1 - bn[:, None] * rt[None] * w2 + en[:, None] * w_diag[None]
        return (vn, v1, wn, w1), (vn, wn)

    coefs = (jnp.asarray(a[1:]), jnp.asarray(b[1:]), jnp.asarray(diag[1:]),
             jnp.asarray(eye[1:]), jnp.asarray(eye[:-1]))
    _, (vs, ws) = jax.lax.scan(step, (v0, jnp.zeros_like(v0), w0, jnp.zeros_like(w0)), coefs)
    return jnp.concatenate([v0[None], vs]), jnp.concatenate([w0[None], ws])


def _blocked(fn, r: Float[Array, "... 3"], out_tail: tuple[int, ...], block: int):
    """Apply ``fn: (p, 3) -> (p, *out_tail)`` in blocks of ``block`` points (``lax.map``)."""
    batch = r.shape[:-1]
    flat = r.reshape(-1, 3)
    p = flat.shape[0]
    if p <= block:
        return fn(flat).reshape(batch + out_tail)
    k = -(-p // block)
    pad = k * block - p
    # pad with a harmless point (not the origin) so no NaN reaches the gradient
    padded = jnp.concatenate([flat, jnp.broadcast_to(jnp.array([7e6, 0.0, 0.0]), (pad, 3))])
    out = jax.lax.map(fn, padded.reshape(k, block, 3))
    return out.reshape((k * block,) + out_tail)[:p].reshape(batch + out_tail)


class SphericalHarmonicGravity(AbstractGravity):
    """Geopotential in fully normalised spherical harmonics to degree and order ``degree``.

    ``U = (mu/r) sum_n sum_m (R/r)^n Pbar_nm(sin lat) (Cbar_nm cos m lon + Sbar_nm sin m lon)``
    evaluated with the normalised Cartesian V/W recursion of Montenbruck & Gill (2000,
    sec. 3.2.4-3.2.5): no latitude singularity, finite gradients at the poles. The
    acceleration formulas are the analytic derivatives (M&G eq. 3.33, normalised).

    Build one with :meth:`from_field` (e.g. ``SphericalHarmonicGravity.from_field(egm96())``).

    Attributes:
        mu: gravitational parameter GM of the field [m^3/s^2].
        radius: reference radius R of the field [m].
        c: Cbar_nm, shape ``(degree+1, degree+1)`` indexed ``[n, m]`` (zero above m > n);
            ``c[0, 0]`` is the central term (1).
        s: Sbar_nm, same shape.
        block_size: batches larger than this are evaluated in blocks of this many points
            (``lax.map``), which keeps the work arrays in cache on a CPU
            (docs/performance.md, section "Environment models"); use a large value on a
            GPU [static].
    """

    mu: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    radius: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    c: Float[Array, "n1 n1"] = eqx.field(converter=jnp.asarray)
    s: Float[Array, "n1 n1"] = eqx.field(converter=jnp.asarray)
    block_size: int = eqx.field(static=True, default=256)

    def __check_init__(self):
        if self.c.ndim != 2 or self.c.shape[0] != self.c.shape[1] or self.s.shape != self.c.shape:
            raise ValueError(f"`c` and `s` must be square (n+1, n+1) arrays of the same shape, "
                             f"got {self.c.shape} and {self.s.shape}.")
        check_positive("mu", self.mu)
        check_positive("radius", self.radius)
        if self.block_size < 1:
            raise ValueError(f"`block_size` must be >= 1, got {self.block_size}.")

    @property
    def degree(self) -> int:
        """Maximum degree n (static: it fixes array shapes)."""
        return self.c.shape[0] - 1

    @classmethod
    def from_field(cls, field, degree: int | None = None, order: int | None = None, *,
                   block_size: int = 256) -> "SphericalHarmonicGravity":
        """Truncate a :class:`~tether_jax.environment.GravityField` to ``degree``/``order``.

        Args:
            field: coefficient set (e.g. :func:`~tether_jax.environment.egm96`).
            degree: maximum degree n (default: all of the field).
            order: maximum order m (default: ``degree``).
            block_size: see the class attributes.

        Raises:
            ValueError: if ``degree`` or ``order`` is negative or beyond the field.
        """
        nmax = field.c.shape[0] - 1
        degree = nmax if degree is None else int(degree)
        order = degree if order is None else int(order)
        if not 0 <= degree <= nmax:
            raise ValueError(f"`degree` must be in [0, {nmax}] for this field, got {degree}.")
        if not 0 <= order <= degree:
            raise ValueError(f"`order` must be in [0, degree={degree}], got {order}.")
        keep = np.arange(degree + 1)[None, :] <= order
        c = jnp.asarray(field.c)[: degree + 1, : degree + 1] * keep
        s = jnp.asarray(field.s)[: degree + 1, : degree + 1] * keep
        return cls(mu=field.mu, radius=field.radius, c=c, s=s, block_size=block_size)

    def _acceleration_flat(self, r: Float[Array, "p 3"]) -> Float[Array, "p 3"]:
        nmax = self.degree
        _, _, _, up, down, zf = _recursion_tables(nmax)
        v, w = _vw(r, self.radius, nmax)  # (n1, n1, p)
        v1, w1 = v[1:], w[1:]  # degree n+1 for n = 0..nmax
        vu, wu = v1[:, 1:], w1[:, 1:]  # order m+1
        vz, wz = v1[:, : nmax + 1], w1[:, : nmax + 1]  # order m
        pad = ((0, 0), (1, 0), (0, 0))
        vd, wd = jnp.pad(v1[:, :nmax], pad), jnp.pad(w1[:, :nmax], pad)  # order m-1 (0 at m=0)
        c, s = self.c[..., None], self.s[..., None]
        up, down, zf = up[..., None], down[..., None], zf[..., None]
        ax = jnp.sum(up * (-c * vu - s * wu) + down * (c * vd + s * wd), axis=(0, 1))
        ay = jnp.sum(up * (-c * wu + s * vu) + down * (-c * wd + s * vd), axis=(0, 1))
        az = jnp.sum(zf * (-c * vz - s * wz), axis=(0, 1))
        return jnp.stack([ax, ay, az], axis=-1) * (self.mu / self.radius**2)

    def acceleration(self, r_ecef):
        r = jnp.asarray(r_ecef, dtype=float)
        return _blocked(self._acceleration_flat, r, (3,), self.block_size)

    def _potential_flat(self, r: Float[Array, "p 3"]) -> Float[Array, " p"]:
        nmax = self.degree
        v, w = _vw(r, self.radius, nmax)
        vv, ww = v[: nmax + 1, : nmax + 1], w[: nmax + 1, : nmax + 1]
        c, s = self.c[..., None], self.s[..., None]
        return self.mu / self.radius * jnp.sum(c * vv + s * ww, axis=(0, 1))

    def potential(self, r_ecef: Float[ArrayLike, "... 3"]) -> Float[Array, "..."]:
        """Gravitational potential U [m^2/s^2] (positive, ``mu/r`` for the central term)."""
        r = jnp.asarray(r_ecef, dtype=float)
        return _blocked(self._potential_flat, r, (), self.block_size)


def j2_from_c20(c20bar) -> float:
    """Unnormalised J2 from the fully normalised C20: ``J2 = -sqrt(5) C20bar``."""
    v = concrete(c20bar)
    return float(-np.sqrt(5.0) * v) if v is not None else -jnp.sqrt(5.0) * c20bar
