"""Smoke test of the paper reproduction (constrained-reproduce: agents/cli/reproduce.py, baselines/reproduction*.py)."""

from __future__ import annotations

import csv
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.reproduction import IDENTIFIED_FOLLOW_UPS, SIMS, execute, experiment_runs
from baselines.reproduction_figures import figures
from baselines.reproduction_report import Results, claims, write_csv
from constrained_envs.metrics import METRIC_COLUMNS


def test_short_circle_experiment_writes_row_and_figure(tmp_path: Path) -> None:
    runs = [dataclasses.replace(r, duration=0.3) for r in experiment_runs()["CircleConstraint"]]
    results = [execute(r, tmp_path) for r in runs]
    write_csv(results, tmp_path / "metrics.csv")
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert [r["simulation"] for r in rows] == ["ideal", "pybullet"]
    assert all(c in rows[0] for c in METRIC_COLUMNS)
    assert all(float(r["sim_time"]) > 0.25 for r in rows)
    figs = figures(results, tmp_path)
    assert figs and all(p.exists() and p.stat().st_size > 1000 for p in figs)
    assert (tmp_path / "traces" / "CircleConstraint_su_stepanenko_ideal.npz").exists()
    table = claims(Results(results))
    assert table and all(r["overall"] in ("reproduced", "partly", "not") for r in table)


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
