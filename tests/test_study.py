"""The RL-vs-adaptive study: its schema, statistics, learning curves and a tiny study through local Ray."""

from __future__ import annotations

import sqlite3

import pytest
import yaml

from agents.experiments.study.config import load_study, parse_study
from agents.experiments.study.plan import all_scenarios
from agents.experiments.study.trials import plan_trials


@pytest.fixture(scope="module")
def tiny() -> dict:
    return load_study("tiny").model_dump(mode="json")


# The statistics and report tests that were here (rliable IQM, independent bootstrap, episode-noise share, the
# old cost and steps-to-reach) were replaced by helper "stats" with tests/test_study_statistics.py and
# tests/test_study_report.py (paired joint bootstrap, verdicts, report on synthetic rows with known answers).
# Below: the CLI plumbing tests, their report assertions (and the interrupted study's schema) updated to
# the rewritten report and the agent-family schema; marked "(stats)".


# --- a tiny study through the embedded local Ray -------------------------------------------------
def _rows(path):
    with sqlite3.connect(path) as db:
        return db.execute("SELECT policy, task, seed, episode, scenario FROM episodes").fetchall()


def test_tiny_study_runs_resumes_and_reports(tmp_path):
    from agents.cli.study import main

    out = tmp_path / "tiny"
    assert main(["tiny", "--out", str(out), "--no-progress", "--num-cpus", "2"]) == 0
    summary = (out / "summary.md").read_text()
    assert "### FineMotion" in summary and "residual_sac[parra_vega_fine]" in summary  # (stats)
    for name in ("episodes.csv", "curves.csv", "trials.csv", "cost.md", "figures/learning_curves.png",
                 "figures/learning_curves.csv", "figures/ratios.png", "tables/cells.csv"):  # (stats)
        assert (out / name).is_file(), name
    rows = _rows(out / "results.sqlite")
    assert len(rows) == len(set(rows))
    study = load_study("tiny")
    per_policy = len(study.evaluation.seeds) * study.evaluation.episodes * len(all_scenarios(study, "FineMotion"))
    assert len(rows) == per_policy * (4 + 2)  # (stats) four baseline rows (default, tuned), two trials
    curves = yaml.safe_load((out / "study.yaml").read_text())
    assert curves["name"] == "tiny"
    trials_before = (out / "trials.csv").read_text()
    # a second run trains nothing and writes no row
    assert main(["tiny", "--out", str(out), "--no-progress", "--num-cpus", "2"]) == 0
    assert _rows(out / "results.sqlite") == rows
    assert (out / "trials.csv").read_text() == trials_before


def test_a_crashing_trial_is_reported_and_the_study_goes_on(tmp_path):
    from agents.cli.study import main

    out = tmp_path / "tiny"
    study = load_study("tiny")
    broken = next(t for t in plan_trials(study) if t.algo == "sac")
    ckpt = broken.run_dir(out) / "checkpoints"
    ckpt.mkdir(parents=True)
    (broken.run_dir(out) / "config.yaml").write_text("not: [valid\n")  # resume fails on every attempt
    (ckpt / "rl_model_100_steps.zip").write_bytes(b"garbage")
    assert main(["tiny", "--out", str(out), "--no-progress", "--num-cpus", "2"]) == 1
    summary = (out / "summary.md").read_text()
    assert f"trial `{broken.label}` failed" in summary
    assert "residual_sac[parra_vega_fine]" in summary  # the other trial finished and was evaluated


@pytest.mark.slow
def test_an_interrupted_study_resumes_without_training_twice_or_losing_rows(tmp_path):
    """Kill a running study (the whole process group, as a lost session does) once a trial has a
    checkpoint, run it again: every trial completes once, every evaluation row is there once."""
    import os
    import signal
    import subprocess
    import sys
    import time

    data = load_study("tiny").model_dump(mode="json")
    for family in ("residual_sac", "sac"):  # (stats) the agent-family schema
        data["agents"][family].update(timesteps=3000, curve_interval=500)
    study_file = tmp_path / "interrupt.yaml"
    study_file.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "agents.cli.study", str(study_file), "--out", str(out), "--no-progress",
           "--num-cpus", "2", "--committed", str(tmp_path / "none")]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and not list(out.glob("runs/*/*/checkpoints/rl_model_*_steps.zip")):
        time.sleep(0.2)
    assert list(out.glob("runs/*/*/checkpoints/rl_model_*_steps.zip")), "no checkpoint within 300 s"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not all((d / "model.zip").exists() for d in out.glob("runs/*/*")), "killed too late"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    with sqlite3.connect(out / "study.sqlite") as db:
        statuses = db.execute("SELECT label, status FROM trials").fetchall()
    trained = [label for label, status in statuses if status in ("trained", "resumed")]
    assert sorted(trained) == sorted(t.label for t in plan_trials(parse_study(data)))  # each exactly once
    assert "resumed" in {status for _, status in statuses}
    rows = _rows(out / "results.sqlite")
    assert len(rows) == len(set(rows)) == 1 * 2 * 3 * (4 + 2)  # (stats) 1 seed x 2 episodes x 3 scenarios x 6 rows
    with sqlite3.connect(out / "study.sqlite") as db:  # the killed session saved its totals as it went
        sessions = db.execute("SELECT wall_s, num_cpus FROM sessions ORDER BY started_at").fetchall()
    assert len(sessions) == 2 and all(wall > 0 and cpus == 2 for wall, cpus in sessions)
