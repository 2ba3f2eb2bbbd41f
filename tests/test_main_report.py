"""The main job's summary.md: tables beside the claims and references, figures as relative
links, one line per claim that does not reproduce; it works without ../shared."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def report_module():
    spec = importlib.util.spec_from_file_location(
        "_main_report", ROOT / "experiments" / "_main_report.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _steps(out: Path) -> list[dict]:
    tow = out / "tow"
    tow.mkdir(parents=True)
    eqs = [{"theta": s * 0.0035634889715312943, "alpha": s * 1.1046234329039284,
            "phi": s * 0.010176086871131626, "stable": s != 0} for s in (-1, 0, 1)]
    (tow / "summary.json").write_text(json.dumps({
        "fig3a": {"alpha02_full": 1.1046234329039284, "equilibria_l900": eqs,
                  "F_giving_alpha02_0.35_eq30": 0.627},
        "fig3b": {"critical_length_F0.3": 401.50220863165885,
                  "critical_length_eq30_F0.3": 401.59612363855325},
        "fig5": {"case1": {"l1": 30.0, "max_abs_diff_rad": [0.044, 0.079, 0.197],
                           "min_tension_N": 1.79,
                           "frequencies_rad_s": [0.016152818270511904, 0.024967988081330335,
                                                 0.03507645154112167]}},
    }))
    (tow / "fig3a_Q_alpha.png").write_bytes(b"\x89PNG")
    failed = out / "optimise_tow"
    failed.mkdir()
    return [
        {"step": "tow figures", "ok": True, "returncode": 0, "wall_s": 60.0,
         "folder": str(tow)},
        {"step": "optimisation", "ok": False, "returncode": 1, "wall_s": 5.0,
         "folder": str(failed)},
    ]


def test_report_tables_figures_and_what_did_not_reproduce(tmp_path, report_module):
    out = tmp_path / "main"
    text = report_module.write_report(out, _steps(out))
    assert (out / "summary.md").read_text() == text
    assert "| quantity | ours | paper | Δ paper | reference | Δ reference |" in text
    assert "![fig3a_Q_alpha](tow/fig3a_Q_alpha.png)" in text  # relative to summary.md
    assert "alpha02 = 1.1046 rad, not the paper's ≈ 0.35" in text
    assert "3 stationary solutions above l1*" in text
    assert "phi drifts by up to 0.197 rad" in text
    assert "FAILED (rc 1, see optimise_tow/log.txt)" in text
    row = next(r for r in text.splitlines() if r.startswith("| critical length l1*"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "401.502" and cells[2] == "≈ 400" and cells[3] == "+3.76e-03"
    if report_module.VALIDATION.exists():  # the independent reference, when present
        assert cells[4] == "401.502" and abs(float(cells[5])) < 1e-12


def test_report_without_references(tmp_path, report_module, monkeypatch):
    monkeypatch.setattr(report_module, "VALIDATION", tmp_path / "absent")
    out = tmp_path / "main"
    text = report_module.write_report(out, _steps(out))
    assert "not present on this machine" in text
    row = next(r for r in text.splitlines() if r.startswith("| critical length l1*"))
    assert row.rstrip().endswith("| — | — |")
