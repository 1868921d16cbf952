"""Every number of one task: the primary cells, the held-out fault check, the learning curves, the
ablations and the gain sets, from the rows of a study (:func:`analyse_task`).

Rows: each baseline row present (every controller and gain set), then each
agent row (``<family>`` or ``<family>[<prior>]``) in the study's family order.
References: ``prior`` — a residual row's own prior
(:func:`~agents.experiments.study.references.residual_reference`); ``best`` —
the task's best tuned analytical controller
(:func:`~agents.experiments.study.references.best_tuned_controller`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from agents.experiments.study.analysis import HELD_OUT, Cell, TaskStats, cell, compare
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.learning import CurveAnalysis, task_curves
from agents.experiments.study.references import BestController, best_tuned_controller, residual_reference
from agents.experiments.study.statistics import Estimate, geometric_mean, ratio
from agents.experiments.study.tables import StudyRows, TaskRows, task_rows
from agents.experiments.study.trials import family_name


@dataclass(frozen=True)
class AgentRow:
    """An agent row of a task: its family, algorithm, prior (``None``: pure RL) and references."""

    row: str
    family: str
    algo: str
    prior: str | None
    references: dict[str, str]


@dataclass
class FaultCheck:
    """A held-out fault's effect on a reference controller's error against the no-fault control."""

    controller: str
    scenario: str
    difference: Estimate  # error(fault) - error(control), SI unit of the headline
    ratio: Estimate  # error(fault) / error(control)

    @property
    def measurable(self) -> bool:
        return self.difference.low > 0 or self.difference.high < 0


@dataclass
class Ablation:
    """A variant family against the family it varies (same algorithm and tuning source) on one task."""

    variant: str  # row
    source: str  # row
    what: str  # "reward clipped (source: dense)", "overrides gradient_steps=2"
    cells: dict[str, Estimate]  # by scenario (and HELD_OUT): error ratio variant / source


@dataclass
class TaskFindings:
    task: str
    headline: str
    data: TaskRows
    best: BestController
    agents: list[AgentRow]
    cells: list[Cell]
    faults: list[FaultCheck]
    curves: CurveAnalysis
    ablations: list[Ablation]
    gains: dict[str, dict[str, Estimate]] = field(default_factory=dict)  # row -> scenario -> error


def agent_rows(study: StudyConfig, task: str, best: str) -> list[AgentRow]:
    """The agent rows of ``task`` in the study's family order, with their references."""
    out = []
    for family, plan in study.agents.items():
        for prior in study.tasks[task].priors if plan.residual else [None]:
            refs = {"prior": residual_reference(prior)} if prior else {}
            out.append(AgentRow(family_name(family, prior), family, plan.algo, prior, {**refs, "best": best}))
    return out


def scenario_columns(data: TaskRows) -> list[str]:
    """The scenarios of the primary table, then the held-out aggregate (with two or more held-out faults)."""
    return data.scenarios + ([HELD_OUT] if len(data.groups["held_out"]) >= 2 else [])


def held_out_summary(data: TaskRows) -> str | None:
    """Where the held-out answer is read: the aggregate, the only held-out fault, or ``None`` (no fault)."""
    faults = data.groups["held_out"]
    return HELD_OUT if len(faults) >= 2 else faults[0] if faults else None


def fault_checks(stats: TaskStats, controllers: list[str]) -> list[FaultCheck]:
    """Each held-out scenario against ``control`` for each controller row (paired: same episodes)."""
    data = stats.data
    c = data.scenarios.index(data.groups["control"][0])
    out = []
    for controller in controllers:
        if controller not in data.values:
            continue
        point, draws = stats.error(controller)
        for s in data.groups["held_out"]:
            k = data.scenarios.index(s)
            diff = Estimate.of(float(point[k] - point[c]), draws[:, k] - draws[:, c])
            rel = Estimate.of(float(ratio(point[k], point[c])), ratio(draws[:, k], draws[:, c]))
            out.append(FaultCheck(controller, s, diff, rel))
    return out


