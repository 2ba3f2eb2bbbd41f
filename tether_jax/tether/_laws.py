"""Deployment laws: the prescribed tether length l(t), l'(t), l''(t) of Secs. 3 and 5.

- :class:`KinematicLaw`: scenario 1, five stages, eq. (23).
- :class:`TensionLaw`: scenario 2, stage 1 at constant tension ``T0`` until the reel-out
  rate returns to ``v1``; stages 2-5 as scenario 1 from the (dynamic) end of stage 1.
- :class:`FamilyLaw`: the analytic family (14) / law (21), ``l = sqrt(x0^2 + v0^2 t^2)``.

Every law is an Equinox module of traced arrays, so new values never recompile and
gradients flow to every field. ``phase`` carries what a law learns during the run (the time
``t1`` and length ``l1`` at which the tension-controlled stage 1 ends; ignored by laws that
know them in closed form).
"""

import abc

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._misc import concrete_float


class LawPhase(eqx.Module):
    """Run-time data of a law: end time ``t1`` [s] and length ``l1`` [m] of stage 1."""

    t1: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    l1: Float[Array, ""] = eqx.field(converter=jnp.asarray)




def _cruise(t, t1, l1, v1, w1, l4):
    """Stages 2-5 from (t1, l1): constant rate v1, braking at w1 < 0 to rest at l4."""
    l3 = l4 + v1 * v1 / (2.0 * w1)
    t3 = t1 + (l3 - l1) / v1
    t4 = t3 - v1 / w1
    s = t - t3
    in_cruise = t < t3
    in_brake = (t >= t3) & (t < t4)
    l = jnp.where(
        in_cruise, l1 + v1 * (t - t1), jnp.where(in_brake, l3 + v1 * s + 0.5 * w1 * s * s, l4)
    )
    ldot = jnp.where(in_cruise, v1, jnp.where(in_brake, v1 + w1 * s, 0.0))
    lddot = jnp.where(in_cruise, 0.0, jnp.where(in_brake, w1, 0.0))
    return l, ldot, lddot, l3, t3, t4


class AbstractDeploymentLaw(eqx.Module):
    """A prescribed deployment law for the total deployed length."""

    @abc.abstractmethod
    def initial_length(self) -> Float[Array, ""]:
        """l(0) [m]."""

    @abc.abstractmethod
    def initial_rate(self) -> Float[Array, ""]:
        """l'(0) [m/s]."""

    @abc.abstractmethod
    def profile(self, t, phase: LawPhase):
        """``(l, l', l'')`` [m, m/s, m/s^2] at time ``t`` [s] (kinematic stages)."""

    def tension_controlled(self) -> bool:
        """Whether stage 1 is run at prescribed tension (scenario 2)."""
        return False

    def stage1_tension(self) -> Float[Array, ""]:
        """Tension T0 [N] of a tension-controlled stage 1 (0 for kinematic laws)."""
        return jnp.asarray(0.0)

    def stage1_end_rate(self) -> Float[Array, ""]:
        """Rate v1 [m/s] whose up-crossing ends a tension-controlled stage 1."""
        return jnp.asarray(0.0)

    def initial_phase(self) -> LawPhase:
        """Phase at t = 0 (placeholders for laws that find t1 at run time)."""
        return LawPhase(jnp.asarray(0.0), self.initial_length())

    def stage_times(self, phase: LawPhase) -> Float[Array, " 4"]:
        """Stage switch times ``t1..t4`` [s] (``inf`` where the law has none)."""
        return jnp.full((4,), jnp.inf)


