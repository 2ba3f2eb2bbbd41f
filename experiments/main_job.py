"""The main job: a small but real end-to-end run of tether_jax on its built-in defaults.

    python experiments/main_job.py [--out out/main]

Runs, each as its own process (so one failure does not hide the others):

1. the slosh-tow paper's figures 3a-5 (coarse grids);
2. the deployment paper's figures and numbers (quick mode: two-body and a short N-mass
   run with bead insertion);
3. a small sweep: the tow's safe-design map on a coarse (l1, F) grid;
4. a small optimisation: the tow design by gradient (few optax steps).

Writes everything under ``--out``: ``summary.md``, a report read in two minutes (per step
a short table of the headline numbers beside the values they reproduce -- the papers'
claims and the independent references of ``../shared/validation/*.json`` when present --
with the difference, the figures inline, and what did not reproduce, one line each), and
``summary.json`` with every step's full numbers. Exit code 0 only if every step
succeeded. ``--report-only`` rewrites ``summary.md`` from the step folders already there.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _main_report import write_report  # noqa: E402


def steps(out: Path) -> list[tuple[str, list[str], Path]]:
    py = sys.executable
    return [
        (
            "tow paper figures (Figs. 3a-5)",
            [py, str(HERE / "tow_figures.py"), "--quick", "--out", str(out / "tow")],
            out / "tow",
        ),
        (
            "deployment paper figures (quick)",
            [py, str(HERE / "deploy_figures.py"), "--quick", "--out", str(out / "deploy")],
            out / "deploy",
        ),
        (
            "sweep: tow safe-design map (6 x 5 grid, 1500 s)",
            [
                py,
                str(HERE / "sweep_tow_design_map.py"),
                "--n-l1",
                "6",
                "--n-F",
                "5",
                "--t-end",
                "1500",
                "--quiet",
                "--out",
                str(out / "sweep_design_map"),
            ],
            out / "sweep_design_map",
        ),
        (
            "optimisation: tow design (optax)",
            [
                py,
                "-m",
                "tether_jax",
                "optimise",
                "tow",
                "--steps",
                "15",
                "--out",
                str(out / "optimise_tow"),
            ],
            out / "optimise_tow",
        ),
    ]


def _summary_numbers(folder: Path) -> dict:
    """The step's own summary (its full numbers, for ``summary.json``)."""
    for name in ("summary.json", "result.json", "optimum.json"):
        f = folder / name
        if f.exists():
            try:
                return json.loads(f.read_text())
            except json.JSONDecodeError:
                return {}
    return {}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/main")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite summary.md from the step folders and summary.json in --out")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if a.report_only:
        report = json.loads((out / "summary.json").read_text())
        write_report(out, report)
        print(f"[main job] report rewritten: {out / 'summary.md'}")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    # the steps run this checkout's package (also when an older copy is installed)
    path = os.pathsep.join(p for p in (str(HERE.parent), os.environ.get("PYTHONPATH")) if p)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=path)
    report = []
    for title, cmd, folder in steps(out):
        print(f"[main job] {title} ...", flush=True)
        t = time.perf_counter()
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "log.txt").write_text(r.stdout + "\n--- stderr ---\n" + r.stderr)
        ok = r.returncode == 0
        print(
            f"[main job]   {'ok' if ok else f'FAILED (rc={r.returncode})'} in {wall:.0f} s"
            f"; see {folder}",
            flush=True,
        )
        files = sorted(str(p.relative_to(out)) for p in folder.rglob("*") if p.is_file())
        report.append(
            dict(
                step=title,
                ok=ok,
                returncode=r.returncode,
                wall_s=round(wall, 1),
                folder=str(folder),
                files=files,
                numbers=_summary_numbers(folder),
            )
        )
    (out / "summary.json").write_text(json.dumps(report, indent=1))
    write_report(out, report)
    n_bad = sum(not s["ok"] for s in report)
    print(
        f"[main job] done: {len(report) - n_bad}/{len(report)} steps ok; summary in "
        f"{out / 'summary.md'}"
    )
    return 1 if n_bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
