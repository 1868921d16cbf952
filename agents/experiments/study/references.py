"""What each row of a study is compared with, chosen without looking at evaluation data.

* :func:`residual_reference`: a residual agent's own prior, with the gains it
  trained on. The one place that says which gain set that is.
* :func:`best_tuned_controller`: per task, the analytical controller whose
  tuning objective (``tuning.csv``: the mean capped headline error on the
  tuning episodes, disjoint from every evaluation episode) is lowest; its row
  is ``<controller>@tuned``. A study without tuning takes instead the baseline
  row with the lowest mean score on the learning-curve episodes (the training
  distribution on fixed seeds, also disjoint from the evaluation episodes).
  Ties go to the name first in alphabetical order.
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.experiments.study.tables import StudyRows


def residual_reference(prior: str) -> str:
    """The baseline row a residual agent trained on ``prior`` is compared with: the prior as it trained
    on it. The study trains residual agents on the prior's default gain set (row ``<prior>``)."""
    return prior


@dataclass(frozen=True)
class BestController:
    """The task's best tuned analytical controller: its ``row``, the ``objective`` that chose it (SI
    unit of the headline) and ``basis``, a sentence saying how it was chosen."""

    row: str
    objective: float
    basis: str


def best_tuned_controller(rows: StudyRows, task: str) -> BestController:
    """The reference every row of ``task`` is compared with (see the module docstring); ``ValueError``
    when the study has neither a complete controller tuning nor baseline curve rows for ``task``."""
    if rows.study.tuning is not None:
        return _by_tuning(rows, task)
    return _by_curves(rows, task)


def _by_tuning(rows: StudyRows, task: str) -> BestController:
    t = rows.tuning
    if t.empty:
        raise ValueError(f"{task}: tuning.csv holds no trial: the best tuned controller cannot be chosen")
    done = t[(t["kind"] == "controller") & (t["task"] == task) & (t["state"] == "COMPLETE")]
    if done.empty:
        raise ValueError(f"{task}: tuning.csv holds no complete controller trial")
    best = done.groupby("name")["value"].min()
    name = min(best.index, key=lambda n: (best[n], n))
    row = f"{name}@tuned"
    if not (rows.episodes["row"] == row).any():
        raise ValueError(f"{task}: the best tuned controller {name} has no evaluation rows ({row}) yet")
    trials = int(t[(t["kind"] == "controller") & (t["task"] == task) & (t["name"] == name)].shape[0])
    return BestController(row, float(best[name]), f"lowest tuning objective of {len(best)} tuned controllers "
                                                  f"(best of {trials} trials: {best[name]:.4g})")


def _by_curves(rows: StudyRows, task: str) -> BestController:
    c = rows.curves
    if c.empty:
        raise ValueError(f"{task}: no tuning and no curve rows: no reference controller can be chosen")
    base = c[(c["task"] == task) & (c["policy_kind"] == "baseline")]
    if base.empty:
        raise ValueError(f"{task}: no baseline curve rows: no reference controller can be chosen")
    level = base.groupby("row")["score"].mean()
    name = min(level.index, key=lambda n: (level[n], n))
    return BestController(name, float(level[name]), f"no tuning: lowest mean score of {len(level)} baseline rows "
                                                    "on the learning-curve episodes")


__all__ = ["BestController", "best_tuned_controller", "residual_reference"]
