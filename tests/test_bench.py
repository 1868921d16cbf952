"""constrained-bench (agents/cli/bench.py, agents/experiments/bench): its documented columns, where it
writes, and that only --update-committed after a complete run touches the committed files (no timing
assertions)."""

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agents.cli import bench
from agents.experiments.bench import all_tasks, report
from agents.experiments.bench.rows import COLUMNS, Row
from agents.experiments.bench.training import SETUPS, TrainingSetup, training_rate

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = (report.COMMITTED_CSV, report.COMMITTED_DOC)


def _copy_committed(tmp_path):
    for rel in COMMITTED:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, tmp_path / rel)
    return {rel: (tmp_path / rel).read_bytes() for rel in COMMITTED}


def test_quick_run_writes_its_own_folder_and_leaves_the_committed_files_untouched(tmp_path):
    """Run from a copy of the committed bench files: the copies and the originals keep their bytes."""
    before = _copy_committed(tmp_path)
    originals = {rel: (ROOT / rel).read_bytes() for rel in COMMITTED}
    cmd = [sys.executable, "-m", "agents.cli.bench", "--quick", "--no-training", "--tasks", "FreeMotion",
           "--controllers", "pd"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300, cwd=tmp_path)
    assert {rel: (tmp_path / rel).read_bytes() for rel in COMMITTED} == before
    assert {rel: (ROOT / rel).read_bytes() for rel in COMMITTED} == originals
    (run,) = (tmp_path / "runs" / "bench").iterdir()  # a fresh runs/bench/<UTC time>
    with (run / "bench.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == COLUMNS
    metrics = {(r["group"], r["metric"]) for r in rows}
    assert ("physics", "physics_steps_per_s") in metrics
    assert ("env", "overhead_ratio") in metrics
    assert ("controller", "us_per_call") in metrics
    assert ("construction", "rss_per_env") in metrics
    assert all(float(r["value"]) > 0 for r in rows if r["metric"] != "rss_per_env")
    page = (run / "benchmarks.md").read_text()
    assert "Machine:" in page and "sbx-rl" in page
    assert "`constrained-bench --quick --no-training --tasks FreeMotion --controllers pd` (a quick or partial run)" \
        in page


@pytest.mark.parametrize("argv, message", [
    (["--quick", "--update-committed"], "needs a complete run"),
    (["--tasks", "FreeMotion", "--update-committed"], "needs a complete run"),
    (["--no-training", "--update-committed"], "needs a complete run"),
    (["--quick", "--out", "results/bench"], "only --update-committed writes there"),
    (["--quick", "--out", "docs"], "only --update-committed writes there"),
])
def test_partial_runs_never_reach_the_committed_files(tmp_path, monkeypatch, capsys, argv, message):
    """Refused before anything is measured (the bench would take minutes), nothing written."""
    before = _copy_committed(tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench, "run_rows", lambda options: pytest.fail("measured despite a refused option"))
    assert bench.main(argv) == 2
    assert message in capsys.readouterr().err
    assert {rel: (tmp_path / rel).read_bytes() for rel in COMMITTED} == before
    assert not (tmp_path / "runs").exists()


def test_update_committed_after_a_complete_run_copies_its_files(tmp_path, monkeypatch):
    _copy_committed(tmp_path)
    monkeypatch.chdir(tmp_path)
    row = Row("env", "x", "WallPolish", "m", 1.5, "1/s", 1)
    monkeypatch.setattr(bench, "run_rows", lambda options: [row])
    assert bench.main(["--update-committed", "--out", "runs/full"]) == 0
    for rel, name in zip(COMMITTED, ("bench.csv", "benchmarks.md")):
        assert (tmp_path / rel).read_text() == (tmp_path / "runs" / "full" / name).read_text()
    assert "| env | x | WallPolish | m | 1.5 | 1/s | 1 |" in (tmp_path / report.COMMITTED_DOC).read_text()


@pytest.mark.parametrize("argv, complete", [
    ((), True),
    (("--tasks", *all_tasks()), True),  # every task named is still complete
    (("--quick",), False),
    (("--tasks", "FreeMotion"), False),
    (("--tasks", *bench.PANDA_TASKS), False),
    (("--tasks", *[t for t in all_tasks() if t != "PandaFineMotion"]), False),
    (("--controllers", "pd"), False),
    (("--no-training",), False),
])
def test_only_everything_at_full_length_is_complete(argv, complete):
    assert bench.options_of(bench.build_parser().parse_args(list(argv))).complete() is complete


def test_the_panda_rows_come_in_the_same_run_and_write_no_results(tmp_path):
    pytest.importorskip("pinocchio")
    cmd = [sys.executable, "-m", "agents.cli.bench", "--quick", "--no-training", "--tasks", "FreeMotion",
           "PandaFreeMotion", "--controllers", "pd"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=600, cwd=tmp_path)
    assert not (tmp_path / "results").exists()
    (run,) = (tmp_path / "runs" / "bench").iterdir()
    with (run / "bench.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["task"].startswith("Panda")]
    got = {(r["group"], r["name"], r["task"], r["metric"]) for r in rows}
    assert got == {("physics", "raw_loop", "PandaFreeMotion", "physics_steps_per_s"),
                   ("env", "env_step_100hz", "PandaFreeMotion", "env_steps_per_s"),
                   ("controller", "pd", "PandaFreeMotion", "us_per_call"),
                   ("controller", "pd", "PandaFreeMotion", "hook_env_steps_per_s"),
                   *{("regressor", n, "Panda", "us_per_call") for n in ("slotine_li_regressor", "regressor_v_is_dq",
                                                                         "joint_torque_regressor")}}
    assert all(float(r["value"]) > 0 for r in rows)


def test_without_pinocchio_the_panda_rows_are_left_out_with_a_note_and_never_committed(tmp_path, monkeypatch,
                                                                                        capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench, "panda_available", lambda: False)
    monkeypatch.setattr(bench, "run_rows", lambda options: pytest.fail("measured despite a refused option"))
    assert bench.main(["--update-committed"]) == 2
    assert "and install the panda extra (pinocchio" in capsys.readouterr().err
    assert bench.main(["--quick", "--tasks", "PandaWallPolish"]) == 2
    assert "--tasks PandaWallPolish: the Panda rows need the panda extra" in capsys.readouterr().err
    options = bench.options_of(bench.build_parser().parse_args(["--quick"]))
    assert not set(options.tasks) & set(bench.PANDA_TASKS) and options.tasks
    assert "note: no Panda rows: they need the panda extra" in capsys.readouterr().err


def test_training_setups_compare_with_the_old_defaults():
    names = {s.name for s in SETUPS}
    assert all(s.baseline in names for s in SETUPS if s.baseline is not None)
    assert {s.baseline for s in SETUPS} - {None} == {"sac_today", "residual_sac_today", "ppo_today",
                                                     "residual_ppo_today"}
    assert all(not s.lean_info for s in SETUPS if s.name.endswith("_today"))  # today's envs: the full info


def test_training_rate_times_whole_rollouts_of_the_configured_setup(monkeypatch):
    setup = TrainingSetup("tiny", "sbx_sac", ("n_envs=2", "train_freq=4", "gradient_steps=2", "learning_starts=16",
                                              "batch_size=16", "policy_kwargs.net_arch=[8]",
                                              "env_kwargs.duration=0.2"), 24)
    rate, shape = training_rate(setup, quick=False)
    assert rate > 0 and shape == {"n_envs": 2, "rollout_env_steps": 8, "update_to_data": 0.25}


def test_committed_page_header_is_what_a_complete_run_writes():
    committed = (ROOT / report.COMMITTED_DOC).read_text().splitlines()
    command = committed[2].split("`")[1]
    argv = command.split()[1:]
    assert command.startswith("constrained-bench ") and "--update-committed" in argv
    assert bench.options_of(bench.build_parser().parse_args(argv)).complete()
    header = report.render_markdown([], command, complete=True).splitlines()
    assert committed[:3] == header[:3]
    assert committed[4:len(header)] == header[4:]  # the explanation, after the machine line
