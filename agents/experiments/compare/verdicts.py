"""One verdict line per trained agent of the main job: its headline errors beside its prior's and the best
baseline's."""

from __future__ import annotations

from pathlib import Path

from agents.experiments.compare.plan import SCENARIO, Budget, training_runs
from agents.results import EPISODES_CSV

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


__all__ = ["HEADLINE", "agent_verdicts"]