def ablation_pairs(study: StudyConfig) -> list[tuple[str, str, str]]:
    """``(variant family, source family, what differs)``: families of one algorithm whose hyperparameters
    come from the same tuning (``tuning: <source>``, or both ``none``) and that differ in reward or
    overrides. The source is the family the variant's tuning names (for ``none``: the one with the dense
    reward and no overrides)."""
    out = []
    for family, plan in study.agents.items():
        source = study.tuned_family(family)
        if source is None:
            plain = [f for f, p in study.agents.items() if p.algo == plan.algo and p.tuning == "none"
                     and p.reward == "dense" and not p.overrides and f != family]
            source = plain[0] if plain else None
        if source is None or source == family:
            continue
        src = study.agents[source]
        diffs = []
        if plan.reward != src.reward:
            diffs.append(f"reward {plan.reward} (source: {src.reward})")
        if plan.overrides != src.overrides:
            diffs.append("overrides " + (", ".join(plan.overrides) or "none")
                         + f" (source: {', '.join(src.overrides) or 'none'})")
        if plan.timesteps != src.timesteps:
            diffs.append(f"budget {plan.timesteps} env steps (source: {src.timesteps})")
        if diffs:
            out.append((family, source, "; ".join(diffs)))
    return out


def _ablations(study: StudyConfig, stats: TaskStats, task: str) -> list[Ablation]:
    out = []
    for variant, source, what in ablation_pairs(study):
        priors = study.tasks[task].priors if study.agents[variant].residual else [None]
        for prior in priors:
            v, s = family_name(variant, prior), family_name(source, prior)
            if v not in stats.data.values or s not in stats.data.values:
                continue
            cells = {}
            for scenario in scenario_columns(stats.data):
                ks = _indices(stats.data, scenario)
                cells[scenario] = compare(stats, v, s, ks, claim=False).ratio
            out.append(Ablation(v, s, what, cells))
    return out


def _indices(data: TaskRows, scenario: str) -> list[int]:
    names = data.groups["held_out"] if scenario == HELD_OUT else [scenario]
    return [data.scenarios.index(s) for s in names]


def _gains(stats: TaskStats, baselines: list[str]) -> dict[str, dict[str, Estimate]]:
    """Every baseline row's error per scenario and held-out aggregate (for the gain-set table)."""
    out = {}
    for row in baselines:
        out[row] = {}
        for scenario in scenario_columns(stats.data):
            ks = _indices(stats.data, scenario)
            point, draws = stats.error(row)
            if scenario == HELD_OUT:
                out[row][scenario] = Estimate.of(float(geometric_mean(point[ks], 0)), geometric_mean(draws[:, ks], 1))
            else:
                out[row][scenario] = Estimate.of(float(point[ks[0]]), draws[:, ks[0]])
    return out


def analyse_task(rows: StudyRows, task: str, seed: int = 0) -> TaskFindings:
    """Every number of ``task`` (see the module docstring); the verdicts are set later by
    :func:`~agents.experiments.study.analysis.decide` over all tasks."""
    study = rows.study
    data = task_rows(rows, task)
    best = best_tuned_controller(rows, task)
    if best.row not in data.values:
        raise ValueError(f"{task}: the best tuned controller {best.row} is not fully evaluated yet "
                         f"({[x for x in data.incomplete if x.startswith(best.row)]}): run the study to finish it")
    stats = TaskStats(data, study.bootstrap_reps, seed)
    planned = agent_rows(study, task, best.row)
    agents = [a for a in planned if a.row in data.values]
    baselines = sorted(set(data.values) - {a.row for a in planned})
    cells = []
    for scenario in scenario_columns(data):
        cells += [cell(stats, b, scenario, {"best": best.row}, claim=False) for b in baselines]
        cells += [cell(stats, a.row, scenario, a.references, claim=True) for a in agents]
    controllers = list(dict.fromkeys([residual_reference(p) for p in study.tasks[task].priors] + [best.row]))
    curves = CurveAnalysis(task_curves(rows.curves, task, study.curves.episodes), study.curves.episodes,
                           study.bootstrap_reps, seed)
    return TaskFindings(task, study.tasks[task].headline, data, best, agents, cells,
                        fault_checks(stats, controllers), curves, _ablations(study, stats, task),
                        _gains(stats, baselines))


__all__ = ["Ablation", "AgentRow", "FaultCheck", "TaskFindings", "ablation_pairs", "agent_rows", "analyse_task",
           "fault_checks", "held_out_summary", "scenario_columns"]
