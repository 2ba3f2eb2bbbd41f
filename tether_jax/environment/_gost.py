"""GOST R 25645.166-2004 upper-atmosphere density model (120-1500 km).

``rho = rho_n K0 (1 + K1 + K2 + K3 + K4)`` [kg/m^3], h in km above WGS-84:

- ``rho_n = 1.58868e-8 exp(a0 + a1 h + ... + a6 h^6)``  (night-time density, F81 = F0)
- ``K0 = 1 + (l0 + ... + l4 h^4) (F81 - F0)/F0``     (81-day mean flux)
- ``K1 = (c0 + ... + c4 h^4) cos(phi/2)^(n0 + n1 h + n2 h^2)``  (diurnal bulge)
- ``K2 = (d0 + ... + d4 h^4) A(d)``                   (semi-annual effect, day of year d)
- ``K3 = (b0 + ... + b4 h^4) (F10.7 - F81)/(F81 + |F10.7 - F81|)``  (daily flux)
- ``K4 = (e0 + ... + e4 h^4) (e5 + e6 Kp + e7 Kp^2 + e8 Kp^3)``  (geomagnetic, daily Kp)

``phi`` is the angle between the point and the bulge apex, which lies at the Sun's
declination and ``phi1`` (0.54-0.56 rad) east of the Sun's Earth-fixed longitude. F0 is the
tabulated base flux nearest to F81; each coefficient group switches from Table 2 to Table 3
above its own height. ``cos(phi/2) = sqrt((1 + cos phi)/2)`` (not ``sqrt(1 + cos(phi)/2)``, a
known slip of one public implementation).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ._gost_data import GOST_F0, GOST_TABLE1_A, GOST_TABLE2, GOST_TABLE3, GOST_TABLEA1_KP_AP
from .._misc import concrete
from ._util import broadcast_arrays, check_positive, with_time_shape
from ._atmosphere import AbstractAtmosphere
from ._frames import day_of_year, eci_to_ecef, geodetic_altitude
from ._sun import sun_direction_eci

GOST_MIN_HEIGHT = 120e3
"""Lower end of the standard's height range [m]."""
GOST_MAX_HEIGHT = 1500e3
"""Upper end of the standard's height range [m]."""

_RHO_SCALE = 1.58868e-8  # [kg/m^3]


def _coef(names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) coefficient arrays, shape (7, len(names)) (F0 column first)."""
    low = np.array([GOST_TABLE2[n] for n in names]).T
    high = np.array([GOST_TABLE3[n] for n in names]).T
    return low, high


_GROUPS = {
    "a": [f"a{i}" for i in range(7)],
    "b": [f"b{i}" for i in range(5)],
    "c": [f"c{i}" for i in range(5)],
    "d": [f"d{i}" for i in range(5)],
    "e": [f"e{i}" for i in range(5)],
    "l": [f"l{i}" for i in range(5)],
}
_TABLES = {g: _coef(names) for g, names in _GROUPS.items()}
_SWITCH = {g: np.array(GOST_TABLE3[f"{g}h"]) for g in _GROUPS}  # [km], per F0 column
_N = np.array([GOST_TABLE2[f"n{i}"] for i in range(3)]).T  # same in both tables
_KP_DAILY = np.array([GOST_TABLE2[f"e{i}"] for i in range(5, 9)]).T
_KP_3H = np.array([GOST_TABLE2[f"et{i}"] for i in range(5, 9)]).T
_PHI1 = np.array(GOST_TABLE2["phi1"])
_A = np.array(GOST_TABLE1_A)


def _horner(coef: Float[Array, " k"], x: Float[Array, "..."]) -> Float[Array, "..."]:
    """``coef[0] + coef[1] x + ...`` by Horner's rule (coef: lowest order first)."""
    out = jnp.zeros_like(x) + coef[-1]
    for i in range(coef.shape[0] - 2, -1, -1):
        out = out * x + coef[i]
    return out


