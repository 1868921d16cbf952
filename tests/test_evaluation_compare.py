"""constrained-compare: planning every baseline and resuming training, the agents' verdicts against their
prior and the best baseline, and the main job in a fresh folder checked against the committed one. The
evaluate CLI is in test_evaluation_evaluate.py."""

from __future__ import annotations

import sys
from pathlib import Path

from agents.cli import compare
from agents.experiments.compare import plan, training, verdicts
from agents.results import CSV_COLUMNS


# --- constrained-compare (planning only: the sweep itself is the main job) -----------------------------------------
def test_compare_plans_every_baseline_and_resumes_training(tmp_path):
    budget = plan.BUDGETS["smoke"]
    jobs, _ = plan.baseline_jobs(budget, tmp_path)
    from baselines import controller_names

    labels = {j.spec.label for j in jobs}
    assert set(controller_names()) <= labels
    assert all(label.split("@")[0] in controller_names() for label in labels)
    algo, task, seed, run_dir = plan.training_runs(budget, tmp_path)[0]
    cmd = training.train_command(algo, task, seed, run_dir, 100)
    assert cmd[:3] == [sys.executable, "-m", "agents.cli.train"]  # the installed package, not a repository path
    assert "--timesteps" in cmd and "--resume" not in cmd
    (run_dir / "checkpoints").mkdir(parents=True)
    (run_dir / "checkpoints" / "rl_model_50_steps.zip").write_bytes(b"")
    assert "--resume" in training.train_command(algo, task, seed, run_dir, 100)
    (run_dir / "model.zip").write_bytes(b"")
    assert training.train_command(algo, task, seed, run_dir, 100) is None


def _write_run_config(run_dir: Path, algo: str, task: str) -> None:
    """The ``config.yaml`` that ``constrained-train`` would write for ``algo`` on ``task`` (defaults)."""
    from agents.config_resolution import RunOptions, resolve_config
    from agents.run_dir import write_config
    from agents.specs import env_id_of

    write_config(run_dir, resolve_config(algo, env_id_of(task), RunOptions()))


def test_compare_agent_verdicts_against_prior_and_best_baseline(tmp_path):
    import pandas as pd

    budget = plan.BUDGETS["smoke"]
    runs = [r for r in plan.training_runs(budget, tmp_path) if r[0] == "residual_sbx_sac" and r[1] == "WallPolish"]
    algo, task, _, run_dir = runs[0]
    run_dir.mkdir(parents=True)
    _write_run_config(run_dir, algo, task)
    assert "parra_vega_force" in (run_dir / "config.yaml").read_text()  # the zoo entry's prior
    label = f"{algo}/{run_dir.name}"
    rows = [  # policy, kind, task err post (m), force err, force err post (N)
        ("parra_vega_force", "baseline", 0.001, 1.0, 0.002),
        ("slotine_li", "baseline", 0.0005, 12.0, 10.0),
        (label, "agent", 0.001, 0.5, 0.004),
    ]
    df = pd.DataFrame([{"policy": p, "policy_kind": k, "task": task, "scenario": "nominal", "seed": 0, "episode": 0,
                        "task_err_rms_post": e, "force_err_rms": f, "force_err_rms_post": fp,
                        "termination": "time_limit"} for p, k, e, f, fp in rows])
    df.reindex(columns=list(CSV_COLUMNS)).to_csv(tmp_path / "episodes.csv", index=False)
    (line,) = verdicts.agent_verdicts(tmp_path, budget, "nominal")
    assert line.startswith(f"`{label}` on WallPolish")
    assert "prior `parra_vega_force` 1, -50%" in line  # force_err_rms: 0.5 vs the prior's 1.0
    assert "fails within the budget (force_err_rms_post" in line  # 0.004 N > 0.002 N of the best baseline
    df.loc[df["policy"] == label, "force_err_rms_post"] = 0.001
    df.reindex(columns=list(CSV_COLUMNS)).to_csv(tmp_path / "episodes.csv", index=False)
    (line,) = verdicts.agent_verdicts(tmp_path, budget, "nominal")
    assert "matches or beats the best baseline on force_err_rms_post" in line


def test_compare_agent_without_the_primary_error_fails_without_crashing(tmp_path):
    """An agent whose episodes all end before the post-transient window has no primary error: it fails."""
    import pandas as pd

    budget = plan.BUDGETS["smoke"]
    nan = float("nan")
    rows = []  # policy, kind, task, task err post (m), force err, force err post (N), termination
    for task, force in (("WallPolish", 1.0), ("FineMotion", nan)):
        algo, _, _, run_dir = next(r for r in plan.training_runs(budget, tmp_path) if r[:2] == ("sbx_sac", task))
        run_dir.mkdir(parents=True)
        _write_run_config(run_dir, algo, task)
        rows += [("pd", "baseline", task, 0.001, force, force, "time_limit"),
                 (f"{algo}/{run_dir.name}", "agent", task, nan, 20 * force, nan, "collision")]
    pd.DataFrame([{"policy": p, "policy_kind": k, "task": t, "scenario": "nominal", "seed": 0, "episode": 0,
                   "task_err_rms_post": e, "force_err_rms": f, "force_err_rms_post": fp, "termination": end}
                  for p, k, t, e, f, fp, end in rows]).reindex(columns=list(CSV_COLUMNS)).to_csv(
        tmp_path / "episodes.csv", index=False)
    wall, fine = verdicts.agent_verdicts(tmp_path, budget, "nominal")
    assert "force_err_rms 20 N (best baseline `pd` 1)" in wall  # shown, but not the primary error
    assert wall.endswith("terminations collision: 1; fails within the budget (no force_err_rms_post: every episode "
                         "ended before the post-transient window)")
    assert fine == ("`sbx_sac/FineMotion_0` on FineMotion: terminations collision: 1; fails within the budget "
                    "(no task_err_rms_post: every episode ended before the post-transient window)")


def test_main_job_works_in_a_fresh_folder_and_checks_itself_against_the_committed_one(tmp_path):
    """The main job never reads the committed results, reports file by file whether it reproduced them,
    and writes into the committed folder only with --update-committed."""
    committed = tmp_path / "committed"
    args = ["--budget", "smoke", "--skip-training", "--workers", "1", "--no-progress", "--committed", str(committed)]
    assert compare.main([*args, "--out", str(tmp_path / "a"), "--update-committed"]) == 0
    files = sorted(p.name for p in committed.iterdir())
    assert {"episodes.csv", "summary.md", "skipped.csv"} <= set(files) and any(f.endswith(".png") for f in files)
    before = {p.name: p.read_bytes() for p in committed.iterdir()}
    assert compare.main([*args, "--out", str(tmp_path / "b")]) == 0
    assert {p.name: p.read_bytes() for p in committed.iterdir()} == before  # untouched without the option
    report = (tmp_path / "b" / "reproduction.md").read_text()
    assert "**reproduced**" in report, report
    # a changed committed cell is found and named
    import pandas as pd

    from agents.experiments.committed_check import compare_folders

    csv = committed / "episodes.csv"
    df = pd.read_csv(csv, dtype=str, keep_default_na=False)
    df.loc[0, "return"] = "123.0"
    df.to_csv(csv, index=False)
    check = compare_folders(tmp_path / "b", committed, ["episodes.csv"],
                            keys={"episodes.csv": ("policy", "task", "seed", "episode", "scenario")},
                            ignore_columns=("wall_clock_s",))
    assert not check.reproduced and "`return`: 1 of" in "\n".join(check.lines())
    assert compare.main([*args, "--out", str(committed)]) == 2  # never works in the committed folder
