"""``tether-jax tow simulate | frequencies --model spatial``: options, validation, output."""

import argparse
import csv
import os
import sys

from ._common import CliError, check_range, emit_json, finite_float

# --params keys / --KEY overrides of the tether line (spatial model only)
LINE_KEYS = ("EA", "tether_damping", "tether_mass", "beads", "collision_radius")


def add_spatial_args(p: argparse.ArgumentParser, simulate: bool) -> None:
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


def check_planar(args) -> None:
    """Refuse spatial-only options with a planar model."""
    for k in _SPATIAL_ONLY + tuple(f"line_{k}" for k in LINE_KEYS):
        if getattr(args, k, None) is not None:
            name = k.removeprefix("line_").replace("_", "-")
            raise CliError(f"--{name} applies only to --model spatial (got --model {args.model})")


def line_from(args, file_values: dict):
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


def frequencies(args, p, file_values) -> int:
    import numpy as np

    from ..tow.spatial import spatial_frequencies

    line = line_from(args, file_values)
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


def simulate(args, p, file_values) -> int:
    import numpy as np

    from ..tow.spatial import simulate_spatial

    line = line_from(args, file_values)
    tether, gravity = args.tether or "rigid", args.gravity or "paper"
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
        "max_tension": float(res.max_tension),
        "max_tension_time": float(res.max_tension_time),
        "min_tug_debris_distance": float(res.min_distance),
        "min_tug_debris_distance_time": float(res.min_distance_time),
        "collision": bool(res.collision),
        "constraint_drift": float(res.constraint_drift),
        "num_steps": int(res.num_steps),
    }
    if args.out:
        os.makedirs(args.out, exist_ok=True)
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