def _horner_derivative(coef: Float[Array, " k"], x: Float[Array, "..."]) -> Float[Array, "..."]:
    k = coef.shape[0]
    dcoef = coef[1:] * jnp.arange(1, k, dtype=float)
    return _horner(dcoef, x)


def ap_to_kp(ap: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Daily Kp from Ap [nT] by linear interpolation in the standard's Table A.1.

    E.g. Ap = 12 gives Kp = 8/3. Ap outside [0, 400] is clamped to the table.
    """
    kp, ap_tab = (np.array(c) for c in zip(*GOST_TABLEA1_KP_AP, strict=True))
    return jnp.interp(jnp.asarray(ap, dtype=float), ap_tab, kp)


def kp_to_ap(kp: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Ap [nT] from Kp by linear interpolation in Table A.1 (Kp clamped to [0, 9])."""
    kp_tab, ap = (np.array(c) for c in zip(*GOST_TABLEA1_KP_AP, strict=True))
    return jnp.interp(jnp.asarray(kp, dtype=float), kp_tab, ap)


class GOSTAtmosphere(AbstractAtmosphere):
    """Density by GOST R 25645.166-2004 at ECEF positions and times.

    Solar and geomagnetic inputs are fields (traced; one value for all points). The
    standard takes F10.7 for the day 1.7 days before the epoch and Kp 0.6 days before
    (0.25 d for the 3-hour kp): pass the values for those lagged times.

    Out of range (a documented clamp, no error): below 120 km or above 1500 km the density
    is continued exponentially from the boundary value with the local logarithmic slope of
    the night-time profile ``rho_n`` there; the K factors are frozen at their boundary
    values. (The CLI rejects such heights instead.)

    Attributes:
        f107: daily solar flux F10.7 [1e-22 W m^-2 Hz^-1], ``> 0``.
        f81: 81-day centred mean F81 [same units], ``> 0``; selects the F0 column.
        kp: planetary geomagnetic index, daily Kp (or 3-hour kp with ``kp_3hour``), in
            ``[0, 9]``; see :func:`ap_to_kp` for Ap.
        kp_3hour: use the 3-hour kp coefficients ``et5..et8`` (Table 11) [static].

    Example:
        >>> atm = GOSTAtmosphere(f107=150.0, f81=150.0, kp=8 / 3)
        >>> bool(1e-12 < atm.density(jnp.array([6778137.0, 0.0, 0.0]), 0.0) < 1e-11)
        True
    """

    f107: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=150.0)
    f81: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=150.0)
    kp: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=8.0 / 3.0)
    kp_3hour: bool = eqx.field(static=True, default=False)

    def __check_init__(self):
        check_positive("f107", self.f107)
        check_positive("f81", self.f81)
        kp = concrete(self.kp)
        if kp is not None and not (np.all(np.isfinite(kp)) and np.all((kp >= 0) & (kp <= 9))):
            raise ValueError(f"`kp` must be in [0, 9], got {kp.tolist()}.")

    @classmethod
    def from_ap(cls, f107, f81, ap, *, kp_3hour: bool = False) -> "GOSTAtmosphere":
        """Build from the daily Ap [nT] instead of Kp (Table A.1)."""
        return cls(f107=f107, f81=f81, kp=ap_to_kp(ap), kp_3hour=kp_3hour)

    def _column(self):
        return jnp.argmin(jnp.abs(self.f81 - jnp.asarray(GOST_F0)))

    def _poly(self, group: str, h_km, column, derivative: bool = False):
        low, high = _TABLES[group]
        f = _horner_derivative if derivative else _horner
        lo = f(jnp.asarray(low)[column], h_km)
        hi = f(jnp.asarray(high)[column], h_km)
        return jnp.where(h_km > jnp.asarray(_SWITCH[group])[column], hi, lo)

    def height_factors(self, h_km: Float[ArrayLike, "..."]) -> dict[str, Float[Array, "..."]]:
        """The height polynomials at ``h_km`` [km] for this model's F0 column.

        Returns a dict with ``rho_night`` [kg/m^3] (Table 4) and the polynomials
        ``K0p`` (l), ``K1p`` (c), ``K2p`` (d), ``K3p`` (b), ``K4p`` (e0..e4) [-], which are
        the standard's check Tables 5-9. No clamping.
        """
        h = jnp.asarray(h_km, dtype=float)
        col = self._column()
        return {
            "rho_night": _RHO_SCALE * jnp.exp(self._poly("a", h, col)),
            "K0p": self._poly("l", h, col),
            "K1p": self._poly("c", h, col),
            "K2p": self._poly("d", h, col),
            "K3p": self._poly("b", h, col),
            "K4p": self._poly("e", h, col),
        }

    def density_from_geometry(self, h: Float[ArrayLike, "..."],
                              cos_phi: Float[ArrayLike, "..."],
                              day: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Density [kg/m^3] from geodetic height [m], bulge angle cosine and day of year.

        Args:
            h: geodetic height [m].
            cos_phi: cosine of the angle from the bulge apex [-].
            day: day of the year (1 = January 1) [days].
        """
        h_km = jnp.asarray(h, dtype=float) / 1e3
        hc = jnp.clip(h_km, GOST_MIN_HEIGHT / 1e3, GOST_MAX_HEIGHT / 1e3)
        col = self._column()
        f0 = jnp.asarray(GOST_F0)[col]
        log_rho_n = self._poly("a", hc, col)
        slope = self._poly("a", hc, col, derivative=True)  # d ln(rho_n)/dh [1/km]
        rho_n = _RHO_SCALE * jnp.exp(log_rho_n + slope * (h_km - hc))
        k0 = 1.0 + self._poly("l", hc, col) * (self.f81 - f0) / f0
        # bulge: cos(phi/2)^n = ((1 + cos phi)/2)^(n/2), written to keep gradients finite
        u = jnp.clip((1.0 + jnp.asarray(cos_phi, dtype=float)) / 2.0, 0.0, 1.0)
        expo = _horner(jnp.asarray(_N)[col], hc)
        pos = u > 0.0
        half_pow = jnp.where(pos, jnp.exp(0.5 * expo * jnp.log(jnp.where(pos, u, 1.0))), 0.0)
        k1 = self._poly("c", hc, col) * half_pow
        a_d = _horner(jnp.asarray(_A), jnp.asarray(day, dtype=float))
        k2 = self._poly("d", hc, col) * a_d
        df = self.f107 - self.f81
        k3 = self._poly("b", hc, col) * df / (self.f81 + jnp.abs(df))
        kp_coef = jnp.asarray(_KP_3H if self.kp_3hour else _KP_DAILY)[col]
        k4 = self._poly("e", hc, col) * _horner(kp_coef, self.kp)
        return rho_n * k0 * (1.0 + k1 + k2 + k3 + k4)

    def bulge_cosine(self, r_ecef: Float[ArrayLike, "... 3"], t_j2000: Float[ArrayLike, "..."]
                     ) -> Float[Array, "..."]:
        """``cos(phi)``: cosine of the angle between the point and the bulge apex [-]."""
        r = jnp.asarray(r_ecef, dtype=float)
        sun = eci_to_ecef(sun_direction_eci(t_j2000), t_j2000)
        phi1 = jnp.asarray(_PHI1)[self._column()]
        c, s = jnp.cos(phi1), jnp.sin(phi1)
        apex = jnp.stack([c * sun[..., 0] - s * sun[..., 1], s * sun[..., 0] + c * sun[..., 1],
                          sun[..., 2]], axis=-1)
        r, apex = broadcast_arrays(r, apex)
        return jnp.sum(r * apex, axis=-1) / jnp.linalg.norm(r, axis=-1)

    def density(self, r_ecef, t_j2000):
        r = jnp.asarray(r_ecef, dtype=float)
        t = jnp.asarray(t_j2000, dtype=float)
        rho = self.density_from_geometry(geodetic_altitude(r), self.bulge_cosine(r, t),
                                         day_of_year(t))
        return with_time_shape(rho, t)
