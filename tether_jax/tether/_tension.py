"""The tension system (26): assembly over a masked chain and an O(N) Thomas solve.

The chain is stored in *slots* of a fixed-size array (see :mod:`._chain`): slot 0 is the
satellite, slots ``first .. n_max-1`` are the deployed points (beads, capsule last) and
slots ``1 .. first-1`` are beads still on the reel. Segment ``j`` (``j = 1 .. n_max-1``)
joins the point before slot ``j`` in the chain (slot 0 for ``j == first``, slot ``j-1``
otherwise) to slot ``j``. Rows of inactive segments are the identity with a zero right-hand
side, so their tension is exactly 0 and they do not couple to the active rows.
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float


def solve_tridiagonal(
    lower: Float[Array, " n"],
    diag: Float[Array, " n"],
    upper: Float[Array, " n"],
    rhs: Float[Array, " n"],
) -> Float[Array, " n"]:
    """Solve a tridiagonal system by the Thomas algorithm (forward sweep, back substitution).

    Row ``i`` reads ``lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]``;
    ``lower[0]`` and ``upper[-1]`` are ignored. O(n) work, two ``lax.scan`` passes, no
    pivoting: stable for the diagonally dominant matrices of (26).

    Args:
        lower, diag, upper, rhs: shape ``(n,)``.

    Returns:
        The solution ``x``, shape ``(n,)``.

    Example:
        >>> import jax.numpy as jnp
        >>> x = solve_tridiagonal(jnp.array([0., -1., -1.]), jnp.array([2., 2., 2.]),
        ...                       jnp.array([-1., -1., 0.]), jnp.array([1., 0., 1.]))
        >>> [round(float(v), 12) for v in x]
        [1.0, 1.0, 1.0]
    """
    lower = lower.at[0].set(0.0)
    upper = upper.at[-1].set(0.0)

    def forward(carry, row):
        c_prev, d_prev = carry
        a, b, c, d = row
        denom = b - a * c_prev
        c_new = c / denom
        d_new = (d - a * d_prev) / denom
        return (c_new, d_new), (c_new, d_new)

    zero = jnp.zeros((), dtype=diag.dtype)
    _, (cp, dp) = jax.lax.scan(forward, (zero, zero), (lower, diag, upper, rhs))

    def backward(x_next, row):
        c, d = row
        x = d - c * x_next
        return x, x

    _, x = jax.lax.scan(backward, zero, (cp, dp), reverse=True)
    return x


def tridiagonal_to_dense(lower, diag, upper):
    """The dense ``(n, n)`` matrix of the tridiagonal bands (for tests and small checks)."""
    n = diag.shape[0]
    return jnp.diag(diag) + jnp.diag(lower[1:], -1) + jnp.diag(upper[: n - 1], 1)
