"""``tether-jax tow equilibria | frequencies | simulate``; ``--model spatial`` (the
spatial tow of :mod:`tether_jax.tow.spatial`) takes the tether line's options too."""

import argparse
import csv
import os
import sys

from ._common import (
    CliError,
    check_range,
    check_size,
    emit_json,
    finite_float,
    load_json_object,
    prepare_out,
)

_TOW_KEYS = ("m1", "m2", "m3", "x1", "x3", "l1", "l3", "Jx", "Jy", "Jz", "F", "orbit_radius", "mu")
# --params keys / --KEY overrides of the tether line (spatial model only)
LINE_KEYS = ("EA", "tether_damping", "tether_mass", "beads", "collision_radius")


def _add_param_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--params",
        metavar="FILE.json",
        help=f"JSON object with any of the keys {', '.join(_TOW_KEYS)} (SI units)",
    )
    for k in _TOW_KEYS:
        p.add_argument(
            f"--{k.replace('_', '-')}",
            dest=f"p_{k}",
            metavar="VALUE",
            type=finite_float(f"--{k.replace('_', '-')}"),
            help=f"override {k}",
        )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _params(args):
    from ..tow import PARAM_BOUNDS, TowParams

    values: dict[str, float] = {}
    if args.params:
        data = load_json_object(args.params)
        allowed = _TOW_KEYS + (LINE_KEYS if getattr(args, "model", None) == "spatial" else ())
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            raise CliError(
                f"--params: unknown key {unknown[0]!r}; allowed keys: {', '.join(allowed)}"
            )
        for k, v in data.items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise CliError(f"--params: {k} must be a number, got {v!r}")
            values[k] = float(v)
    # the spatial model's tether keys go to _line_from
    args.line_file_values = {k: values.pop(k) for k in LINE_KEYS if k in values}
    for k in _TOW_KEYS:
        v = getattr(args, f"p_{k}")
        if v is not None:
            values[k] = v
    for k, v in values.items():
        lo, lo_open, hi, what = PARAM_BOUNDS[k]
        check_range(f"{k} ({what})", v, lo, hi, lo_open=lo_open)
    return TowParams(**values)


def _equilibria(args) -> int:
    from ..tow.planar import critical_length, equilibria

    p = _params(args)
    out = {"model": args.model, "critical_length": float(critical_length(p, args.model))}
    out |= equilibria(p, args.model)
    if args.json:
        emit_json(out)
    else:
        print(f"critical tether length l1* = {out['critical_length']:.6g} m ({args.model} model)")
        for key in ("equilibria", "other_equilibria"):
            print(f"{key}:")
            for e in out[key]:
                print(
                    f"  theta={e['theta']:+.9f}  alpha={e['alpha']:+.9f}  phi={e['phi']:+.9f}  "
                    f"{'stable' if e['stable'] else 'unstable'}"
                )
    return 0


def _frequencies(args) -> int:
    import numpy as np

    from ..tow.planar import linearise, omega_squared

    p = _params(args)
    if args.model == "spatial":
        return _spatial_frequencies(args, p, args.line_file_values)
    _check_planar(args)
    lin = linearise(p, (0.0, 0.0, 0.0), args.model)
    w2 = np.asarray(omega_squared(p, args.model))
    out = {
        "model": args.model,
        "A": lin.A,
        "B": lin.B,
        "G": lin.G,
        "omega_squared": w2,
        "frequencies_rad_s": [float(np.sqrt(w)) if w >= 0 else None for w in w2],
        "stable": bool(np.all(w2 > 0)),
    }
    if args.json:
        emit_json(out)
    else:
        np.set_printoptions(precision=6, linewidth=120)
        print(f"A [kg m^2] =\n{np.asarray(lin.A)}\nB [N m] =\n{np.asarray(lin.B)}")
        print(f"omega^2 [rad^2/s^2] = {w2}")
    return 0


