"""Sweep engine on a toy damped oscillator: values, padding, compile-once, failures, resume."""

import shutil

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from jaxtyping import Array, Float

from tether_jax._xla import CLASSIC_EMITTERS
from tether_jax.solve import integrate
from tether_jax.studies import (
    MEMBER,
    SweepMismatchError,
    grid,
    load_sweep,
    run_sweep,
    stack_members,
    unstack_members,
)
from tether_jax.studies._models import oscillator_exact, oscillator_vector_field

T_END = 10.0
TRACES = {"n": 0}


class OscParams(eqx.Module):
    omega: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    zeta: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    x0: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=1.0)
    solver: str = eqx.field(static=True, default="tsit5")


def oscillator_summary(p: OscParams):
    TRACES["n"] += 1  # Python side effect: runs once per trace
    ts = jnp.linspace(0.0, T_END, 11)
    y0 = jnp.stack([p.x0, jnp.zeros_like(p.x0)])
    sol = integrate(
        oscillator_vector_field,
        y0,
        ts,
        (p.omega, p.zeta),
        rtol=1e-10,
        atol=1e-12,
        solver=p.solver,
        max_steps=4000,
        throw=False,
    )
    return {"x_final": sol.ys[-1, 0], "x_path": sol.ys[:, 0], "success": sol.success}


# 2 x 4 = 8 members, chunk_size 3 -> chunks of 3, 3, 2 (the last one padded).
# omega = 300 needs more than max_steps=4000 steps at rtol 1e-10: those members fail.
AXES = {"zeta": [0.0, 0.1], "omega": [0.5, 1.0, 2.0, 300.0]}


def make_batch():
    return stack_members(lambda zeta, omega: OscParams(omega=omega, zeta=zeta), grid(AXES))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    TRACES["n"] = 0
    res = run_sweep(
        oscillator_summary,
        make_batch(),
        chunk_size=3,
        out_dir=out,
        progress=False,
        attrs={"purpose": "test"},
    )
    return res, out, TRACES["n"]


def test_values_match_closed_form_and_single_solves(swept):
    res, _, _ = swept
    ds = res.dataset
    assert ds.sizes[MEMBER] == 8 and res.n_chunks == 3
    ok = ds["success"].values
    exact = oscillator_exact(T_END, ds["omega"].values, ds["zeta"].values, 1.0, 0.0)
    # rtol 1e-10 over ~3 periods: the global error stays far below 1e-7
    np.testing.assert_allclose(ds["x_final"].values[ok], np.asarray(exact)[ok], atol=1e-7)
    # a member of the padded last chunk equals the same member solved alone
    alone = oscillator_summary(OscParams(omega=2.0, zeta=0.1))
    np.testing.assert_allclose(
        ds["x_path"].values[6], np.asarray(alone["x_path"]), rtol=1e-12, atol=1e-14
    )
    assert ds["x_path"].dims == (MEMBER, "x_path_dim1")
    assert ds.attrs["purpose"] == "test"


def test_compiled_once_for_all_chunks(swept):
    _, _, traces = swept
    assert traces == 1


def test_failed_members_are_counted_with_their_parameters(swept):
    res, _, _ = swept
    assert res.n_failed == 2 and res.dataset.attrs["n_failed"] == 2
    assert [(f["member"], f["omega"], f["zeta"]) for f in res.failed] == [
        (3, 300.0, 0.0),
        (7, 300.0, 0.1),
    ]
    assert res.dataset["success"].values.tolist() == [True] * 3 + [False] + [True] * 3 + [False]


def test_netcdf_roundtrip_and_grid_view(swept):
    res, out, _ = swept
    assert res.path == out / "sweep.nc"
    xr.testing.assert_identical(load_sweep(out), res.dataset)
    g = unstack_members(res.dataset, ["zeta", "omega"])
    assert g["x_final"].dims == ("zeta", "omega")
    assert float(g["x_final"].sel(zeta=0.1, omega=2.0)) == float(res.dataset["x_final"][6])


