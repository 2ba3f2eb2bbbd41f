"""TOML sweep schema: validation errors name the key; columns and identity."""

import numpy as np
import pytest

from tether_jax.studies import SweepConfigError, load_config, parse_config

OSC = {"sweep": {"model": "oscillator"}}


def doc(**tables):
    out = {"sweep": dict(OSC["sweep"])}
    for k, v in tables.items():
        if k == "sweep":
            out["sweep"].update(v)
        else:
            out[k] = v
    return out


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"grid": {"omega": [1.0]}}, r"\[sweep\] table is missing"),
        ({"sweep": {}, "grid": {"omega": [1.0]}}, r"sweep\.model is missing"),
        ({"sweep": {"model": "rocket"}, "grid": {"omega": [1.0]}}, r"sweep\.model must be one of"),
        (doc(sweep={"chunk": 3}, grid={"omega": [1.0]}), r"sweep\.chunk: unknown key"),
        (doc(sweep={"chunk_size": 0}, grid={"omega": [1.0]}), r"sweep\.chunk_size must be >= 1"),
        (
            doc(sweep={"chunk_size": 2.5}, grid={"omega": [1.0]}),
            r"sweep\.chunk_size must be an int",
        ),
        (doc(sweep={"seed": -1}, grid={"omega": [1.0]}), r"sweep\.seed must be >= 0"),
        (doc(grid={"omega": [1.0]}, extra={}), r"extra: unknown table"),
        (doc(), r"nothing to sweep"),
        (
            doc(grid={"omega": [1.0]}, dispersions={"zeta": {"dist": "fixed", "value": 0}}),
            r"\[grid\] and \[dispersions\]",
        ),
        (doc(grid={"mass": [1.0]}), r"grid\.mass: unknown parameter of model 'oscillator'"),
        (doc(grid={"omega": []}), r"grid\.omega must be a non-empty list"),
        (doc(grid={"omega": [1.0, "x"]}), r"grid\.omega\[1\] must be a finite number"),
        (doc(grid={"omega": {"start": 0, "stop": 1}}), r"grid\.omega must be a list"),
        (doc(grid={"omega": {"start": 0, "stop": 1, "num": 0}}), r"grid\.omega\.num must be >= 1"),
        (doc(sweep={"samples": 3}, grid={"omega": [1.0]}), r"sweep\.samples only applies"),
        (
            doc(grid={"omega": {"start": 1, "stop": 2, "num": 2, "scale": "ln"}}),
            r"grid\.omega\.scale must be 'linear' or 'log'",
        ),
        (
            doc(grid={"omega": {"start": 0, "stop": 2, "num": 2, "scale": "log"}}),
            r"grid\.omega: a log-scaled axis needs start > 0",
        ),
        (
            doc(dispersions={"omega": {"dist": "uniform", "low": 1, "high": 2}}),
            r"sweep\.samples is missing",
        ),
        (
            doc(
                sweep={"samples": 4},
                dispersions={"omega": {"dist": "uniform", "low": 3, "high": 2}},
            ),
            r"dispersions\.omega\.low must be <",
        ),
        (
            doc(sweep={"samples": 4}, dispersions={"omega": {"dist": "beta"}}),
            r"dispersions\.omega\.dist must be one of",
        ),
        (doc(model={"t_end": -1.0}, grid={"omega": [1.0]}), r"model\.t_end must be > 0"),
        (doc(model={"n_out": 1.5}, grid={"omega": [1.0]}), r"model\.n_out must be an integer"),
        (doc(model={"solver": "euler"}, grid={"omega": [1.0]}), r"model\.solver must be one of"),
        (doc(model={"tol": 1.0}, grid={"omega": [1.0]}), r"model\.tol: unknown option"),
        (doc(fixed={"omega": 1.0}, grid={"omega": [1.0]}), r"fixed\.omega: also in \[grid\]"),
        (doc(fixed={"zeta": True}, grid={"omega": [1.0]}), r"fixed\.zeta must be a finite number"),
        (doc(grid={"omega": [1.0]}, fixed=3), r"fixed must be a table"),
    ],
)
def test_errors_name_the_key(data, match):
    with pytest.raises(SweepConfigError, match=match):
        parse_config(data)


