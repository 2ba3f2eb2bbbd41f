"""The generated lean tow equations (tether_jax/tow/_lean.py) against their definition.

- regenerated from the models' Lagrangians, the file is unchanged (slow: SymPy);
- at random states and parameters the lean accelerations and tension equal the autodiff
  reference (tether_jax.lagrangian on the same Lagrangians) to 1e-12 relative;
- at Table 1's geometry (tether metres, orbit radius 7e6 m) exact central gravity makes
  both evaluations lose digits to cancellation (the tidal force is a difference of
  forces 1e5 times larger): there the lean equations are compared with themselves in
  50-digit arithmetic and must be at least as accurate as the reference;
- derivatives with respect to the parameters agree too (design and sweeps differentiate
  and vmap through the lean path);
- ``simulate``'s state layouts (one array; a tuple of scalars when ``batched``) give the
  trajectories of the plain ``(q, qd)`` solve.
"""

import functools
import types
import zlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tether_jax as tj
from tether_jax.tow import TowParams
from tether_jax.tow.planar import _lean
from tether_jax.tow.planar import MODELS
from tether_jax.tow import PARAM_NAMES

MODEL_NAMES = tuple(MODELS)


def _states(model_cls, params, key, n=8):
    m = model_cls(params)
    ka, kr = jax.random.split(key)
    angles = jax.random.uniform(ka, (n, 3), minval=-1.5, maxval=1.5)
    rates = jax.random.uniform(kr, (n, 3), minval=-0.02, maxval=0.02)
    q, qd = jax.vmap(m.initial_state)(angles, rates)
    if m.n_orbit:  # perturb the orbit coordinates too: eccentric, off the circular rate
        q = q.at[:, 0].multiply(1.0 + 0.01 * angles[:, 0])
        qd = qd.at[:, 0].set(10.0 * rates[:, 1]).at[:, 1].multiply(1.0 + 0.1 * rates[:, 2])
    return q, qd


@functools.cache
def _evaluator(model_cls):
    """Lean and reference accelerations and tension at a batch of states (jitted once
    per model: the parameters are traced)."""

    @jax.jit
    def run(params, q, qd):
        m = model_cls(params)
        a_lean = jax.vmap(m.accelerations)(q, qd)
        a_ref = jax.vmap(m.reference_accelerations)(q, qd)
        t_lean = jax.vmap(m.tension)(q, qd, a_ref)
        t_ref = jax.vmap(m.reference_tension)(q, qd, a_ref)
        return a_lean, a_ref, t_lean, t_ref

    return run


def _both(model_cls, params, q, qd):
    return [np.asarray(x) for x in _evaluator(model_cls)(params, q, qd)]


def _rel(x, ref):
    """Error relative to the largest component of each state's vector."""
    scale = np.max(np.abs(ref), axis=-1, keepdims=True) if ref.ndim > 1 else np.abs(ref)
    return float(np.max(np.abs(x - ref) / scale))


# A large geometry (a 20 km tether, a 300 m pendulum) so that R / r ~ 3e-3 and the
# autodiff reference keeps ~13 digits even with exact gravity: there the test of the
# derivation is sharp.
LARGE = dict(l1=2.0e4, x1=50.0, x3=-30.0, l3=300.0, m3=900.0, Jx=4.0e5, Jy=2.0e6, Jz=2.5e6,
             F=40.0, orbit_radius=6.9e6)


@pytest.mark.parametrize(
    ("name", "geometry"), [(n, "large") for n in MODEL_NAMES] + [("paper", "table1")]
)
def test_lean_equals_autodiff_reference(name, geometry):
    cls = MODELS[name]
    params = TowParams(l1=30.0, F=2.0) if geometry == "table1" else TowParams(**LARGE)
    q, qd = _states(cls, params, jax.random.key(zlib.crc32(f"{name}-{geometry}".encode())))
    a_lean, a_ref, t_lean, t_ref = _both(cls, params, q, qd)
    assert _rel(a_lean, a_ref) < 1e-12
    assert _rel(t_lean, t_ref) < 1e-12


