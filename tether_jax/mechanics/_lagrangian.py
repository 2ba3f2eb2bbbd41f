"""Generic Lagrangian mechanics by automatic differentiation.

A system is given by a Lagrangian ``L(q, qd)`` (a scalar, autonomous) and an optional
non-potential generalised force ``Q(q, qd)``. Everything below is obtained from them by
JAX derivatives, never from retyped equations:

- the mass matrix ``M = d^2 L / d qd^2`` and the accelerations
  ``qdd = M^{-1} (dL/dq - (d^2 L / d qd dq) qd + Q)``;
- the Jacobi integral (energy) ``h = qd . dL/dqd - L``;
- the linearisation ``A dq'' + G dq' + B dq = 0`` about an equilibrium;
- the generalised constraint force that holds one coordinate fixed (used for the
  tether tension: the tether length is made a coordinate, and the force needed to keep
  it constant is the tension).

All functions are pure and jit/vmap/grad compatible.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

Lagrangian = Callable[[Array, Array], Array]
Force = Callable[[Array, Array], Array]


def _zero_force(q, qd):
    return jnp.zeros_like(q)


def mass_matrix(
    L: Lagrangian, q: Float[Array, " n"], qd: Float[Array, " n"]
) -> Float[Array, "n n"]:
    """``d^2 L / d qd^2`` at ``(q, qd)``."""
    return jax.hessian(L, argnums=1)(q, qd)


def generalised_force_residual(
    L: Lagrangian, Q: Force | None, q: Float[Array, " n"], qd: Float[Array, " n"]
) -> Float[Array, " n"]:
    """Right-hand side ``f = dL/dq - (d^2L/dqd dq) qd + Q`` so that ``M qdd = f``."""
    Q = _zero_force if Q is None else Q
    dL_dq = jax.grad(L, argnums=0)(q, qd)
    p = lambda q_: jax.grad(L, argnums=1)(q_, qd)
    _, dp_dq_qd = jax.jvp(p, (q,), (qd,))
    return dL_dq - dp_dq_qd + Q(q, qd)


def spd_solve(M: Float[Array, "n n"], b: Float[Array, " n"]) -> Float[Array, " n"]:
    """Solve ``M x = b`` for a small symmetric positive-definite ``M`` (a mass matrix).

    An unrolled Cholesky factorisation (``n`` is static): for the 3 to 6 coordinates of
    the models here it fuses into a few element-wise kernels, cheaper per vector-field
    evaluation than a LAPACK call, batched or not, and keeps a solve's loop free of
    library calls (docs/performance.md, section "Tow: where the time goes").
    """
    n = b.shape[0]
    Lc = [[None] * n for _ in range(n)]
    for j in range(n):
        Lc[j][j] = jnp.sqrt(M[j, j] - sum(Lc[j][k] ** 2 for k in range(j)))
        for i in range(j + 1, n):
            Lc[i][j] = (M[i, j] - sum(Lc[i][k] * Lc[j][k] for k in range(j))) / Lc[j][j]
    z = [None] * n
    for i in range(n):
        z[i] = (b[i] - sum(Lc[i][k] * z[k] for k in range(i))) / Lc[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (z[i] - sum(Lc[k][i] * x[k] for k in range(i + 1, n))) / Lc[i][i]
    return jnp.stack(x)


def accelerations(
    L: Lagrangian, Q: Force | None, q: Float[Array, " n"], qd: Float[Array, " n"]
) -> Float[Array, " n"]:
    """Generalised accelerations from Lagrange's equations (``M`` must be positive definite)."""
    return spd_solve(mass_matrix(L, q, qd), generalised_force_residual(L, Q, q, qd))


def energy(L: Lagrangian, q: Float[Array, " n"], qd: Float[Array, " n"]) -> Float[Array, ""]:
    """Jacobi integral ``h = qd . dL/dqd - L`` (conserved when L is autonomous and Q = 0)."""
    return jnp.dot(qd, jax.grad(L, argnums=1)(q, qd)) - L(q, qd)


def linearise(
    L: Lagrangian, Q: Force | None, q0: Float[Array, " n"]
) -> tuple[Float[Array, "n n"], Float[Array, "n n"], Float[Array, "n n"]]:
    """Linearisation ``A dq'' + G dq' + B dq = 0`` about an equilibrium ``q0`` (qd = 0).

    ``A = M(q0)``; ``G = -df/dqd`` (skew-symmetric gyroscopic matrix for a conservative
    system in a rotating frame); ``B = -df/dq`` (the stiffness; symmetric when all forces
    derive from a potential). ``f`` is :func:`generalised_force_residual`.
    """
    z = jnp.zeros_like(q0)
    f = lambda q, qd: generalised_force_residual(L, Q, q, qd)
    A = mass_matrix(L, q0, z)
    B = -jax.jacfwd(f, argnums=0)(q0, z)
    G = -jax.jacfwd(f, argnums=1)(q0, z)
    return A, G, B


def constraint_force(
    L: Lagrangian,
    Q: Force | None,
    k: int,
    q: Float[Array, " n"],
    qd: Float[Array, " n"],
    qdd: Float[Array, " n"],
) -> Float[Array, ""]:
    """Generalised force ``lambda_k`` that the constraint ``q_k = const`` must supply.

    Lagrange's equation for coordinate ``k`` with the constraint force written
    explicitly reads ``d/dt dL/dqd_k - dL/dq_k - Q_k = lambda_k``; along a motion that
    keeps ``q_k`` fixed (``qd_k = qdd_k = 0`` in the inputs) the left-hand side is the
    force the constraint must apply.
    """
    Q = _zero_force if Q is None else Q
    p_k = lambda q_, qd_: jax.grad(L, argnums=1)(q_, qd_)[k]
    _, dp_k = jax.jvp(p_k, (q, qd), (qd, qdd))
    return dp_k - jax.grad(L, argnums=0)(q, qd)[k] - Q(q, qd)[k]
