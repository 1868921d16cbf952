"""Smoke test of the paper reproduction (constrained-reproduce: agents/cli/reproduce.py, baselines/reproduction*.py)."""

from __future__ import annotations

import csv
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.reproduction import IDENTIFIED_FOLLOW_UPS, SIMS, execute, experiment_runs, simulate
from baselines.reproduction_figures import figures
from baselines.reproduction_report import NA, NOT, REP, SIM_TITLES, Results, _gap, claims, write_csv, write_report
from constrained_envs.metrics import METRIC_COLUMNS


def test_short_circle_experiment_writes_row_and_figure(tmp_path: Path) -> None:
    runs = [dataclasses.replace(r, duration=0.3) for r in experiment_runs()["CircleConstraint"]]
    results = [execute(r, tmp_path) for r in runs]
    write_csv(results, tmp_path / "metrics.csv")
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert [r["simulation"] for r in rows] == list(SIMS)
    assert all(c in rows[0] for c in METRIC_COLUMNS)
    assert all(float(r["sim_time"]) > 0.25 for r in rows)
    figs = figures(results, tmp_path)
    assert figs and all(p.exists() and p.stat().st_size > 1000 for p in figs)
    assert (tmp_path / "traces" / "CircleConstraint_su_stepanenko_ideal_rk4.npz").exists()
    table = claims(Results(results))
    assert table and all(r["overall"] in ("reproduced", "partly", "not") for r in table)
    assert all(set(r["measured"]) == set(SIMS) for r in table)
    write_report(results, tmp_path, 1.0, figs)
    report = (tmp_path / "REPORT.md").read_text()
    assert "| claim | paper | ideal-RK4 measured | ideal-Euler measured | PyBullet measured |" in report
    assert "## Integration gap and contact gap" in report and "CircleConstraint max \\|Δq1\\|" in report
    assert all(title in report for title in SIM_TITLES.values())


def test_reproduction_rejects_unknown_simulation_and_pybullet_delayed_force() -> None:
    run = experiment_runs()["CircleConstraint"][0]
    with pytest.raises(ValueError, match="Run.sim must be one of"):
        simulate(dataclasses.replace(run, sim="ideal", duration=0.01))
    with pytest.raises(ValueError, match="delayed_force needs an ideal simulation"):
        simulate(dataclasses.replace(run, sim="pybullet", delayed_force=True, duration=0.01))


@pytest.mark.parametrize("verdicts, gap", [
    ((REP, REP, REP), "—"),
    ((REP, NOT, NOT), "integration"),
    ((REP, REP, NOT), "contact/sensing"),
    ((REP, NOT, REP), "integration, contact/sensing"),
    ((REP, NA, NA), "—"),
])
def test_report_gap_names_the_step_where_the_verdict_changes(verdicts, gap) -> None:
    assert _gap(dict(zip(("ideal_rk4", "ideal_euler", "pybullet"), verdicts))) == gap


@pytest.mark.slow
def test_full_reproduction_runs(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "-m", "agents.cli.reproduce", "--out", str(tmp_path)],
                   check=True, timeout=300, cwd=tmp_path)
    report = (tmp_path / "REPORT.md").read_text()
    assert "| claim | paper |" in report
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    follow_ups = 2 * len(IDENTIFIED_FOLLOW_UPS) * len(SIMS)  # from the model and from the identified θ̂
    assert len(rows) == sum(len(v) for v in experiment_runs().values()) + follow_ups
    assert sum(r["experiment"] == "IdentifiedStart" for r in rows) == follow_ups
