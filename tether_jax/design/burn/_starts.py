"""Start designs of the free burn profile: a trapezoid and ramp families built from the
longitudinal period (:func:`start_candidates`, :func:`cap_phase_ramps`)."""

import math

import numpy as np

from ._scenario import BurnScenario


def free_start(knots: int) -> np.ndarray:
    """Start design: a trapezoid (half thrust, then full, ramped down), equal segments."""
    s = np.ones(knots) * 0.9
    s[0] = 0.5
    return np.concatenate([s, np.ones(knots)])


def start_candidates(scenario: BurnScenario, knots: int, period: float,
                     max_burn_time: float | None = None) -> dict:
    """Start designs of the free profile, strictly inside :func:`free_box`:

    - ``trapezoid``: :func:`free_start`;
    - every ramp below starts at ``F_thr + 0.02 F_max`` (just inside the floor of
      :func:`free_box`);
    - ``period_ramps``: ramp up over one longitudinal ``period`` [s], hold ``0.98
      F_max``, ramp down over one period (a ramp one period long is the step convolved
      with a box that cancels the mode: no residual ringing in linear theory, and unlike
      ZV / Posicast no step down while thrusting);
    - ``slow_ramp_down``: the same with the ramp down over three periods;
    - ``full_thrust``: ``0.98 F_max`` throughout, the shortest ramp down (the shortest
      burns);
    - ``half_level_ramps``, ``quarter_level_ramps``: ``period_ramps`` at half and a
      quarter of that thrust (longer burns of the same impulse);
    - ``filling_ramps``: ``period_ramps`` at the thrust whose burn lasts ``0.97
      max_burn_time`` [s] (default the scenario's; at most ``0.98 F_max``): the longest
      burn of the family that fits the cap;
    - ``phase_ramps_n`` (``n = 1, 2, 4``, those whose impulse leaves a hold and whose
      segment ratios fit :func:`free_box`): ramp up over
      one period to ``F_top = n F_thr / 0.75``, hold, ramp down to 0 over ``n`` periods.
      A linear ramp down from a kink at rest, lasting whole periods, leaves the tension
      at ``(F - (r / omega) sin(omega (T - t))) (M - m1) / M`` (undamped linear theory;
      ``r`` its rate, ``T`` its end): below ``T_min`` where ``F = F_thr`` unless the
      threshold is crossed between half a period and a period before the end (mod one
      period). These ramps cross it 0.75 period before the end, so the tension
      constraint holds on their ramp down; the one-period ramps above cross it too late
      unless their top is below ``2 F_thr``.

    Segment ratios are scaled to their geometric centre and clipped to ``[0.2, 5]``
    (beyond a ratio of 25 the burn differs from the intended ramps but keeps ``delta_v``).
    """
    hi, lo = 0.98, float(scenario.thrust_threshold / scenario.F_max) + 0.02
    out = {"trapezoid": free_start(knots)}
    area = float(scenario.impulse) / float(scenario.F_max)  # [s] at full thrust

    def ramps(up, down, level=1.0, exact=False):  # hold from the impulse: area = ramps + hold
        top = hi * level
        hold = (area - 0.5 * (lo + top) * up - 0.5 * top * down) / top
        hold = max(hold, 0.2 * (up + down))
        inner = knots - 2
        s = np.full(knots, top)
        s[0] = lo
        if inner:
            u = np.concatenate([[up], np.full(inner, hold / inner), [down]])
        else:  # two knots: (F0, F1, 0) -- ramp up, ramp down
            u = np.array([up, down])
        u = u / math.sqrt(u.min() * u.max())
        if exact and u.max() > 5.0 - 1e-3:
            return None  # the box's ratio bound would change the ramps' shape
        return np.concatenate([s, np.clip(u, 0.2 + 1e-3, 5.0 - 1e-3)])

    out["period_ramps"] = ramps(period, period)
    out["slow_ramp_down"] = ramps(period, 3 * period)
    u = np.ones(knots)
    u[-1] = 0.2 + 1e-3
    u = np.clip(u / np.mean(u), 0.2 + 1e-3, 5.0 - 1e-3)
    out["full_thrust"] = np.concatenate([np.full(knots, hi), u])
    out["half_level_ramps"] = ramps(period, period, 0.5)
    out["quarter_level_ramps"] = ramps(period, period, 0.25)
    # the burn up + hold + down = T lasts T when top (T - period) = area - lo period / 2
    T = 0.97 * float(scenario.max_burn_time if max_burn_time is None else max_burn_time)
    top = (area - 0.5 * lo * period) / max(T - period, 1e-9) if T > 2 * period else hi
    out["filling_ramps"] = ramps(period, period, min(top, hi) / hi)
    thr = float(scenario.thrust_threshold)
    for n in (1, 2, 4):
        top = n * thr / 0.75 / float(scenario.F_max)  # fraction of F_max
        if top > hi:
            continue
        spent = 0.5 * (lo + top) * period + 0.5 * top * n * period  # ramps' area [s F_max]
        x = ramps(period, n * period, top / hi, exact=True) if spent < area else None
        if x is not None:  # a hold remains and the segment ratios fit the box
            out[f"phase_ramps_{n}"] = x
    return out


def cap_phase_ramps(scenario: BurnScenario, knots: int, period: float,
                    max_burn_time: float) -> np.ndarray | None:
    """The ``phase_ramps_n`` start of :func:`start_candidates` stretched to fill a burn-time
    cap: the burn ends at ``0.97 max_burn_time`` [s]; ramp up over one longitudinal
    ``period`` [s] from ``F_thr + 0.02 F_max``, hold, ramp down to 0 over ``n`` whole
    periods, the top thrust ``F_top`` fixed by the impulse (not ``n F_thr / 0.75``). The
    threshold is then crossed ``n period F_thr / F_top`` before the end; ``n`` is the one
    whose crossing, modulo one period, is nearest 0.75 period before the end, among those
    between half a period and a period (where the ramp's own oscillation holds the tension
    up, :func:`start_candidates`) whose top is at most ``0.98 F_max`` and whose segment
    ratios fit :func:`free_box`.

    Returns:
        the design ``x`` of :func:`free_profile`, or ``None`` when no ``n`` qualifies
        (e.g. caps shorter than about 60 s with ``delta_v`` 0.05 m/s, F_max 10 N) or
        ``knots < 3`` (no hold).
    """
    if knots < 3:
        return None
    hi, F_max = 0.98, float(scenario.F_max)
    thr = float(scenario.thrust_threshold) / F_max
    lo, area = thr + 0.02, float(scenario.impulse) / F_max  # area [s] at full thrust
    T = 0.97 * float(max_burn_time)
    best, best_score = None, math.inf
    n = 1
    while (hold := T - (1 + n) * period) > 0:
        top = (area - 0.5 * lo * period) / (T - 0.5 * (1 + n) * period)  # fraction of F_max
        phase = (n * thr / top) % 1.0  # crossing before the end [periods], mod one period
        u = np.concatenate([[period], np.full(knots - 2, hold / (knots - 2)), [n * period]])
        if lo < top <= hi and 0.5 <= phase <= 1.0 and u.max() / u.min() < 25.0 * (1 - 1e-3) ** 2:
            if abs(phase - 0.75) < best_score:
                s = np.full(knots, top)
                s[0] = lo
                best = np.concatenate([s, u / math.sqrt(u.min() * u.max())])
                best_score = abs(phase - 0.75)
        n += 1
    return best
