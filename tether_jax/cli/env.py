"""``tether-jax env``: gravity and atmosphere density at one Earth-fixed point.

- ``env gravity --ecef X Y Z [--model point|j2|egm96] [--degree N] [--json]`` prints
  ``{"acceleration": [ax, ay, az]}`` [m/s^2, ECEF axes, central term included], each model
  with its own GM and R (egm96: 3.986004415e14, 6378136.3 m; point/j2: 3.986004418e14,
  6378137 m, J2 = 1.08262668e-3).
- ``env density --ecef X Y Z --utc ISO8601 [--model gost|exponential|vallado]
  [--f107 F --f81 F --kp K | --ap A] [--rho0 KG_M3 --h0 M --scale-height M] [--json]``
  prints ``{"density": kg/m^3, "altitude": m}`` (geodetic, WGS-84).

Bad input (a point inside the Earth, a GOST height outside 120-1500 km, missing
exponential parameters, an unknown model) exits with code 2 and a one-line message.
"""

import argparse
import math
import sys

from ._common import CliError, check_range, emit_json, finite_float


def register(subparsers) -> None:
    """Add the ``env`` group (``gravity``, ``density``) to the top-level subparsers."""
    env = subparsers.add_parser("env", help="orbital environment: gravity, atmosphere density",
                                description=__doc__.splitlines()[0])
    sub = env.add_subparsers(dest="env_command", required=True, parser_class=type(env))

    g = sub.add_parser("gravity", help="gravitational acceleration at an ECEF point")
    _add_ecef(g)
    g.add_argument("--model", choices=("point", "j2", "egm96"), default="egm96",
                   help="gravity model (default egm96)")
    g.add_argument("--degree", type=int, default=None,
                   help="degree and order of the egm96 field, 0..8 (default 8)")
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.set_defaults(func=_gravity)

    d = sub.add_parser("density", help="atmosphere density at an ECEF point and UTC time")
    _add_ecef(d)
    d.add_argument("--utc", default=None,
                   help="ISO 8601 UTC time, e.g. 2000-03-20T12:00:00Z (required for gost)")
    d.add_argument("--model", choices=("gost", "exponential", "vallado"), default="gost",
                   help="density model (default gost)")
    d.add_argument("--f107", type=finite_float("--f107", 0.0, lo_open=True), default=None,
                   help="daily F10.7 [sfu] (gost; default 150)")
    d.add_argument("--f81", type=finite_float("--f81", 0.0, lo_open=True), default=None,
                   help="81-day mean F10.7 [sfu] (gost; default 150)")
    d.add_argument("--kp", type=finite_float("--kp", 0.0, 9.0), default=None,
                   help="daily planetary Kp, 0..9 (gost; default 8/3, i.e. Ap = 12)")
    d.add_argument("--ap", type=finite_float("--ap", 0.0, 400.0), default=None,
                   help="daily Ap [nT] instead of --kp (GOST Table A.1)")
    d.add_argument("--kp-3hour", action="store_true",
                   help="treat --kp as the 3-hour kp (GOST Table 11 coefficients)")
    d.add_argument("--rho0", type=finite_float("--rho0", 0.0), default=None,
                   help="reference density [kg/m^3] (exponential)")
    d.add_argument("--h0", type=finite_float("--h0"), default=None,
                   help="reference height above WGS-84 [m] (exponential)")
    d.add_argument("--scale-height", type=finite_float("--scale-height", 0.0, lo_open=True),
                   default=None, help="scale height [m] (exponential)")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=_density)


def _add_ecef(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ecef", nargs=3, type=finite_float("--ecef"), required=True,
                        metavar=("X", "Y", "Z"), help="Earth-fixed position [m]")


def _altitude(ecef: list[float]) -> float:
    import jax.numpy as jnp

    from tether_jax.environment import geodetic_altitude

    h = float(geodetic_altitude(jnp.asarray(ecef, dtype=float)))
    if not math.isfinite(h) or h < 0.0:
        raise CliError(f"--ecef must be above the WGS-84 ellipsoid; got geodetic altitude "
                       f"{h:.1f} m (inside the Earth)")
    return h


