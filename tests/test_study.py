"""The RL-vs-adaptive study: its schema, statistics, learning curves and a tiny study through local Ray."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest
import scipy.stats
import yaml

from agents.experiments.study.config import load_study, parse_study
from agents.experiments.study.report import _change
from agents.experiments.study.statistics import (
    Estimate,
    episode_noise_share,
    episode_scores,
    improvement_probability,
    iqm,
    ratio,
)
from agents.experiments.study.trials import plan_trials


@pytest.fixture(scope="module")
def tiny() -> dict:
    return load_study("tiny").model_dump(mode="json")


# --- statistics --------------------------------------------------------------------------------
def test_iqm_is_rliables_interquartile_mean_with_a_ci_around_it():
    rng = np.random.default_rng(1)
    cube = rng.random((8, 2, 5))
    est = iqm(cube, reps=500, seed=3)
    per_scenario = [scipy.stats.trim_mean(cube.mean(axis=2)[:, j], 0.25) for j in range(2)]
    assert est.value == pytest.approx(np.mean(per_scenario))  # trimmed within each scenario, then averaged
    assert est.low <= est.value <= est.high
    assert iqm(cube, reps=500, seed=3) == est  # seeded: reproducible
    assert "training seeds" in est.basis


def test_baseline_ci_comes_from_its_varied_episodes():
    varied = np.random.default_rng(2).random((1, 1, 10))
    est = iqm(varied, reps=500, seed=0)
    assert est.value == pytest.approx(varied.mean())
    assert est.high - est.low > 0.05
    assert "episodes" in est.basis
    same = np.full((1, 1, 10), 0.7)
    assert iqm(same, reps=200, seed=0) == Estimate(0.7, 0.7, 0.7, est.basis)


def test_ratio_and_probability_of_improvement():
    rng = np.random.default_rng(4)
    prior = 1.0 + 0.1 * rng.random((1, 1, 6))
    better = 0.5 * prior.repeat(5, axis=0) + 0.01 * rng.random((5, 1, 6))
    r = ratio(better, prior, reps=500, seed=0)
    assert r.high < 1 and r.value == pytest.approx(0.5, abs=0.02)
    assert improvement_probability(better, prior, reps=200, seed=0).value == 1.0
    assert improvement_probability(2 * better + 1, prior, reps=200, seed=0).value == 0.0


def test_a_baseline_rows_ratio_ci_comes_from_its_own_episodes_too():
    prior = np.ones((1, 1, 10))  # no spread: any width must come from the row's own episodes
    row = np.random.default_rng(6).uniform(0.5, 1.5, (1, 1, 10))
    r = ratio(row, prior, reps=500, seed=0)
    assert r.value == pytest.approx(row.mean()) and r.high - r.low > 0.1


def test_trimming_acts_within_scenarios_and_the_ratio_is_scale_free():
    """Held-out groups mix scenarios whose errors differ by orders of magnitude: an agent 2x better on the
    large-error scenario and 2x worse on two small ones is not 'better' because trimming dropped a scenario."""
    rng = np.random.default_rng(5)
    scale = np.array([5.0, 0.05, 0.0005])
    prior = scale[None, :, None] * (1.0 + 0.01 * rng.random((1, 3, 6)))
    agent = (scale * np.array([0.5, 2.0, 2.0]))[None, :, None] * (1.0 + 0.01 * rng.random((5, 3, 6)))
    r = ratio(agent, prior, reps=500, seed=0)
    expected = scipy.stats.trim_mean(np.repeat([[0.5, 2.0, 2.0]], 5, axis=0), 0.25, axis=None)  # 1.67
    assert r.value == pytest.approx(expected, rel=0.03) and r.low > 1  # worse, not 3x better as pooled
    est = iqm(agent, reps=200, seed=0)
    assert est.value == pytest.approx(np.mean(scale * [0.5, 2.0, 2.0]), rel=0.02)


def test_early_terminations_score_the_failure_value():
    s = episode_scores([0.1, None, 0.2, float("nan")], ["time_limit", "time_limit", "collision", "time_limit"], 9.0)
    assert list(s) == [0.1, 9.0, 9.0, 9.0]


def test_episode_noise_share_separates_episode_sampling_from_seed_spread():
    rng = np.random.default_rng(7)
    same_episodes = np.repeat(rng.normal(size=(4, 2, 1)), 5, axis=2)  # runs differ, their episodes do not
    assert list(episode_noise_share(same_episodes)) == [0.0, 0.0]
    no_seed_effect = rng.normal(size=(400, 1, 40))  # run scores differ only by their episodes: share ~ 1
    assert episode_noise_share(no_seed_effect)[0] == pytest.approx(1.0, abs=0.15)
    seed_effect = rng.normal(0.0, 10.0, (400, 1, 1)) + rng.normal(size=(400, 1, 10))  # (1/10) / 100
    assert episode_noise_share(seed_effect)[0] == pytest.approx(1e-3, rel=0.2)
    assert episode_noise_share(np.array([[[0.0, 1.0]], [[1.0, 0.0]]]))[0] == np.inf  # equal run means
    with pytest.raises(ValueError, match=">= 2 runs"):
        episode_noise_share(np.ones((1, 1, 5)))


def test_the_summary_states_the_episode_sampling_the_cis_leave_out():
    import pandas as pd

    from agents.experiments.study.build import _episode_noise
    from agents.experiments.study.tables import StudyResults

    rng = np.random.default_rng(8)
    rows = [{"family": "residual_sac[parra_vega_fine]", "policy_kind": "agent", "task": "FineMotion", "run": r,
             "scenario": s, "seed": 0, "episode": e, "score": r + (5.0 if s == "held_out_push" else 0.01) * x}
            for r in range(3) for s in ("randomised", "held_out_push") for e, x in enumerate(rng.normal(size=4))]
    results = StudyResults(load_study("tiny"), pd.DataFrame(rows), pd.DataFrame(), pd.DataFrame(), pd.DataFrame())
    (line,) = _episode_noise(results)
    assert "over 2 cells" in line and "its 4 episodes" in line
    assert line.index("held_out_push") < line.index("`randomised`")  # the noisy scenario comes first
    one_seed = results.episodes[results.episodes["run"] == 0]
    (line,) = _episode_noise(StudyResults(results.study, one_seed, *[pd.DataFrame()] * 3))
    assert "no agent cell" in line


def test_verdict_words_follow_the_ci():
    assert _change(Estimate(0.25, 0.2, 0.3, "")).startswith("cuts it 4")
    assert _change(Estimate(2.0, 1.5, 3.0, "")).startswith("worsens it 2")
    # a CI that excludes 1 never reads as "1× [1, …]"
    assert _change(Estimate(1.03, 1.01, 1.07, "")) == "worsens it 1.03× [1.01, 1.1]"
    assert _change(Estimate(0.97, 0.95, 0.99, "")) == "cuts it 1.03× [1.01, 1.1]"
    assert "unresolved" in _change(Estimate(0.9, 0.7, 1.1, ""))


# --- a tiny study through the embedded local Ray -------------------------------------------------
def _rows(path):
    with sqlite3.connect(path) as db:
        return db.execute("SELECT policy, task, seed, episode, scenario FROM episodes").fetchall()


def test_tiny_study_runs_resumes_and_reports(tmp_path):
    from agents.cli.study import main

    out = tmp_path / "tiny"
    assert main(["tiny", "--out", str(out), "--no-progress", "--num-cpus", "2"]) == 0
    summary = (out / "summary.md").read_text()
    assert "## FineMotion" in summary and "residual_sac[parra_vega_fine]" in summary
    assert "Episode sampling: no agent cell" in summary  # one training seed per family
    for name in ("episodes.csv", "curves.csv", "trials.csv", "figures/learning_curves.png", "figures/iqm.png",
                 "figures/profiles.png"):
        assert (out / name).is_file(), name
    rows = _rows(out / "results.sqlite")
    assert len(rows) == len(set(rows))
    study = load_study("tiny")
    per_policy = len(study.evaluation.seeds) * study.evaluation.episodes * 2  # two scenarios
    assert len(rows) == per_policy * (2 + 2)  # two baselines, two trials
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
    data["algorithms"] = {"residual_sac": {"timesteps": 3000, "seeds": [0], "curve_interval": 500},
                          "sac": {"timesteps": 3000, "seeds": [0], "curve_interval": 500}}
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
    assert len(rows) == len(set(rows)) == 1 * 2 * 2 * (2 + 2)  # 1 seed x 2 episodes x 2 scenarios x 4 policies
    with sqlite3.connect(out / "study.sqlite") as db:  # the killed session saved its totals as it went
        sessions = db.execute("SELECT wall_s, num_cpus FROM sessions ORDER BY started_at").fetchall()
    assert len(sessions) == 2 and all(wall > 0 and cpus == 2 for wall, cpus in sessions)


def test_cost_counts_only_recorded_sessions_in_overhead_and_rate():
    """Trials per hour and overhead come from the sessions' own totals; trials of unrecorded sessions are named."""
    import pandas as pd

    from agents.experiments.study.build import _cost
    from agents.experiments.study.tables import StudyResults

    trials = pd.DataFrame({"status": ["trained", "trained", "resumed"], "cpu_s": [600.0, 600.0, 300.0],
                           "curve_s": [60.0, 60.0, 30.0]})
    sessions = pd.DataFrame({"wall_s": [1800.0], "num_cpus": [2.0], "curve_s": [90.0], "train_cpu_s": [900.0],
                             "eval_cpu_s": [81.0], "ray_start_s": [4.0], "trials_run": [2]})
    results = StudyResults(study=None, episodes=pd.DataFrame(), curves=pd.DataFrame(),
                           baseline_curves=pd.DataFrame(), trials=trials)
    text = "\n".join(_cost(results, sessions))
    assert "training 22.5 core-min" in text  # all trials: (1500 - 150) s
    assert "2 trials trained in them, 4.0 trials per hour" in text  # 2 trials / 0.5 h
    assert "final evaluation 10.0%" in text  # 81 / (900 - 90)
    assert "1 trial(s) were trained in sessions that left no record" in text
    assert "no session recorded" in "\n".join(_cost(results, sessions.iloc[:0]))


@pytest.mark.parametrize("medians, expected", [
    ([1.0, 0.8, 0.7], 2000),        # starts at the level (a residual agent): below from the next point on
    ([0.9, 0.8, 0.7], 0),           # below throughout
    ([1.0, 0.8, 1.1, 0.9], 6000),   # dipped, rose again: counts from the last run below
    ([1.0, 0.8, 1.2], None),        # ends above the level: not within the budget
])
def test_steps_to_reach_is_where_the_curve_stays_below_the_level(medians, expected):
    import pandas as pd

    from agents.experiments.study.analysis import steps_to_reach

    table = pd.DataFrame({"step": [2000 * i for i in range(len(medians))][::-1], "median": medians[::-1]})
    assert steps_to_reach(table, 1.0) == expected
    assert steps_to_reach(table, None) is None
