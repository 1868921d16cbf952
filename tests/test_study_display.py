"""The study's live display: counts and the ETA from measured seconds per env step (no Ray needed)."""

from __future__ import annotations

import pytest

from agents.experiments.study.display import Display
from agents.experiments.study.trials import Trial
from agents.experiments.study.work import TrialOutcome

SAC_A = Trial("sac", "sac", "WallPolish", None, 0, 1000, 100)
SAC_B = Trial("sac", "sac", "WallPolish", None, 1, 1000, 100)
PPO = Trial("ppo", "ppo", "WallPolish", None, 0, 2000, 100)


def _display() -> Display:
    return Display([SAC_A, SAC_B, PPO], enabled=False, cpus=2)


def test_no_rate_no_eta():
    d = _display()
    assert d.eta({}) == (None, []) and "ETA n/a" in d.status_line({})
    assert d.counts({}) == {"done": 0, "running": 0, "failed": 0, "pending": 3}


def test_an_unmeasured_algorithm_counts_at_the_slowest_rate_and_is_named():
    d = _display()
    d.trial_done(SAC_A, TrialOutcome(SAC_A.label, "trained", 1000, 100.0, 90.0, 1.0, None))  # 0.1 s/step
    eta, unmeasured = d.eta({})
    assert eta == pytest.approx((1000 * 0.1 + 2000 * 0.1) / 2) and unmeasured == ["ppo"]
    assert "counted at the slowest rate: ppo" in d.status_line({})


def test_a_running_trial_measures_its_algorithm():
    d = _display()
    d.trial_done(SAC_A, TrialOutcome(SAC_A.label, "trained", 1000, 100.0, 90.0, 1.0, None))
    running = {PPO.label: {"t0": 0.0, "start_steps": 0.0, "steps": 500.0, "t": 10.0}}  # 0.02 s/step
    eta, unmeasured = d.eta(running)
    assert eta == pytest.approx((1000 * 0.1 + 1500 * 0.02) / 2)
    assert unmeasured == [] and "slowest" not in d.status_line(running)
    assert d.counts(running) == {"done": 1, "running": 1, "failed": 0, "pending": 1}
