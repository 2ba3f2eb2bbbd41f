"""Straight-tow equilibrium and linearisation of the spatial tow, with labelled modes.

Near the straight tow (debris axis, tether and fuel along ``x0``) the redundant
coordinates of :class:`~tether_jax.tow.spatial.SpatialTow` are charted by minimal ones
``xi = (rho_x, rho_y, rho_z, alpha, beta, phi, chi[, sigma][, du_1 ... du_n])``: the
debris' rotation (``q = (1, rho / 2) / sqrt(1 + |rho|^2 / 4)``, to first order the
rotation vector), the chord's angles, the fuel's body angles, the elastic stretch
``sigma`` [m] and the beads' displacements [m]. The Lagrangian and forces of the model,
pulled back through the chart, are linearised by :func:`tether_jax.mechanics.linearise`
about the equilibrium found by Newton's method (optimistix): ``A xi'' + G xi' + B xi = 0``.
The gyroscopic ``G`` is not zero out of the plane (the frame's rotation couples roll and
yaw of the debris), so the frequencies come from the quadratic eigenproblem.
"""

import equinox as eqx
import jax
import lineax as lx
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Array, Float

from ..._config import require_x64
from .._params import TowParams
from ._model import SpatialTow, TetherLine, _dir, _fuel_body, quaternion_matrix

MODE_LABELS = ("in-plane", "out-of-plane", "longitudinal", "tether transverse")


def _chart(model: SpatialTow):
    p = model.params
    nb = model.n_beads
    elastic = model.n_segments > 0

    def x_of(xi):
        rho = xi[0:3]
        q = jnp.concatenate([jnp.ones(1), 0.5 * rho]) / jnp.sqrt(1.0 + 0.25 * rho @ rho)
        alpha, beta, phi, chi = xi[3], xi[4], xi[5], xi[6]
        chord = p.l1 + (xi[7] if elastic else 0.0)
        d = chord * _dir(alpha, beta)
        e = quaternion_matrix(q) @ (p.l3 * _fuel_body(phi, chi))
        k = jnp.arange(1, nb + 1)[:, None] / (nb + 1)
        u = (k * jnp.array([p.l1, 0.0, 0.0])[None]).ravel() + xi[8:]
        return jnp.concatenate([d, q, e, u])

    n = 7 + (1 if elastic else 0) + 3 * nb
    return x_of, n


def _groups(model: SpatialTow, n: int):
    """Coordinate index -> group: 0 in-plane, 1 out-of-plane, 2 longitudinal,
    3 bead in-plane transverse, 4 bead out-of-plane transverse."""
    g = [1, 1, 0, 0, 1, 0, 1]
    if model.n_segments:
        g.append(2)
    g += [2, 3, 4] * model.n_beads
    return np.array(g[:n])


class SpatialLinearisation(eqx.Module):
    """Linearisation of the spatial tow about the straight-tow equilibrium.

    Attributes:
        xi0: the equilibrium in the chart coordinates (module docstring).
        A, G, B: mass [kg m^2 / kg], gyroscopic and stiffness matrices in ``xi``.
        omega_squared: ``omega^2`` [rad^2/s^2] of every mode, ascending (``-s^2`` of the
            roots ``s`` of ``det(A s^2 + G s + B) = 0``, one per pair; negative =
            unstable).
        shares: ``(modes, 4)`` kinetic-energy share of each mode in the groups of
            :data:`MODE_LABELS` (in-plane, out-of-plane, longitudinal, tether transverse).
        residual: largest generalised force left at ``xi0`` [N or N m].
    """

    xi0: Float[Array, " n"]
    A: Float[Array, "n n"]
    G: Float[Array, "n n"]
    B: Float[Array, "n n"]
    omega_squared: Float[Array, " n"]
    shares: Float[Array, "n 4"]
    residual: Float[Array, ""]


