"""The ``deploy`` sweep model: stage-1 summaries and the law's consistency check."""

import numpy as np
import pytest

from tether_jax.studies import SweepConfigError, parse_config, run_config


@pytest.mark.slow  # one compile of the deployment program: about a minute on 2 cores
def test_deploy_stage1_summaries():
    cfg = parse_config(
        {
            "sweep": {"model": "deploy", "chunk_size": 2},
            "model": {"n_out": 11},
            "grid": {"v0": [1.5, 1.1]},
        }
    )
    ds = run_config(cfg, progress=False).dataset
    assert bool(ds["success"].all())
    # (23): stage 1 lasts t1 = (v1 - v0) / w0 with the paper's v1 = 1 m/s, w0 = -0.0013
    np.testing.assert_allclose(ds["stage_end_time"], (1.0 - ds["v0"]) / -0.0013, rtol=1e-12)
    # the push-off at alpha = 120 deg starts at phi = 30 deg; the peak is at least that
    assert np.all(ds["max_abs_phi"].values >= np.pi / 6 - 1e-12)
    # the two-body model has no inner bead: no chain deviation
    assert np.all(ds["max_d"].values == 0.0)
    # braking the capsule (17 kg) at |w0| needs about m2 |w0| = 22 mN; taut, never slack
    t = ds["min_tension"].values
    assert np.all(t > 0) and not ds["slack"].any() and abs(t[0] - 17 * 0.0013) < 2e-3
    assert t[1] < t[0]  # a slower push-off leaves less margin


def test_deploy_inconsistent_law_is_refused_before_compiling():
    cfg = parse_config({"sweep": {"model": "deploy"}, "grid": {"v0": [1.5, 0.9]}})
    with pytest.raises(ValueError, match=r"member 1: inconsistent law \(23\)"):
        run_config(cfg, progress=False)
    with pytest.raises(SweepConfigError, match=r"model\.stage_end must be <= 4"):
        parse_config(
            {"sweep": {"model": "deploy"}, "model": {"stage_end": 5}, "grid": {"v0": [1.5]}}
        )