def _thrust_profile(args):
    """The ``--thrust-profile`` file as a :class:`~tether_jax.tow.ThrustProfile`
    (``None`` without one); it replaces the constant thrust, so ``--F`` or ``F`` in
    ``--params`` with it is an error."""
    if args.thrust_profile is None:
        return None
    from ..tow import ThrustProfile

    if args.p_F is not None or (args.params and "F" in load_json_object(args.params)):
        raise CliError("--thrust-profile replaces the constant thrust: give it without --F "
                       "(and without F in --params)")
    data = load_json_object(args.thrust_profile, "--thrust-profile")
    try:
        profile = ThrustProfile.from_json(data, name="--thrust-profile")
    except ValueError as e:
        raise CliError(str(e)) from None
    if args.model == "linear":
        raise CliError("--thrust-profile: --model linear is linearised about a constant "
                       "thrust; use paper, exact, orbit or spatial")
    return profile


def _simulate(args) -> int:
    import numpy as np

    from ..tow.planar import simulate

    p = _params(args)
    check_range("--t-end", args.t_end, 0.0, None, lo_open=True)
    # per output time: states, angles, rates, tension, energy on the device and the host,
    # and their CSV/JSON text (about 2 KiB, an upper estimate)
    check_size("--n-out", args.n_out, 2, lambda k: 2048 * k)
    for name in ("rtol", "atol"):
        check_range(f"--{name}", getattr(args, name), 0.0, 1.0, lo_open=True)
    args.thrust_profile_obj = _thrust_profile(args)
    if args.model == "spatial":
        _line_from(args, args.line_file_values)  # bad tether values: exit 2 before --out
        prepare_out(args.out)
        return _spatial_simulate(args, p, args.line_file_values)
    _check_planar(args)
    prepare_out(args.out)  # before the run: a bad --out ends it at once
    angles0 = [args.theta0, args.alpha0, args.phi0]
    rates0 = [args.theta_dot0, args.alpha_dot0, args.phi_dot0]
    res = simulate(
        p,
        angles0,
        rates0,
        t_end=args.t_end,
        n_out=args.n_out,
        model=args.model,
        rtol=args.rtol,
        atol=args.atol,
        throw=False,
        progress=args.progress,
        thrust_profile=args.thrust_profile_obj,
    )
    success = bool(res.success)
    out = {
        "t": res.ts,
        "theta": res.q[:, 0],
        "alpha": res.q[:, 1],
        "phi": res.q[:, 2],
        "tension": res.tension,
        "model": args.model,
        "success": success,
        "min_tension": float(res.min_tension),
        "slack": bool(res.slack),
        "num_steps": int(res.num_steps),
    }
    if args.model == "orbit":
        out["radius"] = res.radius
    if args.out:  # created (or refused) before the run
        path = os.path.join(args.out, f"tow_{args.model}.csv")
        cols = ["t", "theta", "alpha", "phi", "tension"]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([f"{c}" for c in cols])
            w.writerows(np.column_stack([np.asarray(out[c]) for c in cols]).tolist())
        from ..tow.plotting import plot_tow

        fig, _ = plot_tow(
            res, title=f"{args.model} model, l1={float(p.l1):g} m, F={float(p.F):g} N"
        )
        fig.savefig(os.path.join(args.out, f"tow_{args.model}.png"), dpi=120)
        out["files"] = [path, os.path.join(args.out, f"tow_{args.model}.png")]
    if args.json:
        emit_json(out)
    else:
        print(
            f"{args.model} model: {'ok' if success else 'FAILED'}, {int(res.num_steps)} steps, "
            f"min tension {out['min_tension']:.6g} N{' (SLACK)' if out['slack'] else ''}"
        )
        for k in range(len(np.asarray(res.ts))):
            print(
                f"t={float(res.ts[k]):10.3f}  theta={float(res.q[k, 0]):+.6f}  "
                f"alpha={float(res.q[k, 1]):+.6f}  phi={float(res.q[k, 2]):+.6f}  "
                f"T={float(res.tension[k]):.6f}"
            )
    if out["slack"]:
        sys.stderr.write(
            f"tether-jax: warning: the tether goes slack (min tension "
            f"{out['min_tension']:.6g} N <= 0)\n"
        )
    if not success:
        sys.stderr.write(
            "tether-jax: error: the solver did not reach --t-end "
            "(step budget or step-size failure)\n"
        )
        return 1
    return 0