def test_grid_config_columns_and_identity():
    cfg = parse_config(
        doc(
            sweep={"chunk_size": 4},
            fixed={"v0": 2.0},
            model={"t_end": 5.0},
            grid={
                "omega": {"start": 1.0, "stop": 2.0, "num": 3},
                "zeta": {"values": [0.0, 0.1]},
                "x0": {"start": 1.0, "stop": 100.0, "num": 3, "scale": "log"},
            },
        )
    )
    assert cfg.n_members == 18 and cfg.chunk_size == 4
    np.testing.assert_allclose(cfg.grid["x0"], [1.0, 10.0, 100.0], rtol=1e-15)
    cols = cfg.columns()
    assert cols["omega"].tolist() == [1.0] * 6 + [1.5] * 6 + [2.0] * 6
    assert cfg.parameters() == {"omega": 1.0, "zeta": 0.05, "x0": 1.0, "v0": 2.0}
    assert set(cols) == {"omega", "zeta", "x0"}
    ident = cfg.canonical()
    assert ident["options"]["t_end"] == 5.0 and ident["options"]["n_out"] == 201  # defaults filled


def test_montecarlo_config_is_seeded():
    d = doc(
        sweep={"samples": 5, "seed": 3},
        dispersions={"zeta": {"dist": "uniform", "low": 0.0, "high": 0.5}},
    )
    a, b = parse_config(d).columns(), parse_config(d).columns()
    np.testing.assert_array_equal(a["zeta"], b["zeta"])
    d["sweep"]["seed"] = 4
    assert not np.allclose(parse_config(d).columns()["zeta"], a["zeta"])


def test_load_config_reports_file_and_toml_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep\nmodel = 1\n")
    with pytest.raises(SweepConfigError, match=r"bad\.toml: invalid TOML"):
        load_config(bad)
    with pytest.raises(SweepConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")
    ok = tmp_path / "ok.toml"
    ok.write_text('[sweep]\nmodel = "oscillator"\n[grid]\nzeta = [0.1, 0.2]\nomega = [3.0]\n')
    cfg = load_config(ok)
    assert cfg.n_members == 2 and cfg.source == str(ok)
    ok.write_text('[sweep]\nmodel = "oscillator"\n[grid]\nzeta = [0.1, 0.2]\nomega = [-3.0]\n')
    from tether_jax.studies import run_config

    with pytest.raises(ValueError, match="`omega` must be > 0"):  # checked before compiling
        run_config(load_config(ok), progress=False)


def test_example_configs_are_valid():
    from pathlib import Path

    configs = sorted((Path(__file__).parents[1] / "experiments" / "configs").glob("sweep_*.toml"))
    assert len(configs) >= 4
    sizes = {p.stem: load_config(p).n_members for p in configs}
    assert sizes["sweep_tow_design_map"] == 16 * 12
    assert sizes["sweep_tow_fuel_mc"] == 2000 and sizes["sweep_deploy_stage1_mc"] == 4000


def test_models_choose_their_member_batch():
    """The TOML models' default ``member_batch`` (run_config without one): one member at a
    time for the spatial tow and the deployment, vmap for the planar tow and the
    oscillator; and their compiler options."""
    from tether_jax.studies._models import get_model

    tow = get_model("tow")
    assert tow.member_batch({"variant": "spatial"}) == 1
    assert tow.member_batch({"variant": "paper"}) == 0
    assert get_model("deploy").member_batch({}) == 1
    assert get_model("oscillator").member_batch is None
    # and their XLA options: the spatial tow's (tether_jax._xla), else XLA's defaults
    from tether_jax.tow.spatial import COMPILER_OPTIONS

    assert tow.compiler_options({"variant": "spatial"}) == COMPILER_OPTIONS
    assert tow.compiler_options({"variant": "paper"}) is None
    assert get_model("oscillator").compiler_options is None
