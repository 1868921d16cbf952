"""The main job from its options: evaluate the baselines, train and evaluate the agents, report, check."""

from __future__ import annotations

import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from agents.experiments.compare.plan import (
    BUDGETS,
    REPORT_FILES,
    agent_jobs,
    baseline_jobs,
    with_first_traces,
)
from agents.results import EPISODES_CSV, check_header
from agents.specs import expand_scenarios, task_names


@dataclass(frozen=True)
class MainJobOptions:
    """What ``constrained-compare`` was asked: the budget name, the working and committed folders,
    the evaluation scenario or suite names, worker processes, and the switches."""

    budget: str
    out: Path
    committed: Path
    scenarios: tuple[str, ...]
    workers: int
    skip_training: bool = False
    update_committed: bool = False
    progress: bool = True


def check_options(options: MainJobOptions) -> list[str]:
    """Validate the options (``ValueError`` naming the option); the expanded scenario names."""
    if options.budget not in BUDGETS:
        raise ValueError(f"unknown budget {options.budget!r}; known: {sorted(BUDGETS)}")
    if options.out.resolve() == options.committed.resolve():
        raise ValueError(f"--out {options.out} is the committed folder: work elsewhere and use --update-committed")
    if options.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {options.workers}")
    if options.out.exists() and not options.out.is_dir():
        raise ValueError(f"--out {options.out} exists and is not a directory")
    check_header(options.out / EPISODES_CSV)
    return expand_scenarios(list(options.scenarios))


def cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its finished (waited-for) children: the training
    subprocesses and the evaluation workers."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_main_job(options: MainJobOptions) -> int:
    """Run the main job (see :mod:`agents.experiments.compare`); the exit status (1 when something failed)."""
    from agents.evaluation import run_jobs

    scenarios = check_options(options)
    budget, out = BUDGETS[options.budget], options.out
    jobs, not_run = baseline_jobs(budget, out, scenarios)
    t0, cpu0 = time.perf_counter(), cpu_seconds()
    print(f"evaluating {len({j.spec.label for j in jobs})} baseline policies on {len(task_names())} tasks "
          f"and {len(scenarios)} scenario(s)", flush=True)
    report = run_jobs(with_first_traces(jobs, budget), out, workers=options.workers, progress=options.progress,
                      not_run=not_run)
    errors = list(report.errors)
    train_failures: list[str] = []
    if not options.skip_training:
        from agents.experiments.compare.training import train_all

        train_failures = train_all(budget, out, options.workers, options.progress)
        ajobs, anot_run = agent_jobs(budget, out, scenarios)
        print(f"evaluating {len({j.spec.label for j in ajobs})} trained agents", flush=True)
        errors += run_jobs(with_first_traces(ajobs, budget), out, workers=options.workers,
                           progress=options.progress, not_run=anot_run).errors
    summary, pngs = _report(options, scenarios, errors, train_failures)
    print(f"done in {time.perf_counter() - t0:.0f} s wall, {(cpu_seconds() - cpu0) / 60:.1f} CPU-minutes: "
          f"{out / EPISODES_CSV}, {summary}, {len(pngs)} plots")
    _check_committed(options)
    for e in errors:
        print(f"FAILED {e['policy']} on {e['task']} ({e['scenario']}) seed {e['seed']} episode {e['episode']}: "
              f"{e['error']}", file=sys.stderr)
    return 1 if errors or train_failures else 0


def _report(options: MainJobOptions, scenarios: list[str], errors: list, train_failures: list[str]):
    from agents.experiments.compare.verdicts import agent_verdicts
    from agents.plots import plot_all
    from agents.summary import write_summary

    budget = BUDGETS[options.budget]
    notes = [f"budget `{options.budget}`: training steps {budget.timesteps}, training seeds "
             f"{list(budget.train_seeds)}, evaluation seeds {list(budget.eval_seeds)} x {budget.episodes} "
             f"episode(s)" + (" (training skipped)" if options.skip_training else ""),
             f"scenarios: {', '.join(scenarios)}",
             "agents are evaluated on the task they were trained on; `residual_sbx_sac` runs on its prior "
             "(configs/agents/residual_sbx_sac.yaml)"]
    notes += [f"FAILED: {f}" for f in train_failures]
    if not options.skip_training:
        notes += agent_verdicts(options.out, budget, scenarios[0])
    summary = write_summary(options.out, title="Comparison of baselines and agents", errors=errors, notes=notes)
    return summary, plot_all(options.out)


def _check_committed(options: MainJobOptions) -> None:
    from agents.experiments.agent_check import MainJobAgents
    from agents.experiments.committed_check import report_reproduction, update_committed

    # baselines cell by cell within tolerance; trained agents over training seeds (agent_check)
    report_reproduction(options.out, options.committed, REPORT_FILES,
                        keys={EPISODES_CSV: ("policy", "task", "seed", "episode", "scenario"),
                              "skipped.csv": ("policy", "task", "scenario")},
                        ignore_columns=("wall_clock_s",), agents=MainJobAgents())
    if options.update_committed:
        copied = update_committed(options.out, options.committed, REPORT_FILES)
        print(f"updated {len(copied)} file(s) in {options.committed}")


__all__ = ["MainJobOptions", "check_options", "run_main_job"]