# --- the spatial model (--model spatial)

def _add_spatial_args(p: argparse.ArgumentParser, simulate: bool) -> None:
    """The spatial model's options (defaults ``None``: only ``--model spatial`` takes them)."""
    for k in LINE_KEYS:
        p.add_argument(
            f"--{k.replace('_', '-')}",
            dest=f"line_{k}",
            metavar="VALUE",
            type=finite_float(f"--{k.replace('_', '-')}"),
            help=f"spatial model: override {k}",
        )
    p.add_argument("--tether", choices=["rigid", "elastic", "beads"], default=None,
                   help="spatial model: tether (default rigid)")
    p.add_argument("--gravity", choices=["paper", "exact"], default=None,
                   help="spatial model: gravity (default paper)")
    if simulate:
        for name, meta in (("beta0", "RAD"), ("beta-dot0", "RAD_S"), ("chi0", "RAD"),
                           ("stretch0", "M")):
            p.add_argument(f"--{name}", dest=name.replace("-", "_"), default=None,
                           type=finite_float(f"--{name}"), metavar=meta,
                           help="spatial model: initial condition")
        p.add_argument("--thrust-along-tether", action="store_true", default=None,
                       help="spatial model: thrust along the tether instead of +x0")


_SPATIAL_ONLY = ("tether", "gravity", "beta0", "beta_dot0", "chi0", "stretch0",
                 "thrust_along_tether")


def _check_planar(args) -> None:
    """Refuse spatial-only options with a planar model."""
    for k in _SPATIAL_ONLY + tuple(f"line_{k}" for k in LINE_KEYS):
        if getattr(args, k, None) is not None:
            name = k.removeprefix("line_").replace("_", "-")
            raise CliError(f"--{name} applies only to --model spatial (got --model {args.model})")


def _line_from(args, file_values: dict):
    """:class:`TetherLine` from ``--params`` values and ``--KEY`` overrides (exit 2 on
    a bad value, naming the parameter)."""
    from ..tow.spatial import LINE_BOUNDS, TetherLine

    values = dict(file_values)
    for k in LINE_KEYS:
        v = getattr(args, f"line_{k}", None)
        if v is not None:
            values[k] = v
    for k, v in values.items():
        if k == "beads":
            if v != int(v) or v < 1:
                raise CliError(f"beads (number of tether beads) must be an integer >= 1; got {v:g}")
            values[k] = int(v)
            continue
        lo, lo_open, what = LINE_BOUNDS[k]
        check_range(f"{k} ({what})", v, lo, None, lo_open=lo_open)
    tether = args.tether or "rigid"
    if tether == "beads" and values.get("tether_mass", 1.0) <= 0:
        raise CliError("tether_mass (tether mass [kg]) must be > 0 with --tether beads")
    return TetherLine(**values)


def _spatial_frequencies(args, p, file_values) -> int:
    import numpy as np

    from ..tow.spatial import spatial_frequencies

    line = _line_from(args, file_values)
    tether, gravity = args.tether or "rigid", args.gravity or "paper"
    r = spatial_frequencies(p, line, tether, gravity)
    w2 = r["omega_squared"]
    out = {
        "model": "spatial",
        "tether": tether,
        "gravity": gravity,
        "omega_squared": w2,
        "modes": r["modes"],
        "frequencies_rad_s": [float(np.sqrt(w)) if w >= 0 else None for w in w2],
        "stable": bool(np.all(w2 > -1e-12 * np.max(np.abs(w2)))),
        "equilibrium_residual": r["equilibrium_residual"],
    }
    if args.json:
        emit_json(out)
    else:
        print(f"spatial model ({tether} tether, {gravity} gravity): omega^2 [rad^2/s^2], mode")
        for w, lab in zip(w2, r["modes"], strict=True):
            print(f"  {w:+.9e}  {lab}")
    return 0