def test_zarr_output_equals_netcdf(swept, tmp_path):
    res, out, _ = swept
    nc = load_sweep(out / "sweep.nc")
    kwargs = dict(chunk_size=3, progress=False, attrs={"purpose": "test"}, format="zarr")
    fresh = run_sweep(oscillator_summary, make_batch(), out_dir=tmp_path / "z", **kwargs)
    assert fresh.path == tmp_path / "z" / "sweep.zarr" and fresh.path.is_dir()
    assert fresh.n_resumed == 0 and sorted(p.name for p in (tmp_path / "z").iterdir()) == [
        "chunks",
        "sweep.json",
        "sweep.zarr",
    ]
    xr.testing.assert_identical(fresh.dataset, res.dataset)
    xr.testing.assert_identical(load_sweep(fresh.path), nc)
    xr.testing.assert_identical(load_sweep(tmp_path / "z"), nc)
    assert load_sweep(fresh.path)["success"].dtype == bool

    # the format is not part of the fingerprint: a netCDF folder finishes again as zarr,
    # twice (the second time the store is replaced), from its chunks alone
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    for _ in range(2):
        again = run_sweep(oscillator_summary, make_batch(), out_dir=copy, **kwargs)
        assert again.n_resumed == again.n_chunks == 3
        xr.testing.assert_identical(load_sweep(copy / "sweep.zarr"), nc)
    assert sorted(p.name for p in copy.iterdir()) == [
        "chunks",
        "sweep.json",
        "sweep.nc",
        "sweep.zarr",
    ]
    with pytest.raises(ValueError, match="holds both sweep.nc and sweep.zarr"):
        load_sweep(copy)


def test_load_sweep_refuses_zarr_v2_and_missing(tmp_path):
    xr.Dataset({"y": (MEMBER, np.ones(2))}).to_zarr(
        tmp_path / "v2.zarr", zarr_format=2, consolidated=False
    )
    with pytest.raises(SweepMismatchError, match="Zarr v2 store; only Zarr v3"):
        load_sweep(tmp_path / "v2.zarr")
    with pytest.raises(FileNotFoundError, match="no sweep dataset in"):
        load_sweep(tmp_path)
    with pytest.raises(FileNotFoundError, match="no sweep dataset at"):
        load_sweep(tmp_path / "sweep.nc")


def test_resume_recomputes_only_missing_chunks(swept):
    res, out, _ = swept
    (out / "chunks" / "chunk_00001.nc").unlink()
    again = run_sweep(
        oscillator_summary,
        make_batch(),
        chunk_size=3,
        out_dir=out,
        progress=False,
        attrs={"purpose": "test"},
    )
    assert again.n_resumed == 2
    xr.testing.assert_identical(again.dataset, res.dataset)
    xr.testing.assert_identical(load_sweep(out), res.dataset)


def test_resume_with_other_members_or_chunks_is_refused(swept):
    _, out, _ = swept
    other = stack_members(lambda omega: OscParams(omega=omega, zeta=0.0), {"omega": [1.0, 2.0]})
    with pytest.raises(SweepMismatchError, match="different sweep"):
        run_sweep(oscillator_summary, other, chunk_size=3, out_dir=out, progress=False)
    with pytest.raises(SweepMismatchError, match="different sweep"):
        run_sweep(oscillator_summary, make_batch(), chunk_size=4, out_dir=out, progress=False)
    with pytest.raises(SweepMismatchError, match="different sweep"):
        run_sweep(
            oscillator_summary,
            make_batch(),
            chunk_size=3,
            out_dir=out,
            progress=False,
            identity={"changed": True},
        )


