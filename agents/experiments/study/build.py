"""Write a study's report from its output folder: summary.md, figures and CSV exports.

``make_report(study, out)`` reads only what the run stored (so it can be
re-made at any time, and a resumed study's report covers every session):
``episodes.csv`` (evaluation episodes), ``curves.csv`` (every learning-curve
episode of the trials and the baselines' curve episodes), ``trials.csv``,
``sessions.csv``, ``cost.md`` (timing) and ``summary.md`` with ``figures/*.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from agents.atomic import atomic_write_text
from agents.experiments.study.analysis import analyse_task
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.evaluation import evaluation_scenarios
from agents.experiments.study.figures import iqm_bars, learning_curves, profiles
from agents.experiments.study.report import GROUP_TITLES, unit, write_summary
from agents.experiments.study.statistics import episode_noise_share, iqm
from agents.experiments.study.tables import StudyResults, cube, load_results

METHOD = [
    "- Every policy runs the same evaluation episodes (`reset(seed = seed · 1000 + episode)`): the start state and "
    "the scenario's values are drawn from that seed, so episodes differ and comparisons are paired.",
    "- An episode's score is its headline error, or the task's `failure_value` if it ended early (collision, force "
    "limit, unstable, workspace). A run score is the mean over the episodes of one scenario.",
    "- IQM = for each scenario the interquartile mean of the run scores over runs (`rliable.metrics.aggregate_iqm`), "
    "then the mean over the group's scenarios (in the metric's units: scenarios with large errors dominate it; "
    "the ratio is the scale-free summary). 95 % CIs: "
    "rliable's stratified bootstrap (percentile), over training seeds for agents and over evaluation episodes for "
    "baselines (one run each). Ratios: each run score divided by the reference prior's mean on the same scenario, "
    "then the IQM over runs × scenarios (a prior-normalised score; IQM(row) / mean(prior) for one scenario); "
    "independent bootstrap of both (a baseline row over its episodes).",
    "- P(better than ref.): `rliable.metrics.probability_of_improvement` on negated run scores: the probability that "
    "a training seed has a lower error than the reference prior, averaged over scenarios; CI over training seeds.",
    "- Learning curves: deterministic evaluations of each trial on fixed curve episodes of its training distribution; "
    "median and interquartile range over seeds. Steps to a level: the first evaluation step from which the median "
    "stays strictly below it to the end of the budget.",
]


def _per_scenario(results: StudyResults, analyses) -> list[str]:
    lines = ["| task | scenario | group | row | IQM | episodes ended early |", "|---|---|---|---|---|---|"]
    df = results.episodes
    for a in analyses:
        u, scale = unit(a.headline)
        for g, names in evaluation_scenarios(results.study, a.task).items():
            for s in names:
                for row in a.rows:
                    c = cube(df, row.family, a.task, [s])
                    if c is None:
                        continue
                    est = iqm(c, results.study.bootstrap_reps, 0)
                    rows = df[(df["family"] == row.family) & (df["task"] == a.task) & (df["scenario"] == s)]
                    early = int((rows["termination"] != "time_limit").sum())
                    lines.append(f"| {a.task} | `{s}` | {GROUP_TITLES[g]} | `{row.family}` | "
                                 f"{est.text(scale)} {u} | {early}/{len(rows)} |")
    return lines


def _cost(results: StudyResults, sessions: pd.DataFrame) -> list[str]:
    """Core-minutes of training, learning curves and evaluation; wall time; overhead; trials per hour.

    Overhead and trials per hour come from the recorded sessions' own totals (a trial trained in a session
    that left no record, e.g. one killed before sessions were saved while running, is counted apart)."""
    t = results.trials
    done = t[t["status"].isin(["trained", "resumed"])] if len(t) else t
    all_curve = float(done["curve_s"].sum()) if len(done) else 0.0
    all_train = (float(done["cpu_s"].sum()) if len(done) else 0.0) - all_curve  # curves run inside
    lines = [f"- trials trained: {len(done)}; training {all_train / 60:.1f} core-min (CPU time, learning "
             f"curves excluded); learning-curve evaluations {all_curve / 60:.1f} min"]
    if not len(sessions):
        return lines + ["- no session recorded: no wall time, overhead or trials per hour"]
    wall = float(sessions["wall_s"].sum())
    cpus = float(sessions["num_cpus"].max())
    curve = float(sessions["curve_s"].sum())
    train = float(sessions["train_cpu_s"].sum()) - curve
    eval_cpu = float(sessions["eval_cpu_s"].sum())
    ray = float(sessions["ray_start_s"].sum())
    n = int(sessions["trials_run"].sum())
    idle = wall * cpus - train - curve - eval_cpu
    lines += [f"- {len(sessions)} recorded session(s): wall {wall / 60:.1f} min on {cpus:g} CPUs "
              f"({wall * cpus / 60:.1f} core-min available); {n} trials trained in them, "
              f"{n / (wall / 3600):.1f} trials per hour",
              f"- final evaluation {eval_cpu / 60:.1f} core-min; Ray start {ray:.1f} s",
              f"- overhead as a fraction of training in those sessions: learning curves "
              f"{curve / max(train, 1e-9):.1%}, final evaluation {eval_cpu / max(train, 1e-9):.1%}, Ray start, "
              f"scheduling and idle or busy-elsewhere cores {idle / max(train, 1e-9):.1%}; total "
              f"{(wall * cpus - train) / max(train, 1e-9):.1%}",
              "- the idle share includes the tail of the run (fewer trials left than CPUs) and CPU taken "
              "by other processes on the machine during the run"]
    if len(done) > n:
        lines.append(f"- {len(done) - n} trial(s) were trained in sessions that left no record (killed before "
                     "the runner saved sessions as it went); their CPU time is in the first line only")
    return lines


def _episode_noise(results: StudyResults) -> list[str]:
    """What the final evaluation's episode count buys: :func:`episode_noise_share` over agent cells."""
    df = results.episodes
    cells: list[tuple[float, str, str, str]] = []
    counts: set[int] = set()
    for task in results.study.tasks:
        scenarios = [s for names in evaluation_scenarios(results.study, task).values() for s in names]
        for family in sorted(df[(df["task"] == task) & (df["policy_kind"] == "agent")]["family"].unique()):
            c = cube(df, family, task, scenarios)
            if c is not None and c.shape[0] > 1 and c.shape[2] > 1:
                counts.add(c.shape[2])
                cells += [(float(v), family, task, s) for v, s in zip(episode_noise_share(c), scenarios,
                                                                       strict=True)]
    if not cells:
        return ["- Episode sampling: no agent cell with >= 2 training seeds and >= 2 episodes per scenario"]
    shares = np.array([c[0] for c in cells])
    top = ", ".join(f"`{f}` on {t} `{s}` {v:.2g}" for v, f, t, s in sorted(cells, reverse=True)[:3])
    per_run = f"{min(counts)}" if len(counts) == 1 else f"{min(counts)}-{max(counts)}"
    return [f"- Episode sampling, which the CIs leave out (they resample training seeds on the episodes every "
            f"policy shares): the variance a run score would have over other draws of its {per_run} episodes, as "
            f"a share of the variance of run scores between training seeds, is a median "
            f"{np.median(shares):.2g}, 90th percentile {np.quantile(shares, 0.9):.2g} over {len(cells)} cells "
            f"(agent family × task × scenario), largest {top}; it scales as 1 / episodes per scenario"]