def _spatial_simulate(args, p, file_values) -> int:
    import numpy as np

    from ..tow.spatial import simulate_spatial

    line = _line_from(args, file_values)
    tether, gravity = args.tether or "rigid", args.gravity or "paper"
    if tether == "beads":  # the dense KKT system of 3 beads + 16 rows, a few copies live
        kkt = lambda k: 8 * (4 * (3 * k + 16) ** 2 + 2 * args.n_out * (3 * k + 16))
        check_size("--beads", int(line.beads), 1, kkt)
        m = 3 * int(line.beads) + 16
        if m**3 > 1e8:  # an elimination of 1e8 flops per field evaluation: seconds a step
            sys.stderr.write(
                f"tether-jax: warning: --beads {int(line.beads)}: every field evaluation "
                f"eliminates a dense {m} x {m} KKT system (~{2 * m**3 / 3:.2g} flops; 13 "
                "per step): expect a long compile and run\n")
    angles0 = [args.theta0, args.alpha0, args.phi0, args.beta0 or 0.0, args.chi0 or 0.0]
    rates0 = [args.theta_dot0, args.alpha_dot0, args.phi_dot0, args.beta_dot0 or 0.0]
    res = simulate_spatial(
        p, angles0, rates0, line=line, tether=tether, gravity=gravity,
        thrust_along_tether=bool(args.thrust_along_tether), stretch0=args.stretch0,
        t_end=args.t_end, n_out=args.n_out, rtol=args.rtol, atol=args.atol,
        thrust_profile=getattr(args, "thrust_profile_obj", None),
    )
    success = bool(res.success)
    n = int(res.num_segments)
    starts, ends = np.asarray(res.segment_start)[:n], np.asarray(res.segment_end)[:n]
    taut, peaks = np.asarray(res.segment_taut)[:n], np.asarray(res.segment_max_tension)[:n]
    slack_intervals = [[float(a), float(b)] for a, b, k in zip(starts, ends, taut, strict=True)
                       if not k]
    snaps = [{"time": float(a), "max_tension": float(T)}
             for i, (a, T, k) in enumerate(zip(starts, peaks, taut, strict=True))
             if k and i > 0 and not taut[i - 1]]
    slack_time = float(res.slack_time)
    out = {
        "t": res.ts,
        "theta": res.angles[:, 0],
        "alpha": res.angles[:, 1],
        "phi": res.angles[:, 2],
        "beta": res.angles[:, 3],
        "chi": res.angles[:, 4],
        "tension": res.tension,
        "tug_debris_distance": res.tug_debris_distance,
        "jacobi": res.jacobi,
        "model": "spatial",
        "tether": tether,
        "gravity": gravity,
        "success": success,
        "slack": bool(res.slack),
        "slack_time": slack_time if np.isfinite(slack_time) else None,
        "slack_intervals": slack_intervals,
        "snaps": snaps,
        "min_tension": float(np.min(np.asarray(res.tension))),
        # located on the continuous solution (0 where slack; rigid: signed, as `tension`)
        "min_tension_located": (float(res.min_tension_thrusting) if tether == "rigid"
                                else max(float(res.min_tension_thrusting), 0.0)),
        "min_tension_located_time": float(res.min_tension_thrusting_time),
        "max_tension": float(res.max_tension),
        "max_tension_time": float(res.max_tension_time),
        "min_tug_debris_distance": float(res.min_distance),
        "min_tug_debris_distance_time": float(res.min_distance_time),
        "collision": bool(res.collision),
        "constraint_drift": float(res.constraint_drift),
        "num_steps": int(res.num_steps),
    }
    if args.out:  # created (or refused) before the run
        path = os.path.join(args.out, "tow_spatial.csv")
        cols = ["t", "theta", "alpha", "phi", "beta", "chi", "tension", "tug_debris_distance",
                "jacobi"]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            w.writerows(np.column_stack([np.asarray(out[c]) for c in cols]).tolist())
        out["files"] = [path]
    if args.json:
        emit_json(out)
    else:
        print(
            f"spatial model ({tether} tether, {gravity} gravity): "
            f"{'ok' if success else 'FAILED'}, {out['num_steps']} steps, max tension "
            f"{out['max_tension']:.6g} N, min distance {out['min_tug_debris_distance']:.6g} m"
            f"{' (SLACK)' if out['slack'] else ''}{' (COLLISION)' if out['collision'] else ''}"
        )
        for k in range(len(np.asarray(res.ts))):
            a = np.asarray(res.angles[k])
            print(f"t={float(res.ts[k]):10.3f}  theta={a[0]:+.6f}  alpha={a[1]:+.6f}  "
                  f"phi={a[2]:+.6f}  beta={a[3]:+.6f}  T={float(res.tension[k]):.6f}")
    if out["slack"]:
        sys.stderr.write(
            f"tether-jax: warning: the tether goes slack (first at t = {slack_time:.6g} s, "
            f"{len(slack_intervals)} slack interval(s))\n"
        )
    if out["collision"]:
        sys.stderr.write(
            f"tether-jax: warning: the tug comes within the collision radius (min distance "
            f"{out['min_tug_debris_distance']:.6g} m)\n"
        )
    if not success:
        sys.stderr.write("tether-jax: error: the solver did not reach --t-end "
                         "(step or segment budget, or step-size failure)\n")
        return 1
    return 0