class KinematicLaw(AbstractDeploymentLaw):
    """Scenario 1 of Sec. 3: five stages of constant l'' joined by the conditions (23).

    Stage 1 ``l'' = w0`` from ``l0, v0`` until ``l' = v1`` (``t1 = (v1 - v0)/w0``);
    stages 2-3 ``l' = v1`` (the capsule's ballistic coefficient switches at ``l2``);
    stage 4 ``l'' = w1`` from ``l3 = l4 + v1^2/(2 w1)`` until ``l' = 0`` at ``l4``;
    stage 5 ``l = l4``.

    Attributes:
        l0: initial length [m]; v0: initial rate [m/s]; w0: stage-1 acceleration [m/s^2];
        v1: cruise rate [m/s]; w1: braking acceleration [m/s^2];
        l2: length at t2 (capsule inflation) [m]; l4: final length [m].

    Example:
        >>> law = KinematicLaw()
        >>> [round(float(t), 3) for t in law.stage_times(law.initial_phase())]
        [384.615, 2902.846, 30402.846, 31402.846]
    """

    l0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    v0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.5)
    w0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=-0.0013)
    v1: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    w1: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=-0.001)
    l2: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=3000.0)
    l4: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=31000.0)

    def __check_init__(self):
        check_kinematic_consistency(self.l0, self.v0, self.w0, self.v1, self.w1, self.l2, self.l4)

    def initial_length(self):
        return self.l0

    def initial_rate(self):
        return self.v0

    def _t1_l1(self):
        t1 = (self.v1 - self.v0) / self.w0
        return t1, self.l0 + self.v0 * t1 + 0.5 * self.w0 * t1 * t1

    def initial_phase(self):
        t1, l1 = self._t1_l1()
        return LawPhase(t1, l1)

    def profile(self, t, phase):
        t1, l1 = self._t1_l1()
        lc, vc, ac, *_ = _cruise(t, t1, l1, self.v1, self.w1, self.l4)
        stage1 = t < t1
        l = jnp.where(stage1, self.l0 + self.v0 * t + 0.5 * self.w0 * t * t, lc)
        ldot = jnp.where(stage1, self.v0 + self.w0 * t, vc)
        lddot = jnp.where(stage1, self.w0, ac)
        return l, ldot, lddot

    def stage_times(self, phase):
        t1, l1 = self._t1_l1()
        t2 = t1 + (self.l2 - l1) / self.v1
        *_, t3, t4 = _cruise(t1, t1, l1, self.v1, self.w1, self.l4)
        return jnp.stack([t1, t2, t3, t4])


class TensionLaw(AbstractDeploymentLaw):
    """Scenario 2 of Sec. 3: stage 1 at constant tension, then stages 2-5 as scenario 1.

    During stage 1 the length is free and ``l' = (r1 - r2).(v1 - v2)/l``; it ends at the
    first up-crossing ``l' = v1`` (``t1``, ``l1`` found by event location). Afterwards
    ``l = l1 + v1 (t - t1)`` until ``l3 = l4 + v1^2/(2 w1)``, braking at ``w1`` to ``l4``.

    Attributes:
        tension: stage-1 tension T0 [N]; l0: initial length [m]; v0: initial rate [m/s]
        (scenario 2's own, 1 m/s); v1, w1, l2, l4: as :class:`KinematicLaw`.

    Example:
        >>> TensionLaw().tension_controlled()
        True
    """

    tension: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.025)
    l0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    v0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    v1: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    w1: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=-0.001)
    l2: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=3000.0)
    l4: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=31000.0)

    def __check_init__(self):
        _check("T0", self.tension, lambda x: x > 0, "must be > 0")
        _check("l0", self.l0, lambda x: x > 0, "must be > 0")
        _check("v1", self.v1, lambda x: x > 0, "must be > 0")
        _check("w1", self.w1, lambda x: x < 0, "must be < 0 (braking)")
        l3 = concrete_float(self.l4 + self.v1 * self.v1 / (2.0 * self.w1))
        l2 = concrete_float(self.l2)
        if l3 is not None and l2 is not None and not l3 > l2:
            raise ValueError(
                f"inconsistent law (23): l3 = l4 + v1^2/(2 w1) = {l3:g} m must "
                f"exceed l2 = {l2:g} m (increase l4 or |w1|)"
            )

    def initial_length(self):
        return self.l0

    def initial_rate(self):
        return self.v0

    def tension_controlled(self):
        return True

    def stage1_tension(self):
        return self.tension

    def stage1_end_rate(self):
        return self.v1

    def profile(self, t, phase):
        l, ldot, lddot, *_ = _cruise(t, phase.t1, phase.l1, self.v1, self.w1, self.l4)
        return l, ldot, lddot

    def stage_times(self, phase):
        t2 = phase.t1 + (self.l2 - phase.l1) / self.v1
        *_, t3, t4 = _cruise(phase.t1, phase.t1, phase.l1, self.v1, self.w1, self.l4)
        return jnp.stack([phase.t1, t2, t3, t4])


