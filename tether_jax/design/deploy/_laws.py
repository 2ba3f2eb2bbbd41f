"""The deployment design variables and the laws they map to (Sazonov 2006, Sec. 3).

Scenario 1: ``x = (v0, cruise_ratio, stage1_fraction, brake_fraction)`` ->
:class:`tether_jax.tether.KinematicLaw`, consistent with (23) by construction
(:func:`law_from_design`); scenario 2: ``x = (T0, brake_fraction)`` ->
:class:`tether_jax.tether.TensionLaw` (:func:`tension_law_from_design`). The smoothed laws
(:class:`SmoothKinematicLaw`, :class:`SmoothTensionLaw`) spread each design-dependent jump
of ``l''`` over a short window so that autodiff sees its timing; the boxes
(:func:`default_deploy_box`, :func:`default_tension_box`) bound the designs.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ... import tether as tt
from .._box import Box

DEPLOY_NAMES = ("v0", "cruise_ratio", "stage1_fraction", "brake_fraction")
"""Names of the deployment design variables, in order."""

TENSION_NAMES = ("T0", "brake_fraction")
"""Names of the scenario-2 design variables, in order."""

SCENARIOS = ("1", "2")
"""Scenarios the design layer optimises."""


def paper_deploy_design() -> np.ndarray:
    """The paper's scenario 1 as a design: v0 = 1.5 m/s, v1 = 1 m/s, w0 = -0.0013 m/s^2,
    w1 = -0.001 m/s^2 (l0 = 1 m, l2 = 3000 m, l4 = 31000 m)."""
    law = tt.KinematicLaw()
    return design_from_law(law)


def design_from_law(law) -> np.ndarray:
    """The design vector of a concrete :class:`tether_jax.tether.KinematicLaw`."""
    v0, v1, w0, w1 = (float(law.v0), float(law.v1), float(law.w0), float(law.w1))
    l0, l2, l4 = float(law.l0), float(law.l2), float(law.l4)
    t1 = (v1 - v0) / w0
    l1 = l0 + v0 * t1 + 0.5 * w0 * t1 * t1
    brake = v1 * v1 / (-2.0 * w1)
    return np.array([v0, v1 / v0, (l1 - l0) / (l2 - l0), brake / (l4 - l2)])


def law_from_design(x: Float[Array, " 4"], *, l0=1.0, l2=3000.0, l4=31000.0):
    """The :class:`tether_jax.tether.KinematicLaw` of a design (consistent with (23)).

    Example:
        >>> law = law_from_design(jnp.asarray(paper_deploy_design()))
        >>> round(float(law.w0), 6), round(float(law.w1), 6)
        (-0.0013, -0.001)
    """
    v0, ratio, f1, fb = x[0], x[1], x[2], x[3]
    _check_fractions(("cruise_ratio", ratio), ("stage1_fraction", f1), ("brake_fraction", fb))
    v1 = ratio * v0
    t1 = 2.0 * f1 * (l2 - l0) / (v0 + v1)
    w0 = (v1 - v0) / t1
    w1 = -(v1 * v1) / (2.0 * fb * (l4 - l2))
    return tt.KinematicLaw(l0=l0, v0=v0, w0=w0, v1=v1, w1=w1, l2=l2, l4=l4)


def _check_fractions(*named) -> None:
    """Raise if a concrete design fraction lies outside the open interval (0, 1) (traced
    values pass: the :class:`Box` keeps the optimiser's designs inside)."""
    for name, v in named:
        try:
            f = float(v)
        except (jax.errors.ConcretizationTypeError, jax.errors.TracerArrayConversionError,
                TypeError):
            continue
        if not 0.0 < f < 1.0:
            raise ValueError(f"design `{name}` must lie in (0, 1), got {f!r}.")


def paper_tension_design() -> np.ndarray:
    """The paper's scenario 2 as a design: T0 = 0.025 N, brake fraction 1/56 (v1 = 1 m/s,
    w1 = -0.001 m/s^2, l2 = 3000 m, l4 = 31000 m)."""
    return tension_design_from_law(tt.TensionLaw())


def tension_design_from_law(law) -> np.ndarray:
    """The design vector ``(T0, brake_fraction)`` of a concrete
    :class:`tether_jax.tether.TensionLaw`."""
    v1, w1, l2, l4 = (float(law.v1), float(law.w1), float(law.l2), float(law.l4))
    return np.array([float(law.tension), v1 * v1 / (-2.0 * w1) / (l4 - l2)])


def tension_law_from_design(x: Float[Array, " 2"], *, l0=1.0, v0=1.0, v1=1.0, l2=3000.0,
                            l4=31000.0):
    """The :class:`tether_jax.tether.TensionLaw` of a design ``(T0 [N], brake_fraction)``.

    ``w1 = -v1^2 / (2 fb (l4 - l2))``, so ``l3 = l4 - fb (l4 - l2) > l2`` for every
    ``fb < 1`` (the part of (23) a tension law must satisfy before the run; ``t1``, ``l1``
    come from the stage-1 event).

    Example:
        >>> law = tension_law_from_design(jnp.asarray(paper_tension_design()))
        >>> round(float(law.tension), 6), round(float(law.w1), 6)
        (0.025, -0.001)
    """
    _check_fractions(("brake_fraction", x[1]))
    w1 = -(v1 * v1) / (2.0 * x[1] * (l4 - l2))
    return tt.TensionLaw(tension=x[0], l0=l0, v0=v0, v1=v1, w1=w1, l2=l2, l4=l4)


def _ramp_integrals(s, eps):
    """``H``, ``int H`` and ``int int H`` of the quintic smooth step ``H`` centred on
    ``s = 0`` with width ``eps`` (``H = 0`` before, 1 after)."""
    u = jnp.clip(s / eps + 0.5, 0.0, 1.0)
    after = jnp.maximum(s - 0.5 * eps, 0.0)
    h = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    i1 = eps * u**4 * (2.5 + u * (-3.0 + u)) + after
    i2 = (eps * eps * u**5 * (0.5 - 0.5 * u + u * u / 7.0)
          + 0.5 * eps * after + 0.5 * after * after)
    return h, i1, i2


def _smooth_brake(t, t3, t4, w1, eps):
    """Contributions ``(dl, dl', dl'')`` of stage 4 (``l'' = w1`` on ``[t3, t4]``) with
    both jumps of ``l''`` spread over ``eps`` seconds: added to the cruise
    ``l1 + v1 (t - t1)``. Zero before ``t3 - eps/2``; from ``t4 + eps/2`` on,
    ``dl = w1 (t4 - t3) (t - (t3 + t4)/2)`` and ``dl' = w1 (t4 - t3)``, as for the sharp
    brake (the ``eps^2/56`` offsets of the two windows cancel)."""
    h3, a3, b3 = _ramp_integrals(t - t3, eps)
    h4, a4, b4 = _ramp_integrals(t - t4, eps)
    return w1 * (b3 - b4), w1 * (a3 - a4), w1 * (h3 - h4)


class SmoothKinematicLaw(tt.AbstractDeploymentLaw):
    """Scenario 1 (a :class:`tether_jax.tether.KinematicLaw`) with each jump of ``l''``
    (at ``t1``, ``t3``, ``t4``) spread over ``smoothing`` seconds by a C2 smooth step.

    The smooth step is antisymmetric about the switch, so ``l'`` equals the paper law's
    outside the windows and ``l`` differs from it by at most ``|w| smoothing^2/56``
    (below 1 cm for the paper's law and 20 s). Why: with switches at design-dependent
    times and diffrax's step locations carrying no derivative, a sharp switch hides its
    timing derivative from autodiff; a smooth one does not (checked against central
    differences in the tests). ``stage_times`` gives no jump times (nothing to land on).

    Attributes:
        law: the :class:`tether_jax.tether.KinematicLaw` being smoothed.
        smoothing: window width [s] (must be shorter than every stage).
    """

    law: tt.KinematicLaw
    smoothing: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=20.0)

    def initial_length(self):
        return self.law.l0

    def initial_rate(self):
        return self.law.v0

    def initial_phase(self):
        return self.law.initial_phase()

    def switch_times(self) -> Float[Array, " 4"]:
        """``t1 .. t4`` [s] of the underlying law."""
        return self.law.stage_times(self.law.initial_phase())

    def profile(self, t, phase):
        k = self.law
        t1, _, t3, t4 = (self.switch_times()[i] for i in range(4))
        eps = self.smoothing
        h1, a1, b1 = _ramp_integrals(t - t1, eps)
        bl, bv, ba = _smooth_brake(t, t3, t4, k.w1, eps)
        l = k.l0 + k.v0 * t + k.w0 * (0.5 * t * t - b1) + bl
        ldot = k.v0 + k.w0 * (t - a1) + bv
        lddot = k.w0 * (1.0 - h1) + ba
        return l, ldot, lddot