def _mp_namespace():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 50
    ns: dict = {}
    exec(open(_lean.__file__).read(), ns)  # the same formulas, in 50-digit arithmetic
    ns["jnp"] = types.SimpleNamespace(sin=mp.sin, cos=mp.cos, sqrt=mp.sqrt, exp=mp.exp,
                                      log=mp.log, expm1=mp.expm1, log1p=mp.log1p)
    return mp, ns


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_lean_at_least_as_accurate_as_reference(name):
    mp, ns = _mp_namespace()
    cls = MODELS[name]
    params = TowParams(l1=30.0, F=2.0)
    q, qd = _states(cls, params, jax.random.key(7))
    a_lean, a_ref, t_lean, t_ref = _both(cls, params, q, qd)
    # Table 1 with exact gravity: the reference itself carries ~1e-11 (see module doc).
    assert _rel(a_lean, a_ref) < 3e-11
    assert _rel(t_lean, t_ref) < 3e-11
    pm = types.SimpleNamespace(**{k: mp.mpf(float(getattr(params, k))) for k in PARAM_NAMES})
    f = ns[f"{name}_accelerations"]
    exact = np.array([[float(x) for x in f([mp.mpf(float(v)) for v in qi],
                                           [mp.mpf(float(v)) for v in qdi], pm)]
                      for qi, qdi in zip(np.asarray(q), np.asarray(qd))])
    err_lean, err_ref = _rel(a_lean, exact), _rel(a_ref, exact)
    assert err_lean < 5e-11
    assert err_lean <= 2.0 * err_ref + 1e-15


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_lean_parameter_derivatives_match_reference(name):
    """Directional derivative w.r.t. (l1, F, m3) of the accelerations and the tension
    (forward mode: the same derivative as the design's reverse mode, cheaper to compile
    through the reference's Hessians)."""
    cls = MODELS[name]
    params = TowParams(**LARGE)
    q, qd = _states(cls, params, jax.random.key(3), n=1)
    q, qd = q[0], qd[0]

    def out(x, ref):
        m = cls(params.replace(l1=x[0], F=x[1], m3=x[2]))
        acc = m.reference_accelerations if ref else m.accelerations
        ten = m.reference_tension if ref else m.tension
        return jnp.append(acc(q, qd), ten(q, qd))

    x = jnp.array([LARGE["l1"], LARGE["F"], LARGE["m3"]])
    dx = jnp.array([3.0, 0.5, 20.0])
    d = jax.jit(lambda x, ref: jax.jvp(lambda x: out(x, ref), (x,), (dx,))[1], static_argnums=1)
    lean, ref = np.asarray(d(x, False)), np.asarray(d(x, True))
    np.testing.assert_allclose(lean, ref, rtol=1e-10, atol=1e-12 * np.max(np.abs(ref)))


def test_mark_hook_keeps_values():
    # simulate(batched=True) passes a fusion barrier (x / runtime 1) as `mark` on CPU;
    # every model's accelerations are emitted alike, so one model is checked
    params = TowParams(**LARGE)
    q, qd = _states(MODELS["paper"], params, jax.random.key(3), n=4)
    seen = []

    def mark(x):
        seen.append(x)
        return x / (1.0 + 0.0 * x)

    run = jax.jit(jax.vmap(lambda q, qd: (_lean.paper_accelerations(q, qd, params),
                                          _lean.paper_accelerations(q, qd, params, mark))))
    plain, marked = run(q, qd)
    assert len(seen) >= 15  # sines/cosines, mass matrix and force entries at least
    # the same formulas; the fusion boundaries may change XLA's contractions (rounding)
    assert _rel(np.stack(marked, -1), np.stack(plain, -1)) < 1e-13


def test_simulate_flat_state_matches_pair_state_solve():
    p = TowParams(l1=30.0, F=2.0)
    res = tj.tow.simulate(p, [0.1, 0.3, 0.0], t_end=300.0, n_out=3)
    m = tj.tow.make_model(p, "paper")
    sol = tj.integrate(m.vector_field, (jnp.array([0.1, 0.3, 0.0]), jnp.zeros(3)),
                       jnp.linspace(0.0, 300.0, 3))
    np.testing.assert_allclose(res.q, sol.ys[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.tension, jax.vmap(m.reference_tension)(*sol.ys),
                               rtol=1e-8)


def test_batched_layout_same_trajectories_under_vmap():
    p = TowParams(l1=30.0, F=2.0)
    q0s = jnp.array([[0.1, 0.3, 0.0], [0.05, -0.2, 0.1]])
    run = lambda batched: jax.vmap(
        lambda q0: tj.tow.simulate(p, q0, t_end=300.0, n_out=3, throw=False, batched=batched)
    )(q0s)
    a, b = run(False), run(True)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.tension, a.tension, rtol=1e-9)
    assert bool(jnp.all(b.success))


@pytest.mark.slow
def test_generated_file_is_current():
    pytest.importorskip("sympy")
    from tether_jax.tow.planar import _generate

    assert _generate.source() == open(_lean.__file__).read(), (
        "tether_jax/tow/planar/_lean.py is stale: run `python -m tether_jax.tow.planar._generate`"
    )