class FamilyLaw(AbstractDeploymentLaw):
    """The law (21) along the analytic family (14): ``l = sqrt(x0^2 + v0^2 t^2)``.

    ``x0 = -2 v0 / (3 omega0)`` from ``2 v0 + 3 omega0 x0 = 0``; ``l l'' + l'^2 = v0^2``.

    Attributes:
        v0: family rate [m/s] (the paper's -1 m/s: the capsule moves towards the Earth).
        mean_motion: omega0 of the initial orbit [rad/s].

    Example:
        >>> round(float(FamilyLaw(-1.0, 0.0011613051152547418).x0), 3)
        574.067
    """

    v0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=-1.0)
    mean_motion: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0011613051152547418)

    def __check_init__(self):
        _check("family_v0", self.v0, lambda x: x != 0, "must be nonzero")
        _check("mean_motion", self.mean_motion, lambda x: x > 0, "must be > 0")

    @property
    def x0(self) -> Float[Array, ""]:
        """Along-track offset x0 [m] of the family (14), ``-2 v0/(3 omega0)``."""
        return -2.0 * self.v0 / (3.0 * self.mean_motion)

    def initial_length(self):
        return jnp.abs(self.x0)

    def initial_rate(self):
        return jnp.asarray(0.0)

    def profile(self, t, phase):
        l = jnp.sqrt(self.x0**2 + (self.v0 * t) ** 2)
        ldot = self.v0**2 * t / l
        lddot = (self.v0**2 - ldot**2) / l
        return l, ldot, lddot

    def insertion_times(self, segment_length, offset, count: int) -> Float[Array, " count"]:
        """Closed-form insertion times after (32), with ``|v0|`` (the paper divides by v0).

        ``tau_k = sqrt((k a + lambda)^2 - x0^2) / |v0|``, ``k = 1..count``.
        """
        k = jnp.arange(1, count + 1, dtype=float)
        return jnp.sqrt((k * segment_length + offset) ** 2 - self.x0**2) / jnp.abs(self.v0)


def _check(name, value, ok, what):
    v = concrete_float(value)
    if v is not None and not ok(v):
        raise ValueError(f"{name} {what}, got {v:g}")


def check_kinematic_consistency(l0, v0, w0, v1, w1, l2, l4) -> None:
    """Raise ``ValueError`` naming the parameter if the scenario-1 law violates (23).

    The conditions (23) fix ``t1 = (v1 - v0)/w0``, ``l1``, ``t2 = t1 + (l2 - l1)/v1``,
    ``l3 = l4 + v1^2/(2 w1)``, ``t3 = t2 + (l3 - l2)/v1``, ``t4 = t3 - v1/w1``; the law is
    consistent when ``0 < t1 < t2 < t3 < t4`` and every length is positive. Traced values
    are not checked (use concrete values to validate).
    """
    vals = [concrete_float(x) for x in (l0, v0, w0, v1, w1, l2, l4)]
    if any(v is None for v in vals):
        return
    l0, v0, w0, v1, w1, l2, l4 = vals
    if not l0 > 0:
        raise ValueError(f"l0 must be > 0, got {l0:g}")
    if not v1 > 0:
        raise ValueError(f"v1 must be > 0 (cruise reel-out), got {v1:g}")
    if not w1 < 0:
        raise ValueError(f"w1 must be < 0 (braking to rest), got {w1:g}")
    if w0 == 0:
        if v0 != v1:
            raise ValueError(f"inconsistent law (23): w0 = 0 needs v0 = v1, got v0 = {v0:g}")
        raise ValueError("w0 must be nonzero: stage 1 must take a positive time t1")
    t1 = (v1 - v0) / w0
    if not t1 > 0:
        raise ValueError(
            f"inconsistent law (23): t1 = (v1 - v0)/w0 = {t1:g} s must be > 0 "
            f"(w0 = {w0:g} must have the sign of v1 - v0 = {v1 - v0:g})"
        )
    if v0 + w0 * t1 < 0 or min(v0, v1) < 0:
        raise ValueError(f"v0 must be >= 0 (the tether cannot reel in), got {v0:g}")
    l1 = l0 + v0 * t1 + 0.5 * w0 * t1 * t1
    if not l2 > l1:
        raise ValueError(f"inconsistent law (23): l2 = {l2:g} m must exceed l1 = l(t1) = {l1:g} m")
    l3 = l4 + v1 * v1 / (2.0 * w1)
    if not l3 > l2:
        raise ValueError(
            f"inconsistent law (23): l3 = l4 + v1^2/(2 w1) = {l3:g} m must "
            f"exceed l2 = {l2:g} m (increase l4 or |w1|)"
        )