@eqx.filter_jit
def spatial_linearise(model: SpatialTow) -> SpatialLinearisation:
    """Straight-tow equilibrium and linearisation of ``model`` (jit-compatible)."""
    require_x64()
    x_of, n = _chart(model)
    mode = jnp.ones(model.n_segments)
    zx = jnp.zeros(model.n_coords)

    def rest_force(xi):
        """``J^T f`` at rest: the generalised force on the chart (constraint forces
        drop out, the chart satisfies the constraints identically)."""
        x, vjp = jax.vjp(x_of, xi)
        return vjp(model.equations(0.0, x, zx, mode)[1])[0]

    z = jnp.zeros(n)
    xi_guess = z
    if model.n_segments:  # stretched by the steady tension F (M - m1) / M
        p = model.params
        T = p.F * (model.total_mass() - p.m1) / model.total_mass()
        xi_guess = xi_guess.at[7].set(T * p.l1 / model.line.EA)
        k = jnp.arange(1, model.n_beads + 1) / (model.n_beads + 1)
        xi_guess = xi_guess.at[8::3].set(k * T * p.l1 / model.line.EA)
    # least-squares Newton steps: the roll about the debris axis is neutral when Jy = Jz
    newton = optx.Newton(rtol=1e-13, atol=1e-13, linear_solver=lx.SVD())
    sol = optx.root_find(lambda xi, _: rest_force(xi), newton, xi_guess, max_steps=50,
                         throw=False)
    xi0 = sol.value
    # d'Alembert's equations J^T (M (J xi'' + J' xi') - f(x, J xi')) = 0 linearised at
    # rest: A = J^T M J, G = -J^T (df/dx') J, B = -d(J^T f)/dxi
    # (one trace of the equations per matrix pair: M with df/dx', B with the residual)
    x0 = x_of(xi0)
    Jc = jax.jacfwd(x_of)(xi0)

    def f_and_M(v):
        M, f = model.equations(0.0, x0, v, mode)
        return f, M

    dfdv, M = jax.jacfwd(f_and_M, has_aux=True)(zx)
    A = Jc.T @ M @ Jc
    G = -Jc.T @ dfdv @ Jc
    r0, lin = jax.linearize(rest_force, xi0)
    B = -jax.vmap(lin, out_axes=1)(jnp.eye(n))
    Ainv = jnp.linalg.inv(A)
    S = jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-Ainv @ B, -Ainv @ G]])
    s, V = jnp.linalg.eig(S)
    w2 = -(s * s)
    # one root of each pair s, -s: sort by omega^2 then by Im(s), keep every other one
    order = jnp.lexsort((-jnp.imag(s), jnp.real(w2)))
    keep = order[::2]
    v = V[:n, keep]  # (n, modes)
    share = jnp.real(jnp.conj(v) * (A.astype(v.dtype) @ v))
    share = jnp.abs(share) / jnp.sum(jnp.abs(share), axis=0, keepdims=True)
    grp = _groups(model, n)
    sums = jnp.stack([jnp.sum(share[grp == k], axis=0) for k in range(5)], axis=-1)
    shares = jnp.stack([sums[:, 0], sums[:, 1], sums[:, 2], sums[:, 3] + sums[:, 4]], -1)
    res = jnp.max(jnp.abs(r0))
    return SpatialLinearisation(xi0, A, G, B, jnp.real(w2[keep]), shares, res)


def mode_labels(lin: SpatialLinearisation) -> list[str]:
    """A label of :data:`MODE_LABELS` for each mode: the group with the largest share."""
    return [MODE_LABELS[int(k)] for k in np.argmax(np.asarray(lin.shares), axis=1)]


def spatial_frequencies(
    params: TowParams,
    line: TetherLine | None = None,
    tether: str = "rigid",
    gravity: str = "paper",
) -> dict:
    """``omega_squared`` (ascending) and a label per mode of the straight spatial tow.

    Not jit-compatible (returns Python labels); :func:`spatial_linearise` is.
    """
    model = SpatialTow(params, TetherLine() if line is None else line, tether, gravity)
    lin = spatial_linearise(model)
    return {
        "omega_squared": np.asarray(lin.omega_squared),
        "modes": mode_labels(lin),
        "equilibrium_residual": float(lin.residual),
    }