def _gravity(args: argparse.Namespace) -> int:
    import jax.numpy as jnp

    from tether_jax import environment as env

    _altitude(args.ecef)
    if args.degree is not None and args.model != "egm96":
        raise CliError(f"--degree applies only to --model egm96, got --model {args.model}")
    if args.model == "point":
        model = env.PointMassGravity()
    elif args.model == "j2":
        model = env.J2Gravity()
    else:
        degree = 8 if args.degree is None else args.degree
        if not 0 <= degree <= 8:
            raise CliError(f"--degree must be in [0, 8] for the built-in egm96 table; got {degree}")
        model = env.SphericalHarmonicGravity.from_field(env.egm96(), degree=degree)
    acc = [float(a) for a in model.acceleration(jnp.asarray(args.ecef, dtype=float))]
    if args.json:
        emit_json({"acceleration": acc})
    else:
        print(f"acceleration [m/s^2, ECEF]: {acc[0]:.12e} {acc[1]:.12e} {acc[2]:.12e}")
    return 0


def _warn_unused(args: argparse.Namespace, names: tuple[str, ...]) -> None:
    for name in names:
        if getattr(args, name.lstrip("-").replace("-", "_")) not in (None, False):
            sys.stderr.write(f"tether-jax: warning: {name} is not used by --model "
                             f"{args.model}\n")


def _density(args: argparse.Namespace) -> int:
    import jax.numpy as jnp

    from tether_jax import environment as env

    h = _altitude(args.ecef)
    if args.utc is None:
        if args.model == "gost":
            raise CliError("--utc is required with --model gost (the bulge needs the time)")
        t = 0.0
    else:
        try:
            t = env.utc_to_j2000_seconds(args.utc)
        except ValueError:
            raise CliError(f"--utc must be an ISO 8601 date-time, got {args.utc!r}") from None
    gost_flags = ("--f107", "--f81", "--kp", "--ap", "--kp-3hour")
    exp_flags = ("--rho0", "--h0", "--scale-height")
    if args.model == "gost":
        _warn_unused(args, exp_flags)
        lo, hi = env.GOST_MIN_HEIGHT, env.GOST_MAX_HEIGHT
        if not lo <= h <= hi:
            raise CliError(f"--ecef: geodetic altitude {h / 1e3:.3f} km is outside the GOST "
                           f"R 25645.166-2004 range [{lo / 1e3:.0f}, {hi / 1e3:.0f}] km")
        if args.kp is not None and args.ap is not None:
            raise CliError("--kp and --ap are alternatives: give one of them")
        f107 = 150.0 if args.f107 is None else args.f107
        f81 = 150.0 if args.f81 is None else args.f81
        kp = float(env.ap_to_kp(args.ap)) if args.ap is not None else (
            8.0 / 3.0 if args.kp is None else args.kp)
        check_range("--kp", kp, 0.0, 9.0)
        model = env.GOSTAtmosphere(f107=f107, f81=f81, kp=kp, kp_3hour=args.kp_3hour)
    elif args.model == "exponential":
        _warn_unused(args, gost_flags)
        for flag in exp_flags:
            if getattr(args, flag.lstrip("-").replace("-", "_")) is None:
                raise CliError(f"{flag} is required with --model exponential")
        model = env.ExponentialAtmosphere(rho0=args.rho0, h0=args.h0,
                                          scale_height=args.scale_height)
    else:
        _warn_unused(args, gost_flags + exp_flags)
        model = env.vallado_atmosphere()
    rho = float(model.density(jnp.asarray(args.ecef, dtype=float), jnp.asarray(t)))
    if args.json:
        emit_json({"density": rho, "altitude": h})
    else:
        print(f"density: {rho:.6e} kg/m^3 at geodetic altitude {h:.3f} m")
    return 0
