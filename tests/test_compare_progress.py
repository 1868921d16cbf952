"""The main job talks while it trains: each run's progress from its files, its own and the total ETA (the study's
display, driven by a plain board), a failed run reported; the CLI only parses and calls the experiments layer."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from agents.cli import compare as compare_cli
from agents.experiments.compare import plan, training
from agents.experiments.study.display import Display
from agents.experiments.study.trials import Trial


def _report(run_dir: Path, evaluations: list[int], checkpoints: list[int] = ()) -> None:
    (run_dir / "eval").mkdir(parents=True, exist_ok=True)
    np.savez(run_dir / "eval" / "evaluations.npz", timesteps=np.array(evaluations))
    (run_dir / "checkpoints").mkdir(exist_ok=True)
    for steps in checkpoints:
        (run_dir / "checkpoints" / f"rl_model_{steps}_steps.zip").write_bytes(b"")


def test_steps_done_reads_the_last_evaluation_and_checkpoint(tmp_path):
    assert training.steps_done(tmp_path) == 0
    _report(tmp_path, [500, 1000])
    assert training.steps_done(tmp_path) == 1000
    _report(tmp_path, [500, 1000], checkpoints=[1500])
    assert training.steps_done(tmp_path) == 1500


def test_a_plain_board_drives_the_display_with_each_runs_and_the_total_eta(tmp_path, capsys, monkeypatch):
    times = iter([0.0, 10.0])
    monkeypatch.setattr(training.time, "time", lambda: next(times))
    board = training.RunBoard()
    sac = Trial(family="sac", algo="sac", task="WallPolish", prior=None, seed=0, timesteps=1000, curve_interval=0)
    ppo = Trial(family="ppo", algo="ppo", task="WallPolish", prior=None, seed=0, timesteps=4000, curve_interval=0)
    board.started(sac.label, tmp_path)  # t0 = 0, no steps yet
    display = Display([sac, ppo], enabled=True, board=board, cpus=2)
    _report(tmp_path, [250])
    assert board.poll() == [sac.label]  # t = 10 s: 250 steps, 0.04 s per step
    running = display._snapshot()  # the plain board, without Ray
    assert display.trial_eta(sac.label, running) == pytest.approx(750 * 0.04)
    total, unmeasured = display.eta(running)
    assert total == pytest.approx((750 + 4000) * 0.04 / 2) and unmeasured == ["ppo"]
    display.run_progress(sac.label, running)
    line = capsys.readouterr().err.strip()
    assert line == "sac/WallPolish_0: 250/1000 env steps, ETA 0.5 min; all trials ETA ≈ 2 min", line
    display.close()


_FAKE_TRAINING = """
import sys, time
from pathlib import Path
import numpy as np
run_dir, steps = Path(sys.argv[1]), int(sys.argv[2])
(run_dir / "eval").mkdir(parents=True, exist_ok=True)
for done in (steps // 2, steps):
    np.savez(run_dir / "eval" / "evaluations.npz", timesteps=np.array([done]))
    time.sleep(0.6)
if "FineMotion" in str(run_dir):
    sys.exit(3)
(run_dir / "model.zip").write_bytes(b"")
"""


def test_train_all_shows_progress_and_reports_a_failed_run(tmp_path, capsys, monkeypatch):
    script = tmp_path / "fake_train.py"
    script.write_text(_FAKE_TRAINING)
    monkeypatch.setattr(training, "POLL_SECONDS", 0.1)

    def fake_command(algo, task, seed, run_dir, steps):
        return None if (run_dir / "model.zip").is_file() else [sys.executable, str(script), str(run_dir), str(steps)]

    monkeypatch.setattr(training, "train_command", fake_command)
    budget = plan.Budget({"sbx_sac": 200, "residual_sbx_sac": 100, "ppo": 400}, (0,), (0,), 1)
    out = tmp_path / "out"
    failures = training.train_all(budget, out, workers=2, progress=True)
    assert len(failures) == 3 and all("FineMotion" in f and "exit 3" in f for f in failures)
    text = capsys.readouterr()
    assert "training 9 of 9 runs" in text.out
    assert "sbx_sac/WallPolish_0: 100/200 env steps" in text.err  # a progress line of a running run
    assert "trial ppo/CircleConstraint_0: trained" in text.err and "FAILED" in text.err
    assert "ETA" in text.err
    again = training.train_all(budget, out, workers=2, progress=False)  # the failed ones run again
    assert sorted(again) == sorted(failures)  # (two workers: in the order they finish)


def test_the_cli_names_agree_with_the_library():
    from agents.cli.train import ALGO_NAMES
    from agents.factory import ALGOS

    assert set(compare_cli.BUDGET_NAMES) == set(plan.BUDGETS)
    assert compare_cli.SCENARIO == plan.SCENARIO and compare_cli.COMMITTED == plan.COMMITTED
    assert set(ALGO_NAMES) == set(ALGOS)
