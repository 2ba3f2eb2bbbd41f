"""Stationary solutions, stability, critical tether length and natural frequencies.

Everything is derived from the model Lagrangians (:mod:`tether_jax.tow.planar`) by
autodiff. The paper's approximations and printed closed forms live in
:func:`tether_jax.tow.printed_matrices`, for comparison only.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Array, Bool, Float

from ... import mechanics as lg
from ..._config import require_x64
from ._models import AbstractTowModel, make_model
from .._params import TowParams

CIRCULAR_MODELS = ("paper", "exact")


def _circular(params: TowParams, model: str) -> AbstractTowModel:
    if model not in CIRCULAR_MODELS:
        raise ValueError(
            f"`model` must be one of {list(CIRCULAR_MODELS)} (the `orbit` model has no "
            f"stationary solutions: its orbit decays), got {model!r}."
        )
    return make_model(params, model)


@eqx.filter_jit
def generalised_forces(params: TowParams, angles: Float[Array, " 3"], model: str = "paper"):
    """Generalised forces ``(Q_theta, Q_alpha, Q_phi)`` [N m] at rest at ``angles``.

    Stationary solutions (28) are their zeros. ``Q_alpha`` at ``theta = phi = 0`` is the
    curve of the paper's Fig. 3a.
    """
    m = _circular(params, model)
    q = jnp.asarray(angles, float)
    return lg.generalised_force_residual(m.lagrangian, m.force, q, jnp.zeros(3))


class Linearisation(eqx.Module):
    """``A q'' + G q' + B q = 0`` about a stationary point ``q0``.

    Attributes:
        q0: the stationary point ``(theta, alpha, phi)`` [rad].
        A: mass matrix [kg m^2]; G: gyroscopic matrix [kg m^2/s] (skew, zero at the
        straight configuration); B: stiffness [N m].
        eigenvalues: the 6 roots ``s`` of ``det(A s^2 + G s + B) = 0`` [1/s].
        stable: linear (spectral) stability including the gyroscopic terms: every
            ``s`` on the imaginary axis (within a relative 1e-7).
    """

    q0: Float[Array, " 3"]
    A: Float[Array, "3 3"]
    G: Float[Array, "3 3"]
    B: Float[Array, "3 3"]
    eigenvalues: Array
    stable: Bool[Array, ""]


@eqx.filter_jit
def linearise(params: TowParams, q0=(0.0, 0.0, 0.0), model: str = "paper") -> Linearisation:
    """Linearise a circular-orbit model about the stationary point ``q0`` by autodiff."""
    require_x64()
    m = _circular(params, model)
    q0 = jnp.asarray(q0, float)
    A, G, B = lg.linearise(m.lagrangian, m.force, q0)
    Ainv = jnp.linalg.inv(A)
    S = jnp.block([[jnp.zeros((3, 3)), jnp.eye(3)], [-Ainv @ B, -Ainv @ G]])
    s = jnp.linalg.eigvals(S)
    scale = jnp.max(jnp.abs(s))
    stable = jnp.max(jnp.real(s)) <= 1e-7 * scale + 1e-300
    return Linearisation(q0, A, G, B, s, stable)


@eqx.filter_jit
def omega_squared(params: TowParams, model: str = "paper") -> Float[Array, " 3"]:
    """Generalised eigenvalues of ``(B, A)`` at theta = alpha = phi = 0, ascending.

    ``omega^2`` [rad^2/s^2] of the modes ``q = C sin(omega t)`` of ``A q'' + B q = 0``
    (G vanishes at the straight configuration); negative = unstable mode.
    Differentiable (``eigh`` of ``L^-1 B L^-T``, ``A = L L^T``).
    """
    m = _circular(params, model)
    A, _, B = lg.linearise(m.lagrangian, m.force, jnp.zeros(3))
    Lc = jnp.linalg.cholesky(A)
    Li = jax.scipy.linalg.solve_triangular(Lc, jnp.eye(3), lower=True)
    C = Li @ (0.5 * (B + B.T)) @ Li.T
    return jnp.linalg.eigvalsh(0.5 * (C + C.T))


def natural_frequencies(params: TowParams, model: str = "paper") -> Float[Array, " 3"]:
    """``sqrt(omega^2)`` [rad/s] of :func:`omega_squared` (NaN for an unstable mode)."""
    w2 = omega_squared(params, model)
    return jnp.where(w2 >= 0, jnp.sqrt(jnp.abs(w2)), jnp.nan)


def _with_l1(params, l1):
    return eqx.tree_at(lambda p: p.l1, params, jnp.asarray(l1, float))


_L_GRID = np.logspace(-1.0, 7.0, 241)


@eqx.filter_jit
def critical_length(params: TowParams, model: str = "paper") -> Float[Array, ""]:
    """Critical tether length ``l1*`` [m] where theta = alpha = phi = 0 loses stability.

    The straight configuration is stable while the smallest ``omega^2`` is positive;
    as ``l1`` grows the tidal stiffness overcomes the thrust's and one ``omega^2``
    crosses zero. ``l1*`` is the first such crossing: located on a logarithmic grid
    from 0.1 m to 1e7 m, then refined by bisection on ``omega^2_min(l1) = 0``.
    Differentiable with respect to every parameter but ``l1`` (implicit function
    theorem). Returns ``0.0`` if the straight configuration is unstable already at
    0.1 m (e.g. ``F`` too small to hold the fuel pendulum) and ``inf`` if it stays
    stable up to 1e7 m. ``params.l1`` is ignored.
    """
    require_x64()
    _circular(params, model)
    lam = lambda l1, p: omega_squared(_with_l1(p, l1), model)[0]
    grid = jnp.asarray(_L_GRID)
    lam_grid = jax.vmap(lambda l: lam(l, jax.lax.stop_gradient(params)))(grid)
    stable = lam_grid > 0
    lost = stable[:-1] & ~stable[1:]
    i = jnp.argmax(lost)
    lo, hi = grid[i], grid[i + 1]
    # scale omega^2 so that the bisection's tolerance is relative
    scale = jax.lax.stop_gradient(jnp.abs(lam_grid[i]) + jnp.abs(lam_grid[i + 1]))
    valid = stable[0] & jnp.any(lost)
    mid = 0.5 * (lo + hi)
    # without a crossing, bisect a dummy linear function so the solver stays well posed
    fn = lambda l, p: jnp.where(valid, lam(l, p) / scale, (l - mid) / (hi - lo))
    sol = optx.root_find(
        fn,
        optx.Bisection(rtol=1e-13, atol=1e-10),
        mid,
        args=params,
        options=dict(lower=lo, upper=hi),
        max_steps=400,
        throw=False,
    )
    root = sol.value
    return jnp.where(~stable[0], 0.0, jnp.where(jnp.any(lost), root, jnp.inf))


def _wrap(a):
    return jnp.mod(a + jnp.pi, 2 * jnp.pi) - jnp.pi


@eqx.filter_jit
def _newton_from(params, guesses, model):
    m = _circular(params, model)
    f = lambda q, _: lg.generalised_force_residual(m.lagrangian, m.force, q, jnp.zeros(3))

    def one(q0):
        sol = optx.root_find(f, optx.Newton(rtol=1e-12, atol=1e-12), q0, max_steps=60, throw=False)
        q = sol.value
        res = jnp.max(jnp.abs(f(q, None)))
        return q, res, sol.result == optx.RESULTS.successful

    return jax.vmap(one)(guesses)


@eqx.filter_jit
def equilibrium_branch(
    params: TowParams, l1s: Float[Array, " k"], q_start: Float[Array, " 3"], model: str = "paper"
) -> tuple[Float[Array, "k 3"], Float[Array, " k"]]:
    """Follow one stationary solution along a sequence of tether lengths (continuation).

    Newton's method (optimistix) at each ``l1s[i]`` starts from the solution at
    ``l1s[i-1]`` (``q_start`` for the first). Jit-compatible and differentiable.

    Returns:
        ``(q, residual)``: the stationary angles ``(k, 3)`` [rad] and the largest
        generalised-force residual [N m] at each length.
    """
    require_x64()
    _circular(params, model)

    def step(q_prev, l1):
        m = make_model(_with_l1(params, l1), model)
        f = lambda q, _: lg.generalised_force_residual(m.lagrangian, m.force, q, jnp.zeros(3))
        sol = optx.root_find(
            f, optx.Newton(rtol=1e-12, atol=1e-12), q_prev, max_steps=60, throw=False
        )
        q = sol.value
        return q, (q, jnp.max(jnp.abs(f(q, None))))

    _, (qs, res) = jax.lax.scan(step, jnp.asarray(q_start, float), jnp.asarray(l1s, float))
    return qs, res


def _guesses(params):
    from ._printed import approximate_stationary_alpha

    alphas = np.linspace(-np.pi / 2, np.pi / 2, 19)
    others = np.array([0.0, 0.7, -0.7, np.pi])
    g = np.array(np.meshgrid(others, alphas, others, indexing="ij")).reshape(3, -1).T
    a2 = float(approximate_stationary_alpha(params))
    a2 = a2 if np.isfinite(a2) else 1.0  # keep the guess count (and the compiled shape) fixed
    g = np.vstack([g, [[0.0, a2, 0.0], [0.0, -a2, 0.0]]])
    return jnp.asarray(g)


def equilibria(params: TowParams, model: str = "paper") -> dict[str, list[dict]]:
    """All stationary solutions (28) of a circular-orbit model, with their stability.

    Newton's method (optimistix) on the generalised forces, started from a grid of
    guesses (alpha over [-pi/2, pi/2], theta and phi in {0, +-0.7, pi}) plus the
    approximation (30); converged roots (residual below 1e-9 of the force scale
    ``F l1 + w0^2 M l1^2``) are wrapped to (-pi, pi] and de-duplicated. In the ``exact``
    model the near-straight solution is offset from zero by O(l1 / r) (the octupole of
    the exact field exerts a torque ~ sum m_i x_i^3 on the aligned bodies), and the
    symmetric pair is slightly asymmetric for the same reason.

    Not jit-compatible (the number of solutions varies); everything it calls is.

    Returns:
        ``{"equilibria": [...], "other_equilibria": [...]}``; each entry is
        ``{"theta", "alpha", "phi", "stable"}``. ``equilibria`` holds the towing
        configurations (alpha in (-pi/2, pi/2], |theta| < pi/2, |phi| < pi/2), sorted by
        alpha; ``other_equilibria`` the flipped ones (theta, phi or alpha + pi).
    """
    require_x64()
    qs, res, _ = _newton_from(params, _guesses(params), model)
    qs, res = np.asarray(_wrap(qs)), np.asarray(res)
    force_scale = float(
        np.abs(params.F) * params.l1
        + params.orbital_rate**2 * params.total_mass * params.l1**2
        + 1e-30
    )
    found: list[np.ndarray] = []
    for q, r in zip(qs, res, strict=True):
        # accept on the residual: Newton may stop a hair short of its step tolerance
        if not (np.isfinite(r) and r <= 1e-9 * force_scale):
            continue
        if any(np.max(np.abs(np.asarray(_wrap(jnp.asarray(q - f))))) < 1e-6 for f in found):
            continue
        found.append(q)
    main, other = [], []
    for q in sorted(found, key=lambda q: (q[1], q[0], q[2])):
        lin = linearise(params, q, model)
        entry = dict(theta=float(q[0]), alpha=float(q[1]), phi=float(q[2]), stable=bool(lin.stable))
        towing = (
            (-np.pi / 2 < q[1] <= np.pi / 2) and abs(q[0]) < np.pi / 2 and abs(q[2]) < np.pi / 2
        )
        (main if towing else other).append(entry)
    return {"equilibria": main, "other_equilibria": other}
