"""The paper's printed closed forms, evaluated literally, for comparison only.

Nothing in the package's dynamics uses these; docs/tow.md compares them with the
autodiff results. Equation numbers refer to Aslanov & Yudintsev.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

from .._params import TowParams


def _common(p: TowParams):
    M = p.total_mass
    return M, M - p.m1, M - p.m3, p.mu / p.orbit_radius**3


def approximation_coefficients(p: TowParams) -> tuple[Array, Array]:
    """Coefficients ``a`` [kg N m] and ``b`` [kg m] of (29) as printed.

    (29) reads ``(a cos alpha - F b) sin alpha = 0``.
    """
    M, M1, M3, w2 = _common(p)
    m1, m3, x1, x3, l1, l3 = p.m1, p.m3, p.x1, p.x3, p.l1, p.l3
    a = (
        3
        * w2
        * (
            (x1 + l1) ** 2 * M1 * m1
            + (x3 - l3) ** 2 * M3 * m3
            + 2 * m1 * m3 * (l3 - x3) * (l1 + x1)
        )
    )
    b = M1 * (x1 + l1) + m3 * (l3 - x3)
    return a, b


def approximate_stationary_alpha(p: TowParams) -> Float[Array, ""]:
    """Second stationary tether angle from (30), ``arccos(F b / a)`` [rad].

    NaN when ``F b / a > 1`` (no second solution).
    """
    a, b = approximation_coefficients(p)
    c = p.F * b / a
    return jnp.where(c <= 1.0, jnp.arccos(jnp.clip(c, -1.0, 1.0)), jnp.nan)


def approximate_critical_length(p: TowParams) -> Float[Array, ""]:
    """``l1*`` [m] from (30) at alpha = 0, ``a(l1) = F b(l1)``: a quadratic in ``L = l1 + x1``.

    ``3 w0^2 M1 m1 L^2 + (6 w0^2 m1 m3 (l3 - x3) - F M1) L + 3 w0^2 M3 m3 (l3 - x3)^2
    - F m3 (l3 - x3) = 0``; the larger root. NaN when there is no real root.
    """
    M, M1, M3, w2 = _common(p)
    d = p.l3 - p.x3
    qa = 3 * w2 * M1 * p.m1
    qb = 6 * w2 * p.m1 * p.m3 * d - p.F * M1
    qc = 3 * w2 * M3 * p.m3 * d**2 - p.F * p.m3 * d
    disc = qb**2 - 4 * qa * qc
    L = (-qb + jnp.sqrt(jnp.where(disc >= 0, disc, jnp.nan))) / (2 * qa)
    return L - p.x1


def printed_matrices(p: TowParams) -> tuple[Float[Array, "3 3"], Float[Array, "3 3"]]:
    """``A`` (36)-(38), (42)-(43), (46) and ``B`` (39)-(41), (44)-(45), (47), literally.

    The printed matrices are ``M`` (total mass) times the linearisation's. In (40)
    the unknown ``J21`` is taken as 0 (``b21 = b12``).
    """
    M, M1, M3, w2 = _common(p)
    m1, m3, x1, x3, l1, l3, F = p.m1, p.m3, p.x1, p.x3, p.l1, p.l3, p.F
    Jx, Jz, mu, r = p.Jx, p.Jz, p.mu, p.orbit_radius
    a11 = (
        2 * l3 * m3 * (m1 * x1 - M3 * x3)
        + m1 * x1 * (M1 * x1 - 2 * m3 * x3)
        + m3 * M3 * x3**2
        + Jz * M
        + l3**2 * m3 * M3
    )
    a12 = (
        l3 * m3 * (m1 * (2 * x1 + l1) - 2 * M3 * x3 + l3 * M3)
        - m1 * m3 * x3 * (2 * x1 + l1)
        + m1 * M1 * x1 * (x1 + l1)
        + m3 * M3 * x3**2
    )
    a13 = l3 * m3 * (m1 * x1 + M3 * (l3 - x3))
    a22 = (
        -2 * l1 * m1 * (-M1 * x1 + m3 * x3 - l3 * m3)
        + 2 * l3 * m3 * (m1 * x1 - M3 * x3)
        + m1 * x1 * (M1 * x1 - 2 * m3 * x3)
        + m3 * M3 * x3**2
        + l3**2 * m3 * M3
        + l1**2 * m1 * M1
    )
    a23 = l3 * m3 * (m1 * (x1 + l1) + M3 * (l3 - x3))
    a33 = l3**2 * m3 * M3
    b11 = (
        (
            x1 * (m1 * (6 * m3 * w2 * (x3 - l3) - F) + F * M)
            - 3 * m1 * M1 * w2 * x1**2
            + m3 * (-F * x3 - 3 * M3 * w2 * (l3 - x3) ** 2)
        )
        + F * l3 * m3
        - 3 * (Jz - Jx) * M * mu / r**3
    )
    b12 = (
        x1 * (m1 * (-3 * w2 * (2 * m3 * (l3 - x3) + l1 * M1) - F) + F * M)
        - 3 * m1 * M1 * w2 * x1**2
        + m3 * (3 * w2 * (x3 - l3) * (M3 * (l3 - x3) + l1 * m1) - F * x3)
        + F * l3 * m3
        - 3 * (Jz - Jx) * mu * M / r**3
    )
    b13 = l3 * m3 * (F - 3 * w2 * (m1 * x1 + M3 * (l3 - x3)))
    b22 = (
        l3 * m3 * (6 * w2 * (M3 * x3 - m1 * (l1 + x1)) + F)
        + F * (M1 * (x1 + l1) - m3 * x3)
        - 3 * w2 * (m1 * M1 * (x1 + l1) ** 2 + m3 * M3 * x3**2 - 2 * m1 * m3 * x3 * (x1 + l1))
        - 3 * l3**2 * m3 * M3 * w2
    )
    b23 = l3 * m3 * (F - 3 * w2 * (m1 * (x1 + l1) + M3 * (l3 - x3)))
    b33 = l3 * m3 * (F - 3 * l3 * M3 * w2)
    A = jnp.array([[a11, a12, a13], [a12, a22, a23], [a13, a23, a33]])
    B = jnp.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
    return A, B
