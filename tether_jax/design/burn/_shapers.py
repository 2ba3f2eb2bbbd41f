"""Classical input shaping of the tug's burn, built from the spatial tow's own modes.

A burn of velocity change ``dv`` at most ``F_max`` is, unshaped, the rectangle
``F_max`` for ``tau0 = M dv / F_max`` (``M`` the total mass). A shaper is a sequence of
impulses ``(A_i, t_i)`` with ``sum A_i = 1``; the shaped burn is the rectangle convolved
with it, ``F(t) = F_max sum_i A_i [t_i <= t < t_i + tau0]``: the same impulse
``M dv``, never above ``F_max``, and a residual vibration of a linear mode of natural
frequency ``omega`` and damping ratio ``zeta`` that the shaper cancels (Singer &
Seering's ZV and ZVD; Smith's Posicast; their convolution for several modes). The
shapers here:

- ``step``: the rectangle itself (on-off);
- ``posicast``: Smith's half steps, ``A = (1/2, 1/2)`` at ``(0, pi / omega)`` (the
  undamped half period; damping ignored);
- ``zv``: ``A = (1, K) / (1 + K)`` at ``(0, Td / 2)``, ``K = exp(-zeta pi / sqrt(1 -
  zeta^2))``, ``Td = 2 pi / (omega sqrt(1 - zeta^2))``;
- ``zvd``: ``A = (1, 2K, K^2) / (1 + K)^2`` at ``(0, Td / 2, Td)``;
- ``zvd_multi``: ZVD of the longitudinal (stretch) mode convolved with ZVD of the lowest
  in-plane swing mode (multi-mode by convolution);
- ``bang_off_bang``: two full-thrust pulses of ``tau0 / 2`` whose starts are an odd
  multiple of ``Td / 2`` apart (the smallest that leaves a gap ``>= 0``): full thrust,
  off, full thrust.

Every step of a shaped profile is a linear ramp of width ``ramp`` [s] centred on the
ideal step time (the first at ``t = 0`` is a jump), which keeps the impulse exact; the
result is a :class:`~tether_jax.tow.ThrustProfile` (``tow simulate
--thrust-profile``). The modes come from :func:`burn_modes` (the eigenvalues of the
linearisation of :func:`tether_jax.tow.spatial.spatial_linearise`, i.e. ``tow
frequencies --model spatial``, at the thrust ``F_max``).
"""

import math

import numpy as np

from ...tow import ThrustProfile, TowParams
from ...tow.spatial import SpatialTow, TetherLine

SHAPER_NAMES = ("step", "posicast", "zv", "zvd", "zvd_multi", "bang_off_bang")
"""Names of the classical burn profiles, in report order."""


def burn_modes(params: TowParams, line: TetherLine, *, tether: str = "elastic",
               gravity: str = "paper") -> list[dict]:
    """Natural frequency ``omega`` [rad/s], damping ratio ``zeta`` and label of every
    oscillatory mode of the straight tow at the thrust ``params.F``, ascending.

    From the roots ``s`` of ``det(A s^2 + G s + B) = 0`` of the linearisation (``G``
    holds the tether damping and the gyroscopic terms): ``omega = |s|``, ``zeta =
    -Re(s) / |s|``; the neutral roll (``omega < 1e-8``) is left out. Labels as
    :func:`tether_jax.tow.spatial.mode_labels`.
    """
    from ...tow.spatial import mode_labels, spatial_linearise

    lin = spatial_linearise(SpatialTow(params, line, tether, gravity))
    A, G, B = (np.asarray(m) for m in (lin.A, lin.G, lin.B))
    n = A.shape[0]
    Ainv = np.linalg.inv(A)
    S = np.block([[np.zeros((n, n)), np.eye(n)], [-Ainv @ B, -Ainv @ G]])
    s = np.linalg.eigvals(S)
    order = np.lexsort((-np.imag(s), np.real(-(s * s))))  # as spatial_linearise
    keep = s[order[::2]]
    labels = mode_labels(lin)
    out = []
    for root, label in zip(keep, labels, strict=True):
        w = float(abs(root))
        if w < 1e-8:
            continue
        out.append({"omega": w, "zeta": float(-root.real / w), "label": label})
    return sorted(out, key=lambda m: m["omega"])


def _check_mode(omega, zeta):
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"`omega` must be finite and > 0 [rad/s], got {omega!r}.")
    if not (math.isfinite(zeta) and 0 <= zeta < 1):
        raise ValueError(f"`zeta` must be in [0, 1), got {zeta!r}.")


