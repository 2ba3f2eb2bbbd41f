"""Parameters of the slosh-tow system (SI units), Table 1 of Aslanov & Yudintsev."""

import dataclasses

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._misc import concrete, format_range

MU_EARTH = 3.986004418e14  # [m^3/s^2]
DEFAULT_ORBIT_RADIUS = 6_871_000.0  # [m], 500 km above a 6371 km sphere (MODELS.md §1)

_f = lambda default: eqx.field(converter=jnp.asarray, default=default)

# name -> (lower bound, lower bound open?, upper bound, meaning). Used for validation
# at construction and for the command line's error messages.
PARAM_BOUNDS: dict[str, tuple[float | None, bool, float | None, str]] = {
    "m1": (0.0, True, None, "tug mass [kg]"),
    "m2": (0.0, True, None, "debris mass [kg]"),
    "m3": (0.0, True, None, "fuel (pendulum) mass [kg]"),
    "x1": (None, False, None, "tether attachment on the debris axis [m]"),
    "x3": (None, False, None, "pendulum hinge on the debris axis [m]"),
    "l1": (0.0, True, None, "tether length [m]"),
    "l3": (0.0, True, None, "pendulum length [m]"),
    "Jx": (0.0, True, None, "debris longitudinal moment of inertia [kg m^2]"),
    "Jy": (0.0, True, None, "debris transverse moment of inertia, in-plane axis [kg m^2]"),
    "Jz": (0.0, True, None, "debris transverse moment of inertia about the orbit normal [kg m^2]"),
    "F": (0.0, False, None, "tug thrust [N]"),
    "orbit_radius": (6_371_000.0, True, None, "orbit radius of the centre of mass [m]"),
    "mu": (0.0, True, None, "gravitational parameter [m^3/s^2]"),
}




def check_param(name: str, value) -> None:
    """Raise ``ValueError`` naming ``name`` unless every element of ``value`` is allowed."""
    lo, lo_open, hi, what = PARAM_BOUNDS[name]
    v = concrete(value)
    if v is None:
        return
    rng = format_range(lo, lo_open, hi)
    bad = ~np.isfinite(v)
    if lo is not None:
        bad |= (v <= lo) if lo_open else (v < lo)
    if hi is not None:
        bad |= v > hi
    if np.any(bad):
        got = v[bad].flat[0] if v.ndim else v.item()
        raise ValueError(f"`{name}` ({what}) must be finite and in {rng}; got {got}.")


class TowParams(eqx.Module):
    """Tug, tether, debris and fuel of the planar slosh tow (SI units).

    Frames: the orbital frame ``S x0 y0`` has its origin at the system's centre of mass,
    ``y0`` along the geocentric radius vector, ``x0`` along-track; it rotates at the
    orbital rate about ``z = x0 x y0``, so the orbital velocity points along ``-x0`` and
    the thrust ``F`` along ``+x0`` is a braking (de-orbit) thrust.

    Attributes:
        m1: tug mass [kg].
        m2: debris (dry) mass [kg].
        m3: fuel mass, the equivalent-pendulum bob [kg].
        x1: tether attachment point on the debris' longitudinal axis, from its centre
            of mass [m].
        x3: pendulum hinge on the debris' longitudinal axis [m].
        l1: tether length [m].
        l3: pendulum length [m].
        Jx: debris moment of inertia about its longitudinal axis [kg m^2].
        Jy: debris moment of inertia about its transverse in-plane axis [kg m^2]
            (enters the gravity-gradient torque with ``Jx``).
        Jz: debris moment of inertia about the orbit normal [kg m^2] (kinetic energy).
        F: tug thrust along ``+x0`` [N].
        orbit_radius: radius of the centre of mass' circular orbit (the initial radius
            for the ``orbit`` model) [m].
        mu: gravitational parameter [m^3/s^2].

    Every field is a JAX array (changing a value never recompiles). Concrete values are
    validated at construction (``ValueError`` naming the parameter and its range);
    traced values (inside ``jit``/``vmap``) cannot be checked there.

    Example:
        >>> p = TowParams(l1=30.0, F=2.0)
        >>> float(p.total_mass)
        3700.0
    """

    m1: Float[Array, ""] = _f(200.0)
    m2: Float[Array, ""] = _f(3000.0)
    m3: Float[Array, ""] = _f(500.0)
    x1: Float[Array, ""] = _f(5.0)
    x3: Float[Array, ""] = _f(-1.0)
    l1: Float[Array, ""] = _f(100.0)
    l3: Float[Array, ""] = _f(1.0)
    Jx: Float[Array, ""] = _f(3000.0)
    Jy: Float[Array, ""] = _f(10000.0)
    Jz: Float[Array, ""] = _f(10000.0)
    F: Float[Array, ""] = _f(0.3)
    orbit_radius: Float[Array, ""] = _f(DEFAULT_ORBIT_RADIUS)
    mu: Float[Array, ""] = _f(MU_EARTH)

    def __check_init__(self):
        for name in PARAM_BOUNDS:
            check_param(name, getattr(self, name))

    @property
    def total_mass(self) -> Float[Array, ""]:
        """``M = m1 + m2 + m3`` [kg]."""
        return self.m1 + self.m2 + self.m3

    @property
    def orbital_rate(self) -> Float[Array, ""]:
        """Mean motion of the circular orbit ``w0 = sqrt(mu / r^3)`` [rad/s]."""
        return jnp.sqrt(self.mu / self.orbit_radius**3)

    def replace(self, **changes) -> "TowParams":
        """A copy with some fields changed (validated like the constructor)."""
        unknown = set(changes) - set(PARAM_BOUNDS)
        if unknown:
            raise ValueError(f"unknown TowParams field(s) {sorted(unknown)}; known: {list(PARAM_BOUNDS)}")
        kw = {k: getattr(self, k) for k in PARAM_BOUNDS} | changes
        return TowParams(**kw)


PARAM_NAMES = tuple(PARAM_BOUNDS)
assert PARAM_NAMES == tuple(f.name for f in dataclasses.fields(TowParams))
