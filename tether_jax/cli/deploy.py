"""``tether-jax deploy`` and ``tether-jax deployed``: the massive-tether model (Sazonov 2006).

``deploy --scenario 1|2|family`` runs a deployment (``--n-max 2``: the two-body model of
Sec. 3; larger: bead insertion of Sec. 5); ``deployed --n N`` flies the deployed chain of
Sec. 4 (radial start, fixed lengths). ``--params FILE.json`` overrides system and law
values (SI units, degrees as named); an unknown key is an error (exit 2).
"""

import argparse
import dataclasses
import json
import math
import os

from ._common import (
    CliError,
    chain_bytes,
    check_range,
    check_size,
    emit_json,
    finite_float,
    load_json_object,
    prepare_out,
    show_progress,
)

SYSTEM_KEYS = (
    "satellite_mass",
    "capsule_mass",
    "tether_length",
    "tether_mass",
    "tether_diameter",
    "c_satellite",
    "c_capsule",
    "c_capsule_initial",
    "c_capsule_switch_length",
)
LAW_KEYS = ("v0", "v1", "w0", "w1", "l0", "l2", "l4", "T0", "family_v0", "v0_scenario2")
OTHER_KEYS = (
    "alpha_deg",
    "lambda",
    "perigee_height",
    "apogee_height",
    "inclination_deg",
    "raan_deg",
    "arg_perigee_deg",
    "epoch_utc",
)
PARAM_KEYS = SYSTEM_KEYS + LAW_KEYS + OTHER_KEYS


def _env_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--gravity",
        choices=("point", "j2", "egm96"),
        default="j2",
        help="gravity model (default j2; egm96 = degree/order 8 as the paper)",
    )
    p.add_argument(
        "--mu",
        type=finite_float("--mu", 0.0, lo_open=True),
        default=None,
        help="gravitational parameter [m^3/s^2]",
    )
    p.add_argument(
        "--earth-radius",
        type=finite_float("--earth-radius", 0.0, lo_open=True),
        default=None,
        help="reference radius [m]",
    )
    p.add_argument("--j2", type=finite_float("--j2"), default=None, help="J2 [-]")
    p.add_argument(
        "--atmosphere",
        choices=("none", "exponential", "gost"),
        default="exponential",
        help="atmosphere (default exponential)",
    )
    p.add_argument(
        "--rho0",
        type=finite_float("--rho0", 0.0),
        default=7.248e-11,
        help="exponential: density at h0 [kg/m^3] (default 7.248e-11)",
    )
    p.add_argument(
        "--h0",
        type=finite_float("--h0"),
        default=250e3,
        help="exponential: reference height above WGS-84 [m] (default 250e3)",
    )
    p.add_argument(
        "--scale-height",
        type=finite_float("--scale-height", 0.0, lo_open=True),
        default=45.546e3,
        help="exponential: scale height [m] (default 45546)",
    )
    p.add_argument(
        "--f107",
        type=finite_float("--f107", 0.0, lo_open=True),
        default=150.0,
        help="GOST: daily F10.7 [sfu] (default 150, as the paper)",
    )
    p.add_argument(
        "--f81",
        type=finite_float("--f81", 0.0, lo_open=True),
        default=150.0,
        help="GOST: 81-day mean F10.7 [sfu] (default 150, as the paper)",
    )
    p.add_argument(
        "--kp",
        type=finite_float("--kp", 0.0, 9.0),
        default=8.0 / 3.0,
        help="GOST: daily Kp in [0, 9] (default 8/3, i.e. the paper's Ap = 12)",
    )
    p.add_argument(
        "--params",
        default=None,
        metavar="FILE.json",
        help="JSON object of parameter overrides: " + ", ".join(PARAM_KEYS),
    )
    p.add_argument("--n-out", type=int, default=201, help="number of output times (>= 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (shown on stderr on a terminal only)")
    p.add_argument("--progress", action="store_true",
                   help="show the progress bar even when the output is captured")
    p.add_argument("--out", default=None, metavar="DIR", help="write data and PNG figures")
    p.add_argument("--rtol", type=finite_float("--rtol", 0.0, lo_open=True), default=1e-10)
    p.add_argument("--atol", type=finite_float("--atol", 0.0, lo_open=True), default=1e-9)
    p.add_argument(
        "--baumgarte",
        type=finite_float("--baumgarte", 0.0),
        default=0.0,
        help="constraint stabilisation rate [1/s] (0: off, as the paper)",
    )
    p.add_argument(
        "--frame",
        choices=("inertial", "greenwich"),
        default="inertial",
        help="velocity used to build the orbital frame (19) for x, y, z, phi",
    )


