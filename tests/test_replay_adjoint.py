"""The replay adjoint (tether_jax.solve.ReplayAdjoint): gradients against diffrax's recursive
checkpointing and finite differences; jit, vmap, errors."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax  # noqa: F401  (x64)
from tether_jax import integrate
from tether_jax.design.tow import TowDesignProblem
from tether_jax.solve import ReplayAdjoint


class Forced(eqx.Module):
    """A damped, forced pendulum with a second, coupled coordinate (tuple state)."""

    k: jax.Array
    c: jax.Array
    a: jax.Array

    def __call__(self, t, y, args):
        q, v = y
        w = args["w"]
        qdd = -self.k * jnp.sin(q) - self.c * v + self.a * jnp.cos(w * t) * q[::-1]
        return v, qdd


TS = jnp.linspace(0.0, 6.0, 13)
Y0 = (jnp.array([0.4, -0.2]), jnp.array([0.0, 0.3]))


def loss(theta, adjoint):
    k, c, a, w, q00 = theta
    field = Forced(k, c, a)
    y0 = (Y0[0].at[0].set(q00), Y0[1])
    sol = integrate(field, y0, TS, {"w": w}, rtol=1e-10, atol=1e-12, max_steps=512,
                    adjoint=adjoint)
    q, v = sol.ys
    return jnp.sum(jnp.sin(q) ** 2 * TS[:, None]) + jnp.sum(v[-1] ** 3) + 0.1 * jnp.sum(q * v)


THETA = jnp.array([1.3, 0.1, 0.4, 1.7, 0.4])


@pytest.fixture(scope="module")
def grads():
    g_replay = jax.jit(jax.value_and_grad(lambda th: loss(th, ReplayAdjoint())))
    g_rca = jax.jit(jax.value_and_grad(lambda th: loss(th, None)))
    return g_replay, g_rca


def test_replay_matches_checkpointing_and_finite_differences(grads):
    g_replay, g_rca = grads
    v1, g1 = g_replay(THETA)
    v2, g2 = g_rca(THETA)
    assert float(v1) == pytest.approx(float(v2), rel=1e-14)  # same forward solve
    np.testing.assert_allclose(g1, g2, rtol=1e-12)  # both hold the steps constant
    f = jax.jit(lambda th: loss(th, None))
    eps = 1e-5
    fd = np.array([(f(THETA.at[i].add(eps)) - f(THETA.at[i].add(-eps))) / (2 * eps)
                   for i in range(THETA.size)])
    np.testing.assert_allclose(g1, fd, rtol=2e-5, atol=1e-8)  # FD: O(tol / eps) noise


def test_replay_under_vmap(grads):
    g_replay, _ = grads
    thetas = jnp.stack([THETA, THETA * jnp.array([1.1, 2.0, 0.5, 0.9, 1.2])])
    _, gv = jax.vmap(g_replay)(thetas)
    for th, g in zip(thetas, gv):
        np.testing.assert_allclose(g, g_replay(th)[1], rtol=1e-8)  # batched rounding


def test_replay_rejects_what_it_does_not_support():
    f = Forced(1.0, 0.1, 0.0)
    with pytest.raises(ValueError, match="solver"):
        integrate(f, Y0, TS, {"w": 1.0}, solver="tsit5", adjoint=ReplayAdjoint())
    with pytest.raises(ValueError, match="saveat"):
        integrate(f, Y0, TS, {"w": 1.0}, adjoint=ReplayAdjoint(),
                  saveat=__import__("diffrax").SaveAt(t1=True))
    with pytest.raises(TypeError):  # a custom_vjp: no forward mode
        jax.jvp(lambda th: loss(th, ReplayAdjoint()), (THETA,), (THETA,))


@pytest.mark.slow  # ~20 s on 2 loaded cores (the tow's gradient program compiles in ~15 s)
def test_tow_design_replay_gradient():
    """The design problem's merit-like scalar ``w . (objective, constraint)`` by the replay
    adjoint (one reverse pass, what the optimiser takes) against central differences,
    short horizon (the forward-mode Jacobian agreed to 1e-8 relative in a one-off run)."""
    prob = TowDesignProblem(horizon=150.0, n_out=16, adjoint="replay")
    x = jnp.array([30.0, 2.0, 60.0, 0.6])
    w = jnp.array([300.0, 1.0])  # the objective is ~1e-3 of the constraint's scale

    def merit(x):
        ev = prob(x)
        return w @ jnp.concatenate([ev.objective[None], ev.constraints])

    grad = jax.jit(jax.grad(merit))(x)
    f = jax.jit(merit)
    steps = 1e-3 * x  # smaller steps drown in the adaptive solve's O(tol / step) noise
    fd = jnp.array([(f(x.at[i].add(steps[i])) - f(x.at[i].add(-steps[i]))) / (2 * steps[i])
                    for i in range(4)])
    np.testing.assert_allclose(grad, fd, rtol=1e-4)