def make_report(study: StudyConfig, out: str | Path, *, title: str | None = None) -> Path:
    """Write the report files of ``out`` (see the module docstring); returns ``summary.md``'s path."""
    from agents.experiments.study.runner import session_store

    out = Path(out)
    results = load_results(study, out)
    if results.episodes.empty:
        raise ValueError(f"{out} holds no evaluation episodes of study {study.name!r}: run the study first")
    analyses = [analyse_task(results, task) for task in study.tasks]
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    learning_curves(results, analyses, fig_dir)
    iqm_bars(analyses, fig_dir)
    profiles(results, analyses, fig_dir)
    with session_store(out) as store:
        sessions = store.frame()
    _export(results, sessions, out)
    atomic_write_text(out / "cost.md", "\n".join([f"# Cost of study `{study.name}`", ""]
                                                   + _cost(results, sessions)) + "\n")
    header = [study.description.strip(), "",
              f"{len(results.episodes)} evaluation episodes ({len(study.evaluation.seeds)} seeds × "
              f"{study.evaluation.episodes} episode(s) per scenario and policy). Cells: IQM [95 % CI] of the "
              "headline error and, in parentheses, its ratio to the row's reference prior [95 % CI]; setup, "
              "sample cost and method below."]
    setup = ["| algorithm | env steps | training seeds | curve interval [env steps] |", "|---|---|---|---|"]
    setup += [f"| `{a}` | {p.timesteps} | {len(p.seeds)} | {p.curve_interval} |" for a, p in study.algorithms.items()]
    setup += ["", "| task | priors | training scenario | in-distribution | held-out | failure value |",
              "|---|---|---|---|---|---|"]
    for task, plan in study.tasks.items():
        u, scale = unit(plan.headline)
        setup.append(f"| {task} | {', '.join(f'`{p}`' for p in plan.priors)} | "
                     f"{', '.join(f'`{s}`' for s in plan.train_scenarios)} | "
                     f"{', '.join(f'`{s}`' for s in plan.in_distribution)} | "
                     f"{', '.join(f'`{s}`' for s in plan.held_out)} | {plan.failure_value * scale:g} {u} |")
    setup += ["", f"Learning curves: {study.curves.episodes} fixed episodes of the training distribution "
                  f"(reset seeds {study.curves.seed} · 1000 + e). Scenario definitions: "
                  "`configs/scenarios/study.yaml`."]
    failures = [f"- trial `{r['label']}` failed: {r['error']}" for r in results.trials.to_dict("records")
                if r["status"] == "failed"] if len(results.trials) else []
    return write_summary(out, analyses, title=title or f"Study `{study.name}`: RL vs adaptive control",
                         header=header, setup=setup, per_scenario=_per_scenario(results, analyses),
                         failures=failures, method=METHOD + _episode_noise(results))


def _export(results: StudyResults, sessions: pd.DataFrame, out: Path) -> None:
    curves = pd.concat([f for f in (results.curves, results.baseline_curves) if len(f)], ignore_index=True) \
        if len(results.curves) or len(results.baseline_curves) else pd.DataFrame()
    for name, df in (("curves.csv", curves), ("trials.csv", results.trials), ("sessions.csv", sessions)):
        atomic_write_text(out / name, df.to_csv(index=False, float_format="%.17g") if len(df) else "")


__all__ = ["make_report"]