def register(sub) -> None:
    tow = sub.add_parser("tow", help="slosh tow: equilibria, frequencies, simulation")
    tsub = tow.add_subparsers(dest="tow_command", required=True, parser_class=type(tow))
    e = tsub.add_parser("equilibria", help="all stationary solutions and the critical length")
    _add_param_args(e)
    e.add_argument("--model", choices=["paper", "exact"], default="paper")
    e.set_defaults(func=_equilibria)
    f = tsub.add_parser("frequencies", help="linearisation about theta=alpha=phi=0")
    _add_param_args(f)
    f.add_argument("--model", choices=["paper", "exact", "spatial"], default="paper")
    _add_spatial_args(f, simulate=False)
    f.set_defaults(func=_frequencies)
    s = tsub.add_parser("simulate", help="integrate from initial angles")
    _add_param_args(s)
    for name in ("theta0", "alpha0", "phi0"):
        s.add_argument(f"--{name}", type=finite_float(f"--{name}"), default=0.0, metavar="RAD")
    for name in ("theta", "alpha", "phi"):
        s.add_argument(
            f"--{name}-dot0",
            dest=f"{name}_dot0",
            type=finite_float(f"--{name}-dot0"),
            default=0.0,
            metavar="RAD_S",
        )
    s.add_argument("--t-end", type=finite_float("--t-end"), default=3000.0, metavar="S")
    s.add_argument("--n-out", type=int, default=301, metavar="K")
    s.add_argument(
        "--model", choices=["paper", "exact", "orbit", "linear", "spatial"], default="paper"
    )
    _add_spatial_args(s, simulate=True)
    s.add_argument("--rtol", type=finite_float("--rtol"), default=1e-11)
    s.add_argument("--atol", type=finite_float("--atol"), default=1e-12)
    s.add_argument(
        "--thrust-profile",
        metavar="FILE.json",
        help='thrust F(t) instead of --F: {"t": [s, strictly increasing from >= 0], '
        '"F": [N, >= 0]}, linear between knots, the last value held (not --model linear)',
    )
    s.add_argument("--out", metavar="DIR", help="also write CSV data and a PNG figure here")
    s.add_argument("--progress", action="store_true", help="show the solver's progress meter")
    s.set_defaults(func=_simulate)