def register(subparsers) -> None:
    """Add the ``deploy`` and ``deployed`` commands."""
    p = subparsers.add_parser(
        "deploy",
        help="deploy the tether (scenario 1, 2 or family)",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--scenario", choices=("1", "2", "family"), default="1")
    p.add_argument(
        "--n-max", type=int, default=2, help="N_max points (2: two-body model; default 2)"
    )
    p.add_argument(
        "--t-end",
        type=finite_float("--t-end", 0.0, lo_open=True),
        default=None,
        help="end time [s] (default: t4 + 1000 s; family: tau_{N_max-1})",
    )
    _env_flags(p)
    p.set_defaults(func=run_deploy)
    q = subparsers.add_parser(
        "deployed", help="fly the deployed chain of Sec. 4", description=__doc__.splitlines()[0]
    )
    q.add_argument("--n", type=int, default=40, help="number of points N (>= 2; default 40)")
    q.add_argument(
        "--orbits",
        type=finite_float("--orbits", 0.0, lo_open=True),
        default=1.0,
        help="duration in orbital periods (default 1)",
    )
    q.add_argument(
        "--t-end",
        type=finite_float("--t-end", 0.0, lo_open=True),
        default=None,
        help="end time [s] (overrides --orbits)",
    )
    _env_flags(q)
    q.set_defaults(func=run_deployed)


def _load_params(path):
    if path is None:
        return {}
    data = load_json_object(path)
    for k, v in data.items():
        if k not in PARAM_KEYS:
            raise CliError(f"--params: unknown key {k!r} (allowed: {', '.join(PARAM_KEYS)})")
        if k == "epoch_utc":
            if not isinstance(v, str):
                raise CliError(f"--params: epoch_utc must be an ISO 8601 string, got {v!r}")
            continue
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise CliError(f"--params: {k} must be a finite number, got {v!r}")
    return data


def _build(args, n_points):
    from .. import environment as envm
    from .. import tether as tj

    params = _load_params(args.params)
    check_size("--n-out", args.n_out, 2, lambda k: chain_bytes(k, n_points))
    orbit_kw = {
        k: params[k]
        for k in (
            "perigee_height",
            "apogee_height",
            "inclination_deg",
            "arg_perigee_deg",
            "epoch_utc",
        )
        if k in params
    }
    if "raan_deg" in params:
        orbit_kw["node_longitude_deg"] = params["raan_deg"]
    if "epoch_utc" in orbit_kw:
        envm.utc_to_j2000_seconds(orbit_kw["epoch_utc"])  # ValueError names the value
    for k in ("perigee_height", "apogee_height"):
        if k in orbit_kw:
            check_range(k, orbit_kw[k], 0.0, lo_open=True)
    if orbit_kw.get("apogee_height", 304e3) < orbit_kw.get("perigee_height", 262e3):
        raise CliError("apogee_height must be >= perigee_height")
    orbit = tj.OrbitParams(**orbit_kw)
    mu = envm.MU_EARTH if args.mu is None else args.mu
    radius = envm.WGS84_A if args.earth_radius is None else args.earth_radius
    if args.gravity == "point":
        gravity = envm.PointMassGravity(mu)
    elif args.gravity == "j2":
        gravity = envm.J2Gravity(mu, radius, 1.08262668e-3 if args.j2 is None else args.j2)
    else:
        if args.mu is not None or args.earth_radius is not None or args.j2 is not None:
            raise CliError("--mu/--earth-radius/--j2 apply to --gravity point|j2, not egm96")
        gravity = envm.SphericalHarmonicGravity.from_field(envm.egm96(8), 8)
    if args.atmosphere == "none":
        atmosphere = None
    elif args.atmosphere == "exponential":
        atmosphere = envm.ExponentialAtmosphere(args.rho0, args.h0, args.scale_height)
    else:
        atmosphere = envm.GOSTAtmosphere(f107=args.f107, f81=args.f81, kp=args.kp)
    if args.atmosphere == "gost":
        # the model's range is 120-1500 km; it clamps outside, the CLI refuses instead
        lowest = float(orbit.perigee_height) - float(params.get("tether_length", 31000.0))
        if lowest < envm.GOST_MIN_HEIGHT:
            raise CliError(
                f"--atmosphere gost: perigee_height - tether_length = "
                f"{lowest / 1e3:g} km is below the model's 120 km"
            )
        if float(orbit.apogee_height) > envm.GOST_MAX_HEIGHT:
            raise CliError(
                f"--atmosphere gost: apogee_height = "
                f"{float(orbit.apogee_height) / 1e3:g} km is above the model's "
                f"1500 km"
            )
    environment = tj.default_environment(orbit, gravity=gravity, atmosphere=atmosphere)
    sys_kw = {k: params[k] for k in SYSTEM_KEYS if k in params}
    if "lambda" in params:
        sys_kw["insertion_offset"] = params["lambda"]
    system = tj.TetherSystem(num_points=n_points, **sys_kw)
    return params, orbit, environment, system


def _law(tj, scenario, params, mean_motion):
    if scenario == "1":
        kw = {k: params[k] for k in ("l0", "v0", "w0", "v1", "w1", "l2", "l4") if k in params}
        return tj.KinematicLaw(**kw)
    if scenario == "2":
        kw = {k: params[k] for k in ("l0", "v1", "w1", "l2", "l4") if k in params}
        if "T0" in params:
            kw["tension"] = params["T0"]
        if "v0_scenario2" in params:
            kw["v0"] = params["v0_scenario2"]
        return tj.TensionLaw(**kw)
    return tj.FamilyLaw(params.get("family_v0", -1.0), mean_motion)


def _finish(args, out, title):
    import numpy as np

    from ._common import _jsonable

    if args.out:  # created (or refused) before the run
        with open(os.path.join(args.out, "result.json"), "w", encoding="utf-8") as fh:
            json.dump(_jsonable(out), fh)
        from ..tether import Diagnostics
        from ..tether.plotting import plot_diagnostics

        # rebuild the diagnostics from the JSON fields (density, length_law and num_points
        # are filled separately below)
        derived = ("density", "length_law", "num_points")
        fields = {k: np.asarray(out[k]) for k in Diagnostics.__annotations__ if k not in derived}
        diag = Diagnostics(
            density=np.asarray(out["density"]),
            length_law=fields["length"],
            num_points=np.asarray(out["num_points"]),
            **fields,
        )
        fig, _ = plot_diagnostics(diag, title)
        fig.savefig(os.path.join(args.out, "diagnostics.png"), dpi=110)
        n = len(fields["t"])
        early = max(2, n // 10)
        fig2, _ = plot_diagnostics(
            Diagnostics(**{k: getattr(diag, k)[:early] for k in Diagnostics.__annotations__}),
            title + " (initial part)",
        )
        fig2.savefig(os.path.join(args.out, "diagnostics_initial.png"), dpi=110)
    if args.json:
        emit_json(out)
    else:
        print(
            f"{title}: t_end = {out['t'][-1]:.1f} s, length = {out['length'][-1]:.3f} m, "
            f"min tension = {out['min_tension']:.5g} N, slack = {out['slack']}, "
            f"insertions = {len(out['insertion_times'])}, "
            f"max length error = {out['max_length_error']:.3g} m"
        )
    return 0 if out["success"] else 1


def run_deploy(args) -> int:
    import jax.numpy as jnp

    from .. import tether as tj

    check_size("--n-max", args.n_max, 2, lambda n: chain_bytes(2, n))
    params, orbit, environment, system = _build(args, args.n_max)
    mu = getattr(environment.gravity, "mu", None)
    radius = getattr(environment.gravity, "radius", None)
    mm = orbit.mean_motion(*(x for x in (mu, radius) if x is not None))
    law = _law(tj, args.scenario, params, mm)
    if "alpha_deg" in params:
        check_range("alpha_deg", params["alpha_deg"], -360.0, 360.0)
    model, y0 = tj.paper_deployment(
        args.scenario,
        args.n_max,
        system=system,
        orbit=orbit,
        environment=environment,
        law=law,
        alpha_deg=params.get("alpha_deg", 120.0),
        baumgarte_rate=args.baumgarte,
    )
    stage = law.stage_times(law.initial_phase())
    if args.t_end is not None:
        t_end = args.t_end
    elif args.scenario == "family":
        if args.n_max > 2:
            t_end = float(
                law.insertion_times(system.segment_length, system.insertion_offset, args.n_max - 1)[
                    -1
                ]
            )
        else:
            t_end = 5410.0
    elif args.scenario == "1":
        t_end = float(stage[3]) + 1000.0
    else:
        t_end = 35000.0
    ts = jnp.linspace(0.0, t_end, args.n_out)
    prepare_out(args.out)  # before the run: a bad --out ends it at once
    res = tj.deploy(model, y0, ts, rtol=args.rtol, atol=args.atol, throw=False,
                    progress=show_progress(args))
    diag = tj.chain_diagnostics(model, res, frame=args.frame)
    st = [float(x) for x in law.stage_times(res.phase)]
    st = [x for x in st if math.isfinite(x) and x <= t_end] if args.scenario != "family" else []
    out = _collect(
        res,
        diag,
        {
            "stage_times": st,
            "scenario": args.scenario,
            "n_max": args.n_max,
            "t1_stage1_end": st[0] if st else None,
        },
    )
    return _finish(args, out, f"deploy scenario {args.scenario}, N_max = {args.n_max}")


def run_deployed(args) -> int:
    import jax.numpy as jnp

    from .. import tether as tj

    check_size("--n", args.n, 2, lambda n: chain_bytes(2, n))
    params, orbit, environment, system = _build(args, args.n)
    unused = [k for k in LAW_KEYS + ("alpha_deg", "lambda") if k in params]
    if unused:
        raise CliError(f"--params: {unused[0]} is a deployment parameter, not used by deployed")
    model, y0 = tj.paper_deployed(
        args.n, system=system, orbit=orbit, environment=environment, baumgarte_rate=args.baumgarte
    )
    mu = getattr(environment.gravity, "mu", 3.986004418e14)
    period = 2.0 * math.pi / float(orbit.mean_motion(mu))
    t_end = args.t_end if args.t_end is not None else args.orbits * period
    ts = jnp.linspace(0.0, t_end, args.n_out)
    prepare_out(args.out)
    res = tj.simulate_chain(model, y0, ts, rtol=args.rtol, atol=args.atol, throw=False,
                            progress=show_progress(args))
    diag = tj.chain_diagnostics(model, res, frame=args.frame)
    out = _collect(res, diag, {"stage_times": [], "n": args.n})
    return _finish(args, out, f"deployed chain, N = {args.n}")


def _collect(res, diag, extra):
    import numpy as np

    # every diagnostics series except the law's length (JSON: length_rate and the error)
    out = {f.name: np.asarray(getattr(diag, f.name)) for f in dataclasses.fields(diag)
           if f.name != "length_law"}
    ins = np.asarray(res.insertion_times)
    min_t = min(float(res.min_tension), float(np.min(out["tension_min"])))
    if not math.isfinite(min_t):
        min_t = float("nan")
    lerr = np.abs(np.asarray(diag.length) - np.asarray(diag.length_law))
    out.update(
        insertion_times=ins[np.isfinite(ins)],
        slack=bool(not min_t > 0.0),
        max_length_error=float(max(float(res.max_length_error), float(np.max(lerr)))),
        min_tension=min_t,
        num_steps=int(res.num_steps),
        success=bool(res.success),
    )
    out.update(extra)
    return out
