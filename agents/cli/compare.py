"""The project's main job: every baseline on every task, then SAC, PPO and residual SAC.

    constrained-compare [--budget small|full|smoke] [--skip-training] [--out DIR] [--update-committed]
                        [--workers 2] [--scenario varied_start friction ...] [--no-progress]

1. Every registered baseline on all five tasks (a baseline that cannot serve
   a task is listed as skipped), plus ``name@paper`` wherever the baseline's
   gain file has labelled ``paper``/``stable`` sets (SPEC §3.4: report the
   paper's gains beside the stable ones).
2. Unless ``--skip-training``: trains ``sac``, ``ppo`` and ``residual_sac`` on
   WallPolish, CircleConstraint and FineMotion with ``python -m agents.cli.train`` (the
   ``constrained-train`` command; one subprocess per worker, torch at one
   thread; residual priors from ``configs/agents/residual_sac.yaml``:
   ``parra_vega_force`` on WallPolish, ``su_stepanenko`` on CircleConstraint,
   ``parra_vega_fine`` on FineMotion) into
   ``<out>/runs/<algo>/<Task>_<seed>``, under ``--scenario varied_start`` (the
   task's start perturbed at every reset). A finished run (``model.zip``) is
   reused, an interrupted one resumed.
3. Evaluates everything (on each scenario of ``--scenario``: scenario or suite
   names, default ``varied_start``, so that evaluation seeds give different
   episodes) into ``<out>/episodes.csv``, ``summary.md`` (post-transient
   errors and termination counts beside returns; with several scenarios a
   degradation table) and ``*.png``; traces of the first episode of each policy
   and task (on the first scenario) go to ``<out>/traces/`` for the plots.

Budgets (embedded defaults, :data:`BUDGETS`): ``small`` fits in 30 min on 2
cores with one process per core; ``full`` uses the step counts SPEC §7 calls a
fair comparison and three training seeds; ``smoke`` is a seconds-long check of
the plumbing.

The job works in a fresh folder (default ``runs/main/<UTC time>``; give
``--out`` an existing folder to resume it: every stage resumes) and never
reads the committed results, so it always computes every row. At the end it
compares its report files (``episodes.csv``, ``skipped.csv``, ``summary.md``,
the plots) with the committed ones (``--committed``, default
``results/compare``) and says, file by file, whether they are reproduced (and
which cells differ by how much; ``<out>/reproduction.md``). Only
``--update-committed`` writes into the committed folder. Paths are relative to
the current directory. Bad input exits with status 2 and one line ``error: ...``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from agents.evaluation import run_jobs
from agents.results import EPISODES_CSV, check_header
from agents.specs import (
    Job,
    PolicySpec,
    env_id_of,
    expand_scenarios,
    known_scenarios,
    parse_policy,
    plan_jobs,
    task_names,
)

ALGOS = ("sac", "residual_sac", "ppo")  # longest first: the pool starts them first
TRAIN_TASKS = ("WallPolish", "CircleConstraint", "FineMotion")
#: The world agents train in and everything is evaluated in by default: the task's start perturbed
#: (configs/scenarios/study.yaml), so evaluation seeds give different episodes and CIs mean something.
SCENARIO = "varied_start"
#: The committed main-job folder the run is checked against (relative to the current directory).
COMMITTED = Path("results") / "compare"
#: The report files of the main job (what is committed: traces and run directories are not).
REPORT_FILES = ("episodes.csv", "skipped.csv", "summary.md", "*.png")


@dataclass(frozen=True)
class Budget:
    """Training steps per algorithm, training seeds, evaluation seeds and episodes per seed."""

    timesteps: dict[str, int]
    train_seeds: tuple[int, ...]
    eval_seeds: tuple[int, ...]
    episodes: int


BUDGETS = {
    # Measured here: SAC [64, 64] ~175 env steps/s after its warm-up, PPO ~1k/s, one core each. Per
    # task: 60k SAC ~6 min + 30k residual SAC ~3 min + 200k PPO ~3.5 min ~ 12.5 min; three tasks on
    # two cores ~19 min, baselines and evaluation add ~2 min: ~21 min.
    "small": Budget({"sac": 60_000, "residual_sac": 30_000, "ppo": 200_000}, (0,), (0, 1, 2), 1),
    # SPEC §7: pure SAC needs >= 100k, PPO >= 300k to be fair; residual SAC is near its best after 30k.
    "full": Budget({"sac": 300_000, "residual_sac": 100_000, "ppo": 1_000_000}, (0, 1, 2), (0, 1, 2), 2),
    # seconds: checks the plumbing (training shorter than the warm-up: residual SAC equals its prior)
    "smoke": Budget({"sac": 300, "residual_sac": 300, "ppo": 256}, (0,), (0,), 1),
}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--budget", choices=sorted(BUDGETS), default="small", help="training/evaluation budget")
    p.add_argument("--skip-training", action="store_true", help="evaluate the baselines only")
    p.add_argument("--out", type=Path,
                   help="working folder (default: a fresh runs/main/<UTC time>, relative to the current directory; "
                        "give an existing one to resume it)")
    p.add_argument("--committed", type=Path, default=COMMITTED,
                   help=f"committed results to check the run against (default {COMMITTED})")
    p.add_argument("--update-committed", action="store_true",
                   help="copy the run's report files over --committed (nothing else ever writes there)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2: one per core)")
    p.add_argument("--scenario", "--scenarios", dest="scenario", nargs="+", default=[SCENARIO],
                   help=f"evaluation scenario or suite names (a suite expands to its members; default {SCENARIO}: "
                        "the task's start perturbed, the agents' training world); "
                        + known_scenarios())
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    return p


# --- baselines ---------------------------------------------------------------------------------
def baseline_jobs(budget: Budget, out: Path, scenarios: list[str] | tuple[str, ...] = ("nominal",),
                  ) -> tuple[list[Job], list[dict[str, str]]]:
    """Every baseline on every task and scenario, and ``name@paper`` where the gain file has labelled sets."""
    from baselines import controller_names, load_gains

    jobs, not_run = [], []
    tasks = list(task_names())
    for name in controller_names():
        pairs = [(parse_policy(name), tasks)]
        paper_tasks = [t for t in tasks if _has_labelled_sets(load_gains, name, t)]
        if paper_tasks:
            pairs.append((parse_policy(f"{name}@paper"), paper_tasks))
        for spec, spec_tasks in pairs:
            j, n = plan_jobs([spec], spec_tasks, list(budget.eval_seeds), budget.episodes, list(scenarios),
                             out_dir=out)
            jobs += j
            not_run += n
    return jobs, not_run


def _has_labelled_sets(load_gains, name: str, task: str) -> bool:
    try:
        load_gains(name, task, "stable")  # only a file with labelled sets accepts "stable"
        return True
    except ValueError:
        return False


# --- training ----------------------------------------------------------------------------------
def training_runs(budget: Budget, out: Path) -> list[tuple[str, str, int, Path]]:
    return [(algo, task, seed, out / "runs" / algo / f"{task}_{seed}")
            for algo in ALGOS for task in TRAIN_TASKS for seed in budget.train_seeds]


def train_command(algo: str, task: str, seed: int, run_dir: Path, steps: int) -> list[str] | None:
    """The training command for one run: None if finished, ``--resume`` if interrupted."""
    if (run_dir / "model.zip").is_file():
        return None
    cmd = [sys.executable, "-m", "agents.cli.train", "--algo", algo, "--env", env_id_of(task),
           "--seed", str(seed), "--run-dir", str(run_dir), "--no-progress-bar", "--torch-threads", "1"]
    if (run_dir / "checkpoints").is_dir() and any((run_dir / "checkpoints").glob("*.zip")):
        return cmd + ["--resume"]
    if run_dir.exists():
        cmd.append("--overwrite")  # a run that failed before its first checkpoint
    return cmd + ["--timesteps", str(steps), "--scenario", SCENARIO]


def train_all(budget: Budget, out: Path, workers: int) -> list[str]:
    """Run the training commands, ``workers`` at a time; returns failure messages."""
    runs = training_runs(budget, out)
    logs = out / "runs" / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    queue = [(r, c) for r in runs if (c := train_command(*r, budget.timesteps[r[0]])) is not None]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    running: list[tuple[tuple, subprocess.Popen, float, object]] = []
    failures: list[str] = []
    print(f"training {len(queue)} of {len(runs)} runs ({len(runs) - len(queue)} already finished), "
          f"{workers} at a time; logs in {logs}")
    while queue or running:
        while queue and len(running) < workers:
            run, cmd = queue.pop(0)
            algo, task, seed, _ = run
            log = open(logs / f"{algo}_{task}_{seed}.log", "a")
            running.append((run, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env),
                            time.perf_counter(), log))
        time.sleep(0.5)
        for item in list(running):
            run, proc, t0, log = item
            if proc.poll() is None:
                continue
            running.remove(item)
            log.close()
            algo, task, seed, run_dir = run
            took = time.perf_counter() - t0
            if proc.returncode == 0:
                print(f"  trained {algo} on {task} (seed {seed}) in {took:.0f} s")
            else:
                failures.append(f"training {algo} on {task} seed {seed} failed (exit {proc.returncode}); "
                                f"see {logs / f'{algo}_{task}_{seed}.log'}")
                print("  " + failures[-1], file=sys.stderr)
    return failures


def agent_jobs(budget: Budget, out: Path, scenarios: list[str] | tuple[str, ...] = ("nominal",),
               ) -> tuple[list[Job], list[dict[str, str]]]:
    """Jobs for every finished training run (on its own task, every scenario), and the scenarios not run."""
    jobs, not_run = [], []
    for _, task, _, run_dir in training_runs(budget, out):
        if not (run_dir / "model.zip").is_file():
            continue
        spec: PolicySpec = parse_policy(str(run_dir))
        j, n = plan_jobs([spec], [task], list(budget.eval_seeds), budget.episodes, list(scenarios), out_dir=out)
        jobs += j
        not_run += n
    return jobs, not_run


# --- main --------------------------------------------------------------------------------------
def with_first_traces(jobs: list[Job], budget: Budget) -> list[Job]:
    """Record the trace of the first episode of each policy and task only, on the first scenario (plots)."""
    first = budget.eval_seeds[0]
    scenario = jobs[0].scenario if jobs else "nominal"
    return [replace(j, record_trace=j.seed == first and j.episode == 0 and j.scenario == scenario) for j in jobs]


#: Headline errors of the agent lines: (column, unit, scale from SI).
HEADLINE = (("task_err_rms_post", "mm", 1e3), ("force_err_rms", "N", 1.0), ("force_err_rms_post", "N", 1.0))


def agent_verdicts(out: Path, budget: Budget, scenario: str = SCENARIO) -> list[str]:
    """One line per trained agent: its headline errors beside its prior's and the best baseline's.

    On ``scenario`` (the first evaluation scenario), means over episodes. The primary error is
    ``force_err_rms_post`` where a force is desired (the baselines have it),
    else ``task_err_rms_post``; an agent worse than the best baseline on it, or
    without it (every episode ended before the post-transient window), "fails
    within the budget". A residual agent's change against its prior is given in percent.
    """
    import pandas as pd

    from agents.results import read_episodes
    from agents.run_dir import load_config

    df = read_episodes(out / EPISODES_CSV)
    df = df[df["scenario"] == scenario]
    lines = []
    for algo, task, _, run_dir in training_runs(budget, out):
        label = f"{algo}/{run_dir.name}"
        rows = df[(df["policy"] == label) & (df["task"] == task)]
        if rows.empty:
            continue
        base = df[(df["policy_kind"] == "baseline") & (df["task"] == task)]
        prior = load_config(run_dir).env_kwargs.get("prior")
        primary = "force_err_rms_post" if base["force_err_rms_post"].notna().any() else "task_err_rms_post"
        parts = []
        verdict = (f"fails within the budget (no {primary}: every episode ended before the post-transient "
                   "window)")
        for column, unit, scale in HEADLINE:
            value = rows[column].mean()
            if pd.isna(value):
                continue
            means = base.groupby("policy")[column].mean().dropna()
            best = means.idxmin()
            text = f"{column} {value * scale:.3g} {unit} (best baseline `{best}` {means[best] * scale:.3g}"
            if prior in means.index:
                text += f"; prior `{prior}` {means[prior] * scale:.3g}, {value / means[prior] - 1:+.0%}"
            parts.append(text + ")")
            if column == primary:
                verdict = (f"fails within the budget ({primary} worse than the best baseline)" if value > means[best]
                           else f"matches or beats the best baseline on {primary}")
        ends = ", ".join(f"{k}: {v}" for k, v in rows["termination"].value_counts().items())
        lines.append(f"`{label}` on {task}: " + "; ".join([*parts, f"terminations {ends}", verdict]))
    return lines


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    budget = BUDGETS[args.budget]
    out: Path = args.out if args.out is not None else Path("runs") / "main" / time.strftime("%Y%m%d-%H%M%S",
                                                                                          time.gmtime())
    if out.resolve() == args.committed.resolve():
        raise ValueError(f"--out {out} is the committed folder: work elsewhere and use --update-committed")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    check_header(out / EPISODES_CSV)
    scenarios = expand_scenarios(args.scenario)
    jobs, not_run = baseline_jobs(budget, out, scenarios)
    t0 = time.perf_counter()
    progress = not args.no_progress
    print(f"evaluating {len({j.spec.label for j in jobs})} baseline policies on {len(task_names())} tasks "
          f"and {len(scenarios)} scenario(s)")
    report = run_jobs(with_first_traces(jobs, budget), out, workers=args.workers, progress=progress,
                      not_run=not_run)
    errors = list(report.errors)
    train_failures: list[str] = []
    if not args.skip_training:
        train_failures = train_all(budget, out, args.workers)
        ajobs, anot_run = agent_jobs(budget, out, scenarios)
        print(f"evaluating {len({j.spec.label for j in ajobs})} trained agents")
        errors += run_jobs(with_first_traces(ajobs, budget), out, workers=args.workers, progress=progress,
                           not_run=anot_run).errors
    from agents.plots import plot_all
    from agents.summary import write_summary

    notes = [f"budget `{args.budget}`: training steps {budget.timesteps}, training seeds "
             f"{list(budget.train_seeds)}, evaluation seeds {list(budget.eval_seeds)} x {budget.episodes} "
             f"episode(s)" + (" (training skipped)" if args.skip_training else ""),
             f"scenarios: {', '.join(scenarios)}",
             "agents are evaluated on the task they were trained on; `residual_sac` runs on its prior "
             "(configs/agents/residual_sac.yaml)"]
    notes += [f"FAILED: {f}" for f in train_failures]
    if not args.skip_training:
        notes += agent_verdicts(out, budget, scenarios[0])
    summary = write_summary(out, title="Comparison of baselines and agents", errors=errors, notes=notes)
    pngs = plot_all(out)
    print(f"done in {time.perf_counter() - t0:.0f} s: {out / EPISODES_CSV}, {summary}, {len(pngs)} plots")
    from agents.experiments.committed_check import report_reproduction, update_committed

    report_reproduction(out, args.committed, REPORT_FILES,
                        keys={EPISODES_CSV: ("policy", "task", "seed", "episode", "scenario"),
                              "skipped.csv": ("policy", "task", "scenario")},
                        ignore_columns=("wall_clock_s",))
    if args.update_committed:
        copied = update_committed(out, args.committed, REPORT_FILES)
        print(f"updated {len(copied)} file(s) in {args.committed}")
    for e in errors:
        print(f"FAILED {e['policy']} on {e['task']} ({e['scenario']}) seed {e['seed']} episode {e['episode']}: "
              f"{e['error']}",
              file=sys.stderr)
    return 1 if errors or train_failures else 0


if __name__ == "__main__":
    sys.exit(main())