def zv(omega: float, zeta: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Zero-vibration shaper ``(amplitudes, times [s])`` of a mode."""
    _check_mode(omega, zeta)
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    Td = 2 * math.pi / (omega * math.sqrt(1 - zeta**2))
    return np.array([1.0, K]) / (1 + K), np.array([0.0, Td / 2])


def zvd(omega: float, zeta: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Zero-vibration-and-derivative shaper ``(amplitudes, times [s])`` of a mode."""
    _check_mode(omega, zeta)
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    Td = 2 * math.pi / (omega * math.sqrt(1 - zeta**2))
    return np.array([1.0, 2 * K, K * K]) / (1 + K) ** 2, np.array([0.0, Td / 2, Td])


def posicast(omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Smith's Posicast: two half steps half an undamped period apart."""
    _check_mode(omega, 0.0)
    return np.array([0.5, 0.5]), np.array([0.0, math.pi / omega])


def convolve(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]):
    """Convolution of two shapers (cancels the modes of both); coincident impulses
    (within 1e-9 s) merged."""
    amp = np.outer(a[0], b[0]).ravel()
    t = np.add.outer(a[1], b[1]).ravel()
    order = np.argsort(t, kind="stable")
    amp, t = amp[order], t[order]
    keep_t, keep_a = [t[0]], [amp[0]]
    for ti, ai in zip(t[1:], amp[1:], strict=True):
        if ti - keep_t[-1] < 1e-9:
            keep_a[-1] += ai
        else:
            keep_t.append(ti)
            keep_a.append(ai)
    return np.array(keep_a), np.array(keep_t)


def shaped_profile(amplitudes, times, level: float, duration: float,
                   ramp: float = 0.2) -> ThrustProfile:
    """``F(t) = level sum_i A_i [t_i <= t < t_i + duration]`` as a piecewise-linear
    profile, each step a ramp of width ``min(ramp, half the shortest gap)`` [s] centred on
    it (the first, at ``t = 0``, a jump), ending at 0: the impulse is exactly
    ``level duration sum A_i`` [N s]."""
    amplitudes, times = np.asarray(amplitudes, float), np.asarray(times, float)
    if times.min() != 0.0:
        raise ValueError("a shaper's first impulse must be at t = 0.")
    if not duration > 0:
        raise ValueError(f"`duration` must be > 0 [s], got {duration!r}.")
    edges = np.concatenate([times, times + duration])
    jumps = np.concatenate([amplitudes, -amplitudes]) * level
    order = np.argsort(edges, kind="stable")
    edges, jumps = edges[order], jumps[order]
    b, dj = [edges[0]], [jumps[0]]
    for e, j in zip(edges[1:], jumps[1:], strict=True):
        if e - b[-1] < 1e-9:
            dj[-1] += j
        else:
            b.append(e)
            dj.append(j)
    b = np.array(b)
    values = np.maximum(np.cumsum(dj), 0.0)  # level after each breakpoint
    values[np.abs(values) < 1e-12 * level] = 0.0
    gap = np.min(np.diff(b)) if b.size > 1 else duration
    eps = min(ramp, 0.5 * gap)
    t, F = [0.0], [values[0]]
    for k in range(1, b.size):
        t += [b[k] - eps / 2, b[k] + eps / 2]
        F += [values[k - 1], values[k]]
    return ThrustProfile(np.array(t), np.array(F))


def classical_profiles(params: TowParams, line: TetherLine, delta_v: float, F_max: float,
                       *, modes: list[dict] | None = None, ramp: float = 0.2,
                       gravity: str = "paper") -> dict:
    """The burns of :data:`SHAPER_NAMES`, each of impulse ``M delta_v`` and peak
    ``<= F_max``, from the modes of the elastic tow at ``F = F_max``.

    Returns:
        ``{"profiles": {name: ThrustProfile}, "modes": the modes used,
        "longitudinal": the stretch mode, "swing": the lowest in-plane mode}``.
    """
    if modes is None:
        modes = burn_modes(params.replace(F=F_max), line, gravity=gravity)
    lon = [m for m in modes if m["label"] == "longitudinal"]
    swing = [m for m in modes if m["label"] == "in-plane"]
    if not lon or not swing:
        raise ValueError("the elastic tow needs a longitudinal and an in-plane mode.")
    lon, swing = lon[-1], swing[0]
    M = float(params.total_mass)
    tau0 = M * delta_v / F_max
    w, z = lon["omega"], lon["zeta"]
    one = (np.ones(1), np.zeros(1))
    shapers = {"step": one, "posicast": posicast(w), "zv": zv(w, z), "zvd": zvd(w, z),
               "zvd_multi": convolve(zvd(w, z), zvd(swing["omega"], swing["zeta"]))}
    profiles = {k: shaped_profile(*s, F_max, tau0, ramp) for k, s in shapers.items()}
    half_td = math.pi / (w * math.sqrt(1 - z * z))
    n = max(0, math.ceil((tau0 / 2 / half_td - 1) / 2))  # smallest odd multiple >= tau0/2
    delay = (2 * n + 1) * half_td
    profiles["bang_off_bang"] = shaped_profile([1.0, 1.0], [0.0, delay], F_max, tau0 / 2, ramp)
    return {"profiles": {k: profiles[k] for k in SHAPER_NAMES}, "modes": modes,
            "longitudinal": lon, "swing": swing}
