"""Diagnostics of Secs. 3-4 along a :class:`ChainResult`.

x, y, z: capsule relative to the satellite, ``r_N - r_1``, in the orbital frame (19) of the
system's centre of mass; phi = atan(x/z); K = rho(P_N)/min_t rho(P_N); d = largest distance
of the interior points from the segment P_1 P_N (MODELS.md: the paper's "P1P2" can only
mean P1PN); T_min, T_max over the deployed segments, T_1 at the satellite, T_{N-1} at the
capsule; deployed (polyline) length, prescribed length and reel-out rate.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from ..environment import orbital_frame
from ._chain import BeadChain, ChainConfig, ChainState
from ._deploy import ChainResult


class Diagnostics(eqx.Module):
    """Per-output-time diagnostics, every field ``(times,)``.

    Attributes:
        t: [s]. x, y, z: orbital-frame components of ``r_N - r_1`` [m].
        phi: atan(x/z) [rad]. d: chain deviation [m]. density: rho at the capsule
        [kg/m^3]. density_ratio: K [-]. tension_min, tension_max, tension_satellite,
        tension_capsule: [N]. length: polyline length [m]. length_law: prescribed length [m]
        (polyline length while tension-controlled). length_rate: reel-out rate [m/s].
        num_points: N(t).
    """

    t: Float[Array, " times"]
    x: Float[Array, " times"]
    y: Float[Array, " times"]
    z: Float[Array, " times"]
    phi: Float[Array, " times"]
    d: Float[Array, " times"]
    density: Float[Array, " times"]
    density_ratio: Float[Array, " times"]
    tension_min: Float[Array, " times"]
    tension_max: Float[Array, " times"]
    tension_satellite: Float[Array, " times"]
    tension_capsule: Float[Array, " times"]
    length: Float[Array, " times"]
    length_law: Float[Array, " times"]
    length_rate: Float[Array, " times"]
    num_points: Int[Array, " times"]


def _one(model: BeadChain, t, y: ChainState, config: ChainConfig, frame: str):
    n = model.num_points
    tension, _ = model.tensions_and_accelerations(t, y, config)
    j = jnp.arange(1, n)
    active = j >= config.first
    w = model.point_weights(config)
    R = jnp.sum(w[:, None] * y.position, axis=0) / jnp.sum(w)
    Rd = jnp.sum(w[:, None] * y.velocity, axis=0) / jnp.sum(w)
    if frame == "greenwich":
        omega = model.environment.earth_rotation_rate
        Rd = Rd - jnp.cross(jnp.array([0.0, 0.0, 1.0]) * omega, R)
    f = orbital_frame(R, Rd)
    rel = f @ (y.position[-1] - y.position[0])
    # chain deviation from the segment P1-PN
    p1, pn = y.position[0], y.position[-1]
    seg = pn - p1
    s = jnp.clip((y.position - p1[None]) @ seg / jnp.dot(seg, seg), 0.0, 1.0)
    off = y.position - (p1[None] + s[:, None] * seg[None])
    dist2 = jnp.sum(off * off, axis=-1)
    slot = jnp.arange(n)
    # the norm only where it is > 0: its gradient at 0 (the end points, the reel) is NaN
    interior = (slot >= config.first) & (slot < n - 1) & (dist2 > 0.0)
    d = jnp.max(jnp.where(interior, jnp.sqrt(jnp.where(interior, dist2, 1.0)), 0.0))
    rho = model.environment.density(t, y.position[-1])
    first = config.first
    dr = y.position[first] - y.position[0]
    rate = jnp.dot(dr, y.velocity[first] - y.velocity[0]) / jnp.linalg.norm(dr)
    length = model.deployed_length(t, y, config)
    l_law = jnp.where(config.tension_control, length, model.law_length(t, config)[0])
    return dict(
        x=rel[0],
        y=rel[1],
        z=rel[2],
        phi=jnp.arctan(rel[0] / rel[2]),
        d=d,
        density=rho,
        tension_min=jnp.min(jnp.where(active, tension, jnp.inf)),
        tension_max=jnp.max(jnp.where(active, tension, -jnp.inf)),
        tension_satellite=tension[first - 1],
        tension_capsule=tension[-1],
        length=length,
        length_law=l_law,
        length_rate=rate,
        num_points=n - first + 1,
    )


def chain_diagnostics(
    model: BeadChain, result: ChainResult, *, frame: str = "inertial"
) -> Diagnostics:
    """Diagnostics of a :class:`ChainResult` at its output times.

    Args:
        model: the model that produced ``result``.
        result: from :func:`deploy` or :func:`simulate_chain`.
        frame: ``"inertial"`` (default: the orbital frame (19) built from the ECI velocity
            of the centre of mass) or ``"greenwich"`` (built from the Earth-relative
            velocity, as the paper's Greenwich-frame equations do; tilted by up to a few
            degrees).

    Returns:
        :class:`Diagnostics`.
    """
    if frame not in ("inertial", "greenwich"):
        raise ValueError(f"`frame` must be 'inertial' or 'greenwich', got {frame!r}.")
    return _diagnostics(model, result, frame)


@eqx.filter_jit
def _diagnostics(model: BeadChain, result: ChainResult, frame: str) -> Diagnostics:
    # one compiled program: op by op, the vmapped tension solve runs much slower
    # (docs/performance.md, section "Chain: where the time goes")
    configs = ChainConfig(
        result.first,
        result.satellite_mass,
        result.tension_control,
        jax.tree.map(lambda x: jnp.broadcast_to(x, result.ts.shape), result.phase),
    )
    out = jax.vmap(lambda t, y, c: _one(model, t, y, c, frame))(result.ts, result.states, configs)
    dens = out["density"]
    dmin = jnp.min(dens)
    ratio = jnp.where(dmin > 0, dens / jnp.where(dmin > 0, dmin, 1.0), 1.0)
    return Diagnostics(t=result.ts, density_ratio=ratio, **out)