def test_chunks_without_manifest_are_refused(tmp_path):
    (tmp_path / "chunks").mkdir()
    (tmp_path / "chunks" / "chunk_00000.nc").write_bytes(b"not netcdf")
    with pytest.raises(SweepMismatchError, match="no sweep.json"):
        run_sweep(
            lambda m: {"success": m["a"] > 0}, {"a": jnp.ones(2)}, out_dir=tmp_path, progress=False
        )


def test_pure_function_sweep_and_chunk_larger_than_batch():
    fn = lambda m: {"y": m["a"] * m["b"][1], "success": jnp.isfinite(m["a"])}
    batch = {"a": jnp.array([1.0, 2.0, jnp.nan]), "b": jnp.arange(6.0).reshape(3, 2)}
    res = run_sweep(fn, batch, chunk_size=100, progress=False)
    np.testing.assert_array_equal(res.dataset["y"].values[:2], [1.0, 6.0])
    assert res.n_chunks == 1 and res.n_failed == 1 and res.failed[0]["b"] == [4.0, 5.0]
    assert res.dataset["b"].dims == (MEMBER, "b_dim1")


@pytest.mark.parametrize(
    ("batch", "fn", "match"),
    [
        ({"a": jnp.ones(3), "b": jnp.ones(2)}, None, "leaf 'b' has 2 members"),
        ({"a": jnp.asarray(1.0)}, None, "leaf 'a' is a scalar"),
        ({}, None, "no array leaves"),
        ({"a": jnp.ones(2)}, lambda m: {"y": m["a"]}, "includes 'success'"),
        ({"a": jnp.ones(2)}, lambda m: m["a"], "mapping of per-member summaries"),
        ({"a": jnp.ones(2)}, lambda m: {"a": m["a"], "success": True}, "clash"),
    ],
)
def test_malformed_inputs_raise(batch, fn, match):
    fn = fn or (lambda m: {"success": jnp.asarray(True)})
    with pytest.raises(ValueError, match=match):
        run_sweep(fn, batch, progress=False)


def test_bad_chunk_size():
    with pytest.raises(ValueError, match="chunk_size"):
        run_sweep(lambda m: {"success": m["a"] > 0}, {"a": jnp.ones(2)}, chunk_size=0)


def test_bad_format():
    with pytest.raises(ValueError, match="`format` must be 'netcdf' or 'zarr', got 'hdf5'"):
        run_sweep(lambda m: {"success": m["a"] > 0}, {"a": jnp.ones(2)}, format="hdf5")


@pytest.mark.parametrize("kwargs", [{"member_batch": 1}, {"member_batch": 2},
                                    {"member_batch": 5},
                                    {"compiler_options": CLASSIC_EMITTERS}])
def test_member_batch_and_compiler_options_give_the_same_results(swept, kwargs):
    """``member_batch`` (lax.map, k members at a time) and ``compiler_options`` (XLA's,
    here the spatial tow's classic CPU emitters) against the vmapped fixture sweep: same
    values to rounding, failures included (a batch larger than a chunk is clipped)."""
    res, _, _ = swept
    other = run_sweep(oscillator_summary, make_batch(), chunk_size=3, progress=False,
                      **kwargs)
    np.testing.assert_allclose(other.dataset["x_path"].values, res.dataset["x_path"].values,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(other.dataset["success"].values, res.dataset["success"].values)


@pytest.mark.parametrize("member_batch", [-1, 1.5, True])
def test_bad_member_batch(member_batch):
    with pytest.raises(ValueError, match="`member_batch` must be an integer >= 0"):
        run_sweep(lambda m: {"success": m["a"] > 0}, {"a": jnp.ones(2)},
                  member_batch=member_batch)


def test_unknown_compiler_option_is_xla_error():
    """A malformed ``compiler_options`` entry reaches XLA and fails there, not ignored."""
    with pytest.raises(Exception, match="no_such_xla_option"):
        run_sweep(lambda m: {"success": m["a"] > 0}, {"a": jnp.ones(2)}, progress=False,
                  compiler_options={"no_such_xla_option": True})
