"""What the main job runs: its budgets, the baseline evaluation jobs, the training runs and their evaluation jobs."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from agents.specs import Job, PolicySpec, parse_policy, plan_jobs, task_names

#: SAC through SBX (JAX: >= 7x SB3's speed here, docs/benchmarks.md), vectorised PPO; longest first
ALGOS = ("ppo", "sbx_sac", "residual_sbx_sac")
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
    # Three training seeds, so that a fresh run's agents are judged against the committed run's
    # interval over seeds (agents/experiments/agent_check.py). Measured rates (docs/benchmarks.md):
    # SBX SAC ~2k env steps per CPU-s, residual SBX SAC ~1.3k, PPO ~3.4k.
    "small": Budget({"sbx_sac": 60_000, "residual_sbx_sac": 30_720, "ppo": 204_800}, (0, 1, 2), (0, 1, 2), 1),
    # A fair comparison: pure SAC needs >= 100k, PPO >= 300k env steps; residual SAC is near its best after 30k.
    "full": Budget({"sbx_sac": 300_032, "residual_sbx_sac": 100_032, "ppo": 1_003_520}, (0, 1, 2, 3, 4),
                   (0, 1, 2), 2),
    # seconds: checks the plumbing (training shorter than the warm-up: residual SAC equals its prior)
    "smoke": Budget({"sbx_sac": 320, "residual_sbx_sac": 320, "ppo": 4096}, (0,), (0,), 1),
}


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


def training_runs(budget: Budget, out: Path) -> list[tuple[str, str, int, Path]]:
    """``(algo, task, seed, run directory)`` of every training run of ``budget``."""
    return [(algo, task, seed, out / "runs" / algo / f"{task}_{seed}")
            for algo in ALGOS for task in TRAIN_TASKS for seed in budget.train_seeds]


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


def with_first_traces(jobs: list[Job], budget: Budget) -> list[Job]:
    """Record the trace of the first episode of each policy and task only, on the first scenario (plots)."""
    first = budget.eval_seeds[0]
    scenario = jobs[0].scenario if jobs else "nominal"
    return [replace(j, record_trace=j.seed == first and j.episode == 0 and j.scenario == scenario) for j in jobs]


__all__ = ["ALGOS", "BUDGETS", "COMMITTED", "REPORT_FILES", "SCENARIO", "TRAIN_TASKS", "Budget", "agent_jobs",
           "baseline_jobs", "training_runs", "with_first_traces"]
