"""Numbers of the deployment paper at small scale: tensions vs "≈2.7 N", x0, stage times,
scenario 2's stage 1, T_1 > T_{N-1}, chain deviation d for several N, length error.

Run: ``python experiments/deploy_paper_numbers.py [--small]``; writes out/deploy_paper_numbers.json.
"""

import argparse
import json
import math
import pathlib

import jax
import jax.numpy as jnp

import tether_jax  # noqa: F401  (float64)
from tether_jax.environment import ExponentialAtmosphere, J2Gravity
from tether_jax.tether import (
    KinematicLaw,
    OrbitParams,
    chain_diagnostics,
    default_environment,
    deploy,
    paper_deployed,
    paper_deployment,
    simulate_chain,
)


def main(small: bool = False) -> dict:
    orbit = OrbitParams()
    w0 = float(orbit.mean_motion())
    m = 6300.0 * 17.0 / 6317.0
    out = {"omega0": w0, "x0_v0_minus1": 2.0 / (3.0 * w0),
           "tension_eq13": 3 * m * w0**2 * 31000.0}
    law = KinematicLaw()
    out["scenario1_stage_times"] = [float(t) for t in law.stage_times(law.initial_phase())]
    env = default_environment(orbit, gravity=J2Gravity(),
                              atmosphere=ExponentialAtmosphere(7.248e-11, 250e3, 45.546e3))
    period = 2 * math.pi / w0
    t_end = 0.25 * period if small else period
    for n in ((2, 10) if small else (2, 20, 40, 80)):
        model, y0 = paper_deployed(n, environment=env)
        res = simulate_chain(model, y0, jnp.linspace(0.0, t_end, 101))
        d = chain_diagnostics(model, res)
        out[f"deployed_N{n}"] = {
            "T1_mean": float(jnp.mean(d.tension_satellite)),
            "TN_mean": float(jnp.mean(d.tension_capsule)),
            "d_max": float(jnp.max(d.d)), "slack": bool(res.slack)}
    model, y0 = paper_deployment("2", n_max=2, environment=env)
    res = deploy(model, y0, jnp.linspace(0.0, 3000.0, 601))
    d = chain_diagnostics(model, res)
    st = jnp.asarray(res.tension_control)
    out["scenario2_stage1"] = {"t1": float(res.phase.t1), "l1": float(res.phase.l1),
                               "min_rate": float(jnp.min(jnp.where(st, d.length_rate, 9.0)))}
    nmax = 10 if small else 40
    model, y0 = paper_deployment("family", n_max=nmax, environment=env)
    res = deploy(model, y0, jnp.linspace(0.0, 3000.0 if small else 6000.0, 301))
    out["family_insertions"] = [float(t) for t in res.insertion_times if jnp.isfinite(t)]
    out["family_max_length_error_m"] = float(res.max_length_error)
    out["family_min_tension"] = float(res.min_tension)
    path = pathlib.Path("out")
    path.mkdir(exist_ok=True)
    (path / "deploy_paper_numbers.json").write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--small", action="store_true")
    print(json.dumps(main(ap.parse_args().small), indent=1))
    jax.clear_caches()