class SmoothTensionLaw(tt.AbstractDeploymentLaw):
    """Scenario 2 (a :class:`tether_jax.tether.TensionLaw`) with the jumps of ``l''`` at
    the braking start ``t3`` and the stop ``t4`` spread over ``smoothing`` seconds, as in
    :class:`SmoothKinematicLaw`.

    Stage 1 is unchanged: tension ``T0``, free length, ended by the event ``l' = v1``,
    whose time ``t1`` and length ``l1`` (``phase``) are differentiable through the event
    (implicit function theorem). ``t3 = t1 + (l3 - l1)/v1`` and ``t4 = t3 - v1/w1`` move
    with them and with ``w1``; a sharp switch there leaves its timing derivative to the
    solver's step locations, which carry none (the sharp law's gradient check is 8x worse,
    docs/design.md), a smooth one puts it in the vector field. After ``t1``,
    ``l'`` equals the paper law's outside the two windows and ``l`` differs from it by at
    most ``|w1| smoothing^2/56`` (7 mm for ``w1 = -0.001`` m/s^2 and 20 s), and not at all
    from ``t4 + smoothing/2`` on (``l = l4``). ``stage_times`` gives no jump times.

    Attributes:
        law: the :class:`tether_jax.tether.TensionLaw` being smoothed.
        smoothing: window width [s] (must be shorter than the cruise and the braking).
    """

    law: tt.TensionLaw
    smoothing: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=20.0)

    def initial_length(self):
        return self.law.l0

    def initial_rate(self):
        return self.law.v0

    def tension_controlled(self):
        return True

    def stage1_tension(self):
        return self.law.tension

    def stage1_end_rate(self):
        return self.law.v1

    def switch_times(self, phase) -> Float[Array, " 4"]:
        """``t1 .. t4`` [s] of the underlying law for the stage-1 end ``phase``."""
        return self.law.stage_times(phase)

    def profile(self, t, phase):
        k = self.law
        _, _, t3, t4 = (self.switch_times(phase)[i] for i in range(4))
        bl, bv, ba = _smooth_brake(t, t3, t4, k.w1, self.smoothing)
        return phase.l1 + k.v1 * (t - phase.t1) + bl, k.v1 + bv, ba


