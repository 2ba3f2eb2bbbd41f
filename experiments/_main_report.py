"""The main job's ``summary.md``: per step a short table of headline numbers beside the
values they reproduce (the papers' claims; the independent references of
``../shared/validation/*.json`` when present), the difference, the figures inline, and what
did not reproduce, one line each. Reads only the step folders' JSON/CSV files; the full
data stays there (and in ``summary.json``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

VALIDATION = Path(__file__).resolve().parents[2] / "shared" / "validation"


def _reference(name: str) -> dict:
    path = VALIDATION / name
    if not path.exists():
        return {}
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return {}


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def _num(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _fmt(x, digits: int = 6) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    if isinstance(x, list | tuple):
        return ", ".join(_fmt(v, digits) for v in x)
    if _num(x):
        if x == 0:
            return "0"
        if 1e-3 <= abs(x) < 1e6:
            return f"{x:.{digits}g}"
        return f"{x:.{max(digits - 2, 2)}e}"
    return str(x)


def _rel(ours, ref) -> str:
    """Relative difference ``ours/ref - 1`` (the largest over lists), or absolute near 0."""
    a = np.atleast_1d(np.asarray(ours, dtype=float)) if ours is not None else None
    b = np.atleast_1d(np.asarray(ref, dtype=float)) if ref is not None else None
    if a is None or b is None or a.shape != b.shape or not np.all(np.isfinite(a)):
        return "—"
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(np.abs(b) > 1e-300, a / b - 1.0, a - b)
    k = int(np.argmax(np.abs(rel)))
    return f"{rel[k]:+.2e}" if rel[k] != 0 else "0"


class Table:
    """Rows of ``| quantity | ours | paper | Δ paper | reference | Δ reference |``."""

    def __init__(self) -> None:
        self.rows: list[list[str]] = []

    def add(self, quantity, ours, paper=None, paper_value=None, ref=None, delta_ref=None):
        d_paper = _rel(ours, paper_value) if paper_value is not None else "—"
        if delta_ref is None:
            delta_ref = _rel(ours, ref) if ref is not None else "—"
        self.rows.append([quantity, _fmt(ours), _fmt(paper), d_paper, _fmt(ref), delta_ref])

    def markdown(self) -> list[str]:
        head = ["quantity", "ours", "paper", "Δ paper", "reference", "Δ reference"]
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(r) + " |" for r in self.rows]
        return out + [""]


def _figures(out: Path, folder: Path) -> list[str]:
    lines = []
    for png in sorted(folder.rglob("*.png")):
        rel = png.relative_to(out).as_posix()
        lines.append(f"![{png.stem}]({rel})")
    return lines + [""] if lines else []


# --- the steps ------------------------------------------------------------------------


def tow_section(folder: Path) -> tuple[Table, list[str]]:
    d = _load(folder / "summary.json")
    ref = _reference("tow_table1.json")
    f3a, f3b, f5 = d.get("fig3a", {}), d.get("fig3b", {}), d.get("fig5", {})
    t = Table()
    bad: list[str] = []
    lc = f3b.get("critical_length_F0.3")
    t.add("critical length l1* at F = 0.3 N [m]", lc, "≈ 400", 400.0,
          ref.get("critical_length_F0p3"))
    t.add("l1* by the approximation (30) [m]", f3b.get("critical_length_eq30_F0.3"),
          ref=ref.get("critical_length_eq30_F0p3"))
    eqs = f3a.get("equilibria_l900", [])
    stable = max((e for e in eqs if e.get("stable")), key=lambda e: e["alpha"], default=None)
    pair = ref.get("stationary_pair_l1_900_F0p3", {})
    a02 = f3a.get("alpha02_full")
    t.add("stationary tether angle alpha02, l1 = 900 m, F = 0.3 N [rad]", a02, "≈ 0.35", 0.35,
          pair.get("alpha"))
    if stable is not None:
        t.add("  theta, phi of that stationary pair [rad]", [stable["theta"], stable["phi"]],
              ref=[pair["theta"], pair["phi"]] if pair else None)
    t.add("stationary solutions at l1 = 900 m > l1*", len(eqs) if eqs else None, "two")
    case1 = f5.get("case1", {})
    freqs = ref.get("case1", {}).get("frequencies_rad_s")
    t.add("case 1 (l1 30 m, F 2 N): natural frequencies [rad/s]",
          case1.get("frequencies_rad_s"), ref=freqs)
    traj = _case1_trajectory(folder / "fig5_case1.csv", ref.get("case1", {}))
    if traj is not None:
        ours_end, ref_end, max_abs = traj
        t.add("case 1: theta, alpha, phi at t = 3000 s (paper model) [rad]", ours_end,
              ref=ref_end, delta_ref=f"max abs {max_abs:.1e} rad over 11 times")
    for c in ("case1", "case2"):
        e = f5.get(c, {})
        if e:
            t.add(f"Fig. 5 {c[:4]} {c[4]} (l1 {e['l1']:g} m): max abs nonlinear - linear, "
                  "theta, alpha, phi [rad]", e["max_abs_diff_rad"],
                  "'good accuracy' of the linear model")
    mins = [f5.get(c, {}).get("min_tension_N") for c in ("case1", "case2")]
    t.add("Fig. 5 min tension, case 1 / case 2 [N]", mins, "tether taut")
    if _num(a02) and abs(a02 - 0.35) > 0.05:
        F035 = f3a.get("F_giving_alpha02_0.35_eq30")
        bad.append(f"Fig. 3a: the stable stationary angle is alpha02 = {a02:.4f} rad, not the "
                   f"paper's ≈ 0.35; (30) gives 0.35 only at F ≈ {_fmt(F035, 4)} N, not 0.3 N.")
    if eqs and len(eqs) != 2:
        bad.append(f"Fig. 3b: {len(eqs)} stationary solutions above l1* (0 and ±alpha02), "
                   "the paper says two.")
    dphi = case1.get("max_abs_diff_rad", [0, 0, 0])[2] if case1 else 0
    if dphi > 0.1:
        small = max(case1["max_abs_diff_rad"][:2])
        bad.append(f"Fig. 5 'good accuracy of the linearised model': theta and alpha within "
                   f"{small:.3f} rad, but the fuel angle phi drifts by up to {dphi:.3f} rad "
                   "(case 1) within 3000 s (alpha0 = 0.3 rad is not small).")
    return t, bad


def _case1_trajectory(csv: Path, ref: dict):
    if not csv.exists() or "times" not in ref or "paper" not in ref:
        return None
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    ts, q = data[:, 0], data[:, 1:4]
    times = np.asarray(ref["times"])
    idx = np.searchsorted(ts, times)
    if np.any(idx >= len(ts)) or not np.allclose(ts[np.minimum(idx, len(ts) - 1)], times):
        return None  # the reference times are not output times of this run
    ours = q[idx]
    refq = np.asarray(ref["paper"])
    return ours[-1].tolist(), refq[-1].tolist(), float(np.max(np.abs(ours - refq)))


def deploy_section(folder: Path) -> tuple[Table, list[str]]:
    d = _load(folder / "summary.json")
    ref = _reference("deploy_paper.json")
    t = Table()
    bad: list[str] = []
    period = d.get("orbital_period_s")
    t.add("mean motion omega0 [rad/s]", 2 * math.pi / period if period else None,
          ref=ref.get("omega0_rad_s"))
    s1, s2 = d.get("scenario1", {}), d.get("scenario2", {})
    t.add("scenario 1 stage times t1..t4 [s]", s1.get("stage_times_s"),
          ref=ref.get("scenario1_stage_times_s"))
    t.add("scenario 1 length at t1 [m]", s1.get("length_at_t1_m"),
          ref=(ref.get("scenario1_l1_l3_m") or [None])[0])
    jumps = s1.get("tension_jumps", {})
    if jumps:
        t.add("scenario 1 tension jumps at t1, t3, t4 [N] (reference: -m Δl'', exact)",
              [jumps[k]["jump_N"] for k in ("t1", "t3", "t4")], "small jumps",
              ref=[jumps[k]["expected_jump_N"] for k in ("t1", "t3", "t4")])
    t.add("scenario 1 smallest tension [N] / where [s]",
          [s1.get("min_tension_N"), s1.get("min_tension_grid_t_s")], "at t1",
          delta_ref=f"t1 = {_fmt(s1.get('stage_times_s', [None])[0])} s")
    t.add("scenario 2 / scenario 1 stage-1 duration", s2.get("stage1_ratio_to_scenario1"),
          "more than 4")
    t.add("end of stage 1, scenario 1: length [m], tension after t1 [N]",
          [s1.get("length_at_t1_m"), s1.get("tension_after_t1_N")], "≈ 1 km, ≈ 0.07 N",
          [1000.0, 0.07])
    t.add("end of stage 1, scenario 2: length [m], tension after t1 [N]",
          [s2.get("l1_m"), s2.get("tension_after_t1_N")], "≈ 1 km, ≈ 0.07 N", [1000.0, 0.07])
    for name, c in d.get("chain", {}).items():
        t.add(f"{name}: insertions by {_fmt(c.get('t_end_s'))} s, max abs insertion time - law "
              "[s], max length error [m]",
              [c.get("insertions"), c.get("max_insertion_time_diff_s"),
               c.get("max_length_error_m")], "tenths of a mm")
    exact_env = d.get("atmosphere") == "exponential" and d.get("gravity") == "J2"
    r40 = ref.get("N40_radial_ic_tension_t0_N", {})
    claims = d.get("paper_claims", {}).get("deployed_tension_about_2.7N", {})
    for n, c in d.get("deployed", {}).items():
        note = None if exact_env or not r40 else "— (reference: exponential atmosphere)"
        if str(n) == "40":
            t.add("deployed N = 40: T_1 at t = 0, satellite end [N]", c.get("T1_t0_N"),
                  ref=r40.get("satellite_end"), delta_ref=note)
            t.add("deployed N = 40: T_39 at t = 0, capsule end [N]", c.get("TN_t0_N"),
                  ref=r40.get("capsule_end"), delta_ref=note)
        lo_hi = c.get("T1_range_N") or [None, None]
        t.add(f"deployed N = {n}: largest T_1 over {_fmt(c.get('t_end_s'), 5)} s (smallest "
              f"{_fmt(lo_hi[0], 5)}) [N]", lo_hi[1], "≈ 2.7", 2.7)
        t.add(f"deployed N = {n}: T_1 > T_N-1 at all times", c.get("T1_gt_TN_always"),
              "T_max = T_1, T_min = T_N-1")
    if claims:
        t.add("massless deployed tension (13) [N]", claims.get("eq13_massless_N"), "≈ 2.7", 2.7,
              ref.get("tension_eq13_31km_N"))
    dep = d.get("deployed", {})
    if dep:
        hi = max(max(c["T1_range_N"]) for c in dep.values())
        lo = min(min(c["T1_range_N"]) for c in dep.values())
        if hi < 2.65:
            bad.append(f"'≈ 2.7 N' deployed tension: {_fmt(claims.get('eq13_massless_N'), 4)} N "
                       f"massless (13); with the tether's mass the satellite end spans "
                       f"{lo:.3f}-{hi:.3f} N ({hi / 2.7 - 1:+.1%} at most).")
    T1, l1 = s1.get("tension_after_t1_N"), s1.get("length_at_t1_m")
    if _num(T1) and _num(l1) and (abs(T1 / 0.07 - 1) > 0.3 or abs(l1 / 1000 - 1) > 0.3):
        bad.append(f"'first stage ends near 1 km at ≈ 0.07 N': not scenario 1 ({l1:.1f} m, "
                   f"{T1:.4f} N); scenario 2 fits ({_fmt(s2.get('l1_m'), 4)} m, "
                   f"{_fmt(s2.get('tension_after_t1_N'), 3)} N).")
    return t, bad


def sweep_section(folder: Path) -> tuple[Table, list[str]]:
    d = _load(folder / "summary.json")
    ref = _reference("tow_table1.json")
    t = Table()
    t.add("members / failed", [d.get("members"), d.get("failed")])
    rc = d.get("region_counts", {})
    if rc:
        t.add("safe / beyond l1* / large swing / slack", list(rc.values()))
    lstar = {float(k): v for k, v in d.get("l1_critical_by_F", {}).items() if _num(v) and v > 0}
    if lstar:
        ratios = [v / f for f, v in lstar.items()]
        rref = [ref[k] / F for k, F in (("critical_length_F0p3", 0.3),
                                        ("critical_length_F2", 2.0)) if k in ref]
        t.add("l1*/F over the grid's thrusts [m/N] (reference: at 0.3 N and 2 N)",
              [min(ratios), max(ratios)], ref=rref or None, delta_ref="(other thrusts)")
    t.add("throughput after compilation [members/s] / compile [s]",
          [d.get("members_per_s"), d.get("compile_s")])
    bad = [f"{d['failed']} members failed (see the dataset's success flag)."] if d.get(
        "failed") else []
    return t, bad


def optimise_section(folder: Path) -> tuple[Table, list[str]]:
    d = _load(folder / "optimum.json")
    t = Table()
    bad: list[str] = []
    base, opt = d.get("baseline", {}), d.get("optimum", {})
    names = d.get("names", [])
    t.add("baseline (paper case 1: l1 30 m, F 2 N) objective [rad^2]", base.get("objective"))
    t.add("optimum objective [rad^2]", opt.get("objective"))
    t.add("improvement (baseline / optimum)", d.get("improvement"))
    if names and opt.get("x") is not None:
        t.add("optimum design (" + ", ".join(names) + ")", opt["x"])
    cons = opt.get("constraints")
    if cons is not None:
        t.add("largest constraint g at the optimum (feasible: <= 0)", max(cons))
    gc = (d.get("gradient_check") or {}).get("max_rel_error")
    t.add("gradient at the start: autodiff vs central differences, max relative difference",
          gc)
    g = d.get("grid", {})
    if g:
        t.add(f"best of the {len(g.get('objective', []))}-point grid around the optimum "
              "[rad^2] / optimum confirmed", [g.get("best_objective"), g.get("confirmed")])
    if d and not d.get("feasible", True):
        bad.append("the optimum is not feasible (tension constraint violated).")
    if g and g.get("confirmed") is False:
        bad.append(f"not converged in this short run: a grid point is better "
                   f"({_fmt(g.get('best_objective'))} rad^2); the converged runs are in "
                   "experiments/README.md (Design).")
    return t, bad


SECTIONS = {
    "tow": tow_section,
    "deploy": deploy_section,
    "sweep_design_map": sweep_section,
    "optimise_tow": optimise_section,
}


def write_report(out: Path, report: list[dict]) -> str:
    """``out/summary.md`` from the steps' records (``step, ok, wall_s, folder``)."""
    total = sum(s["wall_s"] for s in report)
    n_ok = sum(s["ok"] for s in report)
    refs = sorted(p.name for p in VALIDATION.glob("*.json")) if VALIDATION.exists() else []
    lines = [
        "# tether_jax main job",
        "",
        f"{n_ok}/{len(report)} steps ok, {total / 60:.1f} min in all. Per step: the headline "
        "numbers beside the papers' claims and the independent references "
        f"({', '.join(refs) if refs else 'not present on this machine'}), with the "
        "differences (relative, the largest over a list), the figures, and what did not "
        "reproduce. The full data: `summary.json` here and each step's folder.",
        "",
        "| step | status | wall [s] | folder |",
        "|---|---|---|---|",
    ]
    for s in report:
        folder = Path(s["folder"]).name
        status = "ok" if s["ok"] else f"FAILED (rc {s['returncode']}, see {folder}/log.txt)"
        lines.append(f"| {s['step']} | {status} | {s['wall_s']:.0f} | [{folder}]({folder}) |")
    lines.append("")
    for i, s in enumerate(report, 1):
        folder = out / Path(s["folder"]).name
        lines += [f"## {i}. {s['step']}", ""]
        if not s["ok"]:
            lines += [f"**Failed** (exit code {s['returncode']}): see "
                      f"`{folder.relative_to(out).as_posix()}/log.txt`.", ""]
        section = SECTIONS.get(folder.name)
        if section is not None:
            table, bad = section(folder)
            if table.rows:
                lines += table.markdown()
            lines += ["**Did not reproduce:**", ""]
            lines += [f"- {b}" for b in bad] if bad else ["- nothing in this step."]
            lines.append("")
        lines += _figures(out, folder)
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text
