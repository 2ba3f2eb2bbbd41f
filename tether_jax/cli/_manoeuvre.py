"""``tether-jax optimise burn`` (= ``optimise tow --manoeuvre burn``): the burn of the
spatial elastic tow against classical input shaping (:mod:`tether_jax.design.burn`); its
own options and its handler, the options every target takes come from ``optimise``."""

from ._common import CliError, check_size, emit_json, finite_float, progress_callback

DESCRIPTION = """Design the burn of the spatial elastic tow against classical input shaping.

The tow delivers --delta-v within --max-thrust and coasts; the step, Posicast, ZV, ZVD,
multi-mode ZVD and bang-off-bang burns (from the model's own frequencies) and a
gradient-designed free profile (--steps Adam steps, then a BFGS polish and at most
--grid-restarts K polish restarts from a lower neighbour of the star grid; --robust K:
also over K fuel masses and fills) are each re-simulated and reported with the `tow
simulate` arguments that reproduce them. `optimise tow --manoeuvre burn ...` is the same
command."""


def add_args(p) -> None:
    """The options of the burn only (``optimise`` adds the ones every target takes)."""
    p.add_argument("--delta-v", type=finite_float("--delta-v", 0.0, lo_open=True),
                   required=True, metavar="M_S", help="velocity change [m/s] (required)")
    p.add_argument("--compare-shapers", action="store_true",
                   help="report the classical shapers too (always computed: the longest "
                        "fixes the burn-time cap)")
    p.add_argument("--max-thrust", type=finite_float("--max-thrust", 0.0, lo_open=True),
                   default=None, metavar="N", help="F_max [N] (default 10)")
    p.add_argument("--knots", type=int, default=None,
                   help="thrust knots of the free profile (default 4)")
    p.add_argument("--coast-horizon", type=finite_float("--coast-horizon", 0.0, lo_open=True),
                   default=None, metavar="S",
                   help="length of the coast window, which starts 10 s after each "
                        "profile's burn end [s] (default 100)")
    p.add_argument("--alpha0", type=finite_float("--alpha0", -1.0, 1.0, lo_open=True),
                   default=None, metavar="RAD",
                   help="in-plane attitude of the straight tow (default 0.05)")
    p.add_argument("--beta0", type=finite_float("--beta0", -1.0, 1.0, lo_open=True),
                   default=None, metavar="RAD", help="out-of-plane attitude (default 0)")
    p.add_argument("--min-distance", type=finite_float("--min-distance", 0.0, lo_open=True),
                   default=None, metavar="M",
                   help="coast tug-debris distance floor [m] (default 50)")


def add_restart_args(p) -> None:
    """``--grid-restarts`` of the burn."""
    p.add_argument("--grid-restarts", type=int, default=None, metavar="K",
                   help="restart the BFGS polish from a lower neighbour of the star grid, "
                        "at most K times (default 3, at most 10)")


def run(args) -> int:
    """Handler of ``tether-jax optimise burn`` (= ``optimise tow --manoeuvre burn``)."""
    if args.robust < 0 or args.robust == 1:
        raise CliError(f"--robust must be 0 (nominal) or >= 2 fuel members, got {args.robust}")
    knots = 4 if args.knots is None else args.knots
    if knots < 2 or knots > 30:
        raise CliError(f"--knots must be in [2, 30], got {knots}")
    steps = 60 if args.steps is None else args.steps
    restarts = 3 if args.grid_restarts is None else args.grid_restarts
    if not 0 <= restarts <= 10:
        raise CliError(f"--grid-restarts must be in [0, 10], got {restarts}")
    check_size("--steps", steps, 1, lambda k: 4096 * k)
    check_size("--robust", max(args.robust, 1), 1, lambda m: 2**24 * m)

    from ..design import burn as mn

    F_max = 10.0 if args.max_thrust is None else args.max_thrust
    kw = {"min_tension": 0.5 if args.min_tension is None else args.min_tension,
          "min_distance": 50.0 if args.min_distance is None else args.min_distance,
          "alpha0": 0.05 if args.alpha0 is None else args.alpha0,
          "beta0": 0.0 if args.beta0 is None else args.beta0}
    try:
        scenario, classical = mn.burn_setup(
            args.delta_v, F_max=F_max,
            coast_horizon=100.0 if args.coast_horizon is None else args.coast_horizon, **kw)
    except ValueError as e:  # e.g. a thrusting threshold T_min M / (M - m1) above F_max
        raise CliError(f"optimise burn: {e}") from None
    check_size("--delta-v (coast window length)", scenario.n_out, 3, lambda k: 2048 * k)
    callback, close = progress_callback(args, steps, "optimise burn")
    rep = mn.burn_report(scenario, classical, knots=knots, steps=steps,
                         learning_rate=args.learning_rate or 0.05, robust=args.robust,
                         seed=args.seed, check=not args.no_check, restarts=restarts,
                         callback=callback)
    close()
    if not args.compare_shapers:
        rep.pop("shapers")
    if args.json:
        emit_json(rep)
    else:
        rows = rep.get("shapers", []) + [rep["optimum"]] + [rep[k] for k in ("robust",)
                                                              if k in rep]
        for e in rows:
            print(f"{e['name']:>14}: objective {e['objective']:.4g}, closing speed "
                  f"{e['closing_speed']:.4g} m/s, min tension {e['min_tension']:.4g} N, "
                  f"min distance {e['min_tug_debris_distance']:.5g} m, burn {e['burn_time']:.1f} s")
    ok = rep["optimum"]["success"] and rep["optimum"]["feasible"]
    return 0 if ok else 1