def default_deploy_box() -> Box:
    """Bounds: v0 in [0.5, 3] m/s, v1/v0 in [0.2, 0.95], stage-1 fraction in [0.05, 0.98],
    brake fraction in [0.002, 0.95] (log-scaled).

    The brake-fraction floor keeps the braking stage (``2 fb (l4 - l2) / v1`` seconds) at
    39 s or longer even at the box's fastest cruise (``v1 = 2.85`` m/s), twice the 20 s
    smoothing window of :class:`SmoothKinematicLaw`; at the paper's ``v1 = 1`` m/s it is
    56 m of braking at ``w1 = -0.0089`` m/s^2."""
    return Box(DEPLOY_NAMES, [0.5, 0.2, 0.05, 0.002], [3.0, 0.95, 0.98, 0.95],
               (False, False, False, True))


def default_tension_box() -> Box:
    """Bounds of the scenario-2 design: T0 in [0.005, 0.0255] N and brake fraction in
    [0.002, 0.95], both log-scaled.

    The T0 ceiling keeps stage 1 a deployment (two-body, J2, paper start): the lowest
    reel-out rate of stage 1 falls with T0 (0.83 m/s at 0.015 N, 0.10 m/s at the paper's
    0.025 N) and reaches 0 at 0.0259 N; above it the reel must wind the tether back in
    (minimum rate -0.12 m/s at 0.027 N), and above 0.02961 N the rate never returns to
    ``v1``, so stage 1 never ends (``t1`` = 2192, 2347, 4150 s at 0.025, 0.027,
    0.029 N). At the ceiling ``t1`` is about 2.2e3 s, well inside the default
    :attr:`DeployDesignProblem.stage1_horizon` (4000 s). The floor is below any useful
    ``T_min`` (the constraint, not the box, bounds T0 from below). Brake-fraction floor as
    :func:`default_deploy_box` (112 s of braking at ``v1 = 1`` m/s)."""
    return Box(TENSION_NAMES, [0.005, 0.002], [0.0255, 0.95], (True, True))
