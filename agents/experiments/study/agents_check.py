"""How a fresh study's trained agents are judged against the committed study: over training seeds.

Baseline rows of ``episodes.csv`` are compared cell by cell within the
declared tolerances (:mod:`agents.experiments.committed_check`); the agent
rows cannot be (RL training amplifies any last-bit difference), so
:class:`StudyAgents` plugs the study into
:func:`agents.experiments.agent_check.judge_families`: a family is one row of
the study's tables on one scenario (``residual_sac[parra_vega_force]`` on
WallPolish under ``fault_push``); each training seed scores the mean of its
episode scores (:mod:`agents.experiments.study.scoring`: the capped headline
error, a failure scoring the task's failure value); the family reproduces
when the fresh mean over seeds lies in the committed run's prediction
interval over seeds and its verdict — whether the family's mean beats the
task's best baseline row on that scenario — is the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.scoring import scores as episode_scores


def run_of(label: str) -> tuple[str, int]:
    """``(row, training seed)`` of a trial label ``<family>/<Task>[_<prior>]_<seed>``: the row is
    ``<family>`` or ``<family>[<prior>]``."""
    family, run = label.split("/", 1)
    parts = run.split("_")
    prior = "_".join(parts[1:-1])
    return (f"{family}[{prior}]" if prior else family), int(parts[-1])


@dataclass(frozen=True)
class StudyAgents:
    """The trained-agent rows of a study's ``episodes.csv`` (see the module docstring)."""

    study: StudyConfig
    file: str = "episodes.csv"
    kind_column: str = "policy_kind"
    agent_kind: str = "agent"

    def is_agent(self, df) -> np.ndarray:
        return (df[self.kind_column] == self.agent_kind).to_numpy()

    def scores(self, df) -> tuple[dict[str, list[float]], dict[str, str]]:
        """Per family, the per-seed scores and the verdict, from one ``episodes.csv`` (text cells)."""
        import pandas as pd

        scores: dict[str, list[float]] = {}
        verdicts: dict[str, str] = {}
        for (task, scenario), g in df.groupby(["task", "scenario"]):
            plan = self.study.tasks.get(task)
            if plan is None:
                continue
            g = g.copy()
            g[plan.headline] = pd.to_numeric(g[plan.headline], errors="coerce")
            g["_score"] = episode_scores(g.to_dict("records"), plan.headline, plan.failure_value)
            agents = g[g[self.kind_column] == self.agent_kind]
            base = g[g[self.kind_column] != self.agent_kind]
            best = base.groupby("policy")["_score"].mean().min() if len(base) else np.inf
            runs: dict[str, dict[int, float]] = {}
            for policy, rows in agents.groupby("policy"):
                row, seed = run_of(str(policy))
                runs.setdefault(row, {})[seed] = float(rows["_score"].mean())
            for row, by_seed in runs.items():
                family = f"{row} on {task} [{scenario}]"
                scores[family] = [by_seed[s] for s in sorted(by_seed)]
                mean = float(np.mean(scores[family]))
                verdicts[family] = "beats the best baseline" if mean < best else "does not beat the best baseline"
        return scores, verdicts

    def judge(self, fresh, committed):
        from agents.experiments.agent_check import judge_families

        (fs, fv), (cs, cv) = self.scores(fresh), self.scores(committed)
        return judge_families(fs, cs, fresh_verdicts=fv, committed_verdicts=cv)


__all__ = ["StudyAgents", "run_of"]
