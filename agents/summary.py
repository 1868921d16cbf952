"""``summary.md``: per policy, task and scenario, mean and 95 % CI of the headline metrics, terminations.

Read from ``episodes.csv`` (:mod:`agents.results`) with pandas. The 95 %
confidence interval of a mean over ``n`` episodes is ``mean ± t_{0.975, n−1} ·
s / √n`` (Student t from ``scipy.stats``, ``s`` the sample standard
deviation); with one episode, or episodes that are all identical, there is no
interval and the table says so. Post-transient errors and
termination counts stand beside the return (SPEC §7: a return alone hides
early terminations).

With several scenarios in the CSV the summary opens with a *degradation*
section: per task, the task's headline metric (:func:`headline_metric`:
``collision_steps`` where contact must be avoided, ``force_err_rms_post``
where a force is desired, else ``task_err_rms_post``) per scenario (rows,
nominal first) and policy (columns), with the ratio to the policy's nominal
value; the per-task tables then have a scenario column (policy × task ×
scenario).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from agents.results import EPISODES_CSV, read_episodes, read_skipped

#: (column, heading, display scale) of the summary tables; a column that is
#: empty for every row of a task is left out of that task's table.
HEADLINE_METRICS = (
    ("task_err_rms_post", "task err RMS post [mm]", 1e3),
    ("task_err_max_post", "task err max post [mm]", 1e3),
    ("force_err_rms", "force err RMS [N]", 1.0),
    ("force_err_rms_post", "force err RMS post [N]", 1.0),
    ("force_err_max_post", "force err max post [N]", 1.0),
    ("force_max", "max force [N]", 1.0),
    ("collision_steps", "collision steps", 1.0),
    ("min_clearance", "min clearance [mm]", 1e3),
    ("return", "return", 1.0),
)
#: Shown only for tasks where contact must be avoided (``min_clearance`` not empty).
CLEARANCE_METRICS = ("collision_steps", "min_clearance")

def mean_ci(values: Iterable[float]) -> tuple[float, float | None, int]:
    """``(mean, 95 % CI half-width, n)`` of the finite values (NaN if none).

    The half-width is Student t's (``scipy.stats.t``), ``None`` when it does not exist: one value, or
    values that are all equal (identical episodes: a CI from copies of one episode would be ± 0)."""
    from scipy import stats

    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return math.nan, None, 0
    if n == 1 or np.all(x == x[0]):
        return float(x.mean()), None, n
    sem = float(x.std(ddof=1)) / math.sqrt(n)
    return float(x.mean()), float(stats.t.ppf(0.975, n - 1)) * sem, n


def aggregate(df: Any) -> list[dict[str, Any]]:
    """One record per (task, policy, scenario): n, termination counts and ``(mean, ci, n)`` per headline metric."""
    records = []
    if "scenario" not in df:
        df = df.assign(scenario="nominal")
    for (task, policy, scenario), g in df.groupby(["task", "policy", "scenario"], sort=True):
        rec: dict[str, Any] = {"task": task, "policy": policy, "scenario": scenario,
                               "policy_kind": g["policy_kind"].iloc[0],
                               "episodes": len(g), "terminations": g["termination"].value_counts().to_dict()}
        for col, _, _ in HEADLINE_METRICS:
            rec[col] = mean_ci(g[col].tolist()) if col in g else (math.nan, None, 0)
        records.append(rec)
    return records


def write_summary(out_dir: str | Path, csv_path: str | Path | None = None, title: str = "Evaluation summary",
                  errors: Iterable[Mapping[str, Any]] = (), notes: Iterable[str] = ()) -> Path:
    """Write ``<out_dir>/summary.md`` from the CSV (default ``<out_dir>/episodes.csv``); returns its path."""
    out = Path(out_dir)
    csv_path = Path(csv_path) if csv_path else out / EPISODES_CSV
    df = read_episodes(csv_path)
    lines = [f"# {title}", "",
             f"From `{csv_path.name}`: {len(df)} episodes, {df['policy'].nunique()} policies, "
             f"{df['task'].nunique()} tasks. Cells are mean ± 95 % CI half-width over episodes "
             "(Student t); a cell without `±` has no CI: a single episode, or episodes that are all identical "
             "(a CI from copies of one episode would mean nothing). Post = after the task's transient time.", ""]
    lines += [f"- {n}" for n in notes] + ([""] if notes else [])
    records = aggregate(df) if len(df) else []
    scenarios = scenario_order({r["scenario"] for r in records})
    several = len(scenarios) > 1
    if several:
        lines += _degradation_section(records, scenarios)
    for task in sorted({r["task"] for r in records}):
        lines += _task_table(task, [r for r in records if r["task"] == task], scenarios if several else None)
    lines += _skipped_section(out, df)
    lines += _errors_section(errors)
    path = out / "summary.md"
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def scenario_order(names: Iterable[str]) -> list[str]:
    """``names`` with ``nominal`` first, then in :func:`constrained_envs.scenarios.scenario_names` order
    (suite order), unknown names last (sorted)."""
    try:
        from constrained_envs.scenarios import scenario_names

        known = {n: i for i, n in enumerate(scenario_names())}
    except Exception:  # scenario files unreadable: alphabetical
        known = {}
    return sorted(set(names), key=lambda n: (n != "nominal", known.get(n, len(known)), n))


def headline_metric(records: list[dict[str, Any]]) -> tuple[str, str, float]:
    """The degradation metric of a task from its records: ``collision_steps`` where contact must be
    avoided (``min_clearance`` has values), ``force_err_rms_post`` where a force is desired, else
    ``task_err_rms_post``; as ``(column, heading, display scale)``."""
    by_col = {c: (c, h, s) for c, h, s in HEADLINE_METRICS}
    if any(r["min_clearance"][2] for r in records):
        return by_col["collision_steps"]
    if any(r["force_err_rms_post"][2] for r in records):
        return by_col["force_err_rms_post"]
    return by_col["task_err_rms_post"]


def _degradation_section(records: list[dict[str, Any]], scenarios: list[str]) -> list[str]:
    out = ["## Degradation by scenario", "",
           "Per task: its headline metric (mean over episodes) per scenario and policy; `×r` is the ratio "
           "to the policy's nominal value (none when nominal is 0 or missing). `*`: some episodes ended before "
           "the time limit (collision, force limit, workspace, unstable; counts in the per-task tables); `n/a "
           "(reason)`: every episode ended before the metric's window. `–`: not run (the policy cannot serve "
           "the task, or the scenario has no effect on it).", ""]
    for task in sorted({r["task"] for r in records}):
        recs = [r for r in records if r["task"] == task]
        col, heading, scale = headline_metric(recs)
        policies = sorted({r["policy"] for r in recs},
                          key=lambda p: (next(r["policy_kind"] for r in recs if r["policy"] == p) != "baseline", p))
        cell = {(r["policy"], r["scenario"]): r[col] for r in recs}
        ends = {(r["policy"], r["scenario"]): r["terminations"] for r in recs}
        n = sorted({r["episodes"] for r in recs})
        out += [f"### {task}: {heading}", "", f"Episodes per cell: {', '.join(map(str, n))}.", "",
                "| scenario | " + " | ".join(f"`{p}`" for p in policies) + " |",
                "|---|" + "---|" * len(policies)]
        for scn in [s for s in scenarios if any((p, s) in cell for p in policies)]:
            cells = []
            for p in policies:
                if (p, scn) not in cell:
                    cells.append("–")
                    continue
                mean, _, k = cell[(p, scn)]
                text = _cell(mean, None, k, scale)
                early = {t: c for t, c in ends[(p, scn)].items() if t != "time_limit"}
                if text == "n/a" and early:
                    text += f" ({max(early, key=early.get)})"
                nominal = cell.get((p, "nominal"))
                if scn != "nominal" and nominal is not None and nominal[2] and math.isfinite(mean) \
                        and math.isfinite(nominal[0]) and nominal[0] > 0:
                    text += f" ×{_ratio(mean / nominal[0])}"
                if early and not text.startswith("n/a"):
                    text += " *"
                cells.append(text)
            out.append(f"| {scn} | " + " | ".join(cells) + " |")
        out.append("")
    return out


def _ratio(r: float) -> str:
    return f"{r:.2f}" if r < 10 else f"{r:.0f}"


def _task_table(task: str, records: list[dict[str, Any]], scenarios: list[str] | None = None) -> list[str]:
    rank = {s: i for i, s in enumerate(scenarios or [])}
    records = sorted(records, key=lambda r: (r["policy_kind"] != "baseline", r["policy"],
                                             rank.get(r["scenario"], len(rank))))
    cols = [(c, h, s) for c, h, s in HEADLINE_METRICS if any(r[c][2] for r in records)]
    if all(r["force_max"][0] == 0 for r in records):  # no surface, nothing touched
        cols = [m for m in cols if m[0] != "force_max"]
    if not any(r["min_clearance"][2] for r in records):
        cols = [m for m in cols if m[0] not in CLEARANCE_METRICS]
    head = ["policy", "kind"] + (["scenario"] if scenarios else []) + ["n"] + [h for _, h, _ in cols] \
        + ["terminations"]
    out = [f"## {task}{_transient_note(task)}", "",
           "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in records:
        n = r["episodes"]
        cells = [f"`{r['policy']}`", r["policy_kind"]] + ([r["scenario"]] if scenarios else []) \
            + [f"{n}" if n > 1 else "1 (no CI)"]
        cells += [_cell(*r[c], scale=s) for c, _, s in cols]
        cells.append(", ".join(f"{k}: {v}" for k, v in sorted(r["terminations"].items())))
        out.append("| " + " | ".join(cells) + " |")
    return out + [""]


def _cell(mean: float, ci: float | None, n: int, scale: float = 1.0) -> str:
    if n == 0 or not math.isfinite(mean):
        return "n/a"
    mean = mean * scale + 0.0  # no "-0"
    if ci is None:
        return f"{mean:.4g}"
    return f"{mean:.4g} ± {ci * scale:.2g}"


def _transient_note(task: str) -> str:
    try:
        from constrained_envs.tasks import make_task

        return f" (transient {make_task(task).config.transient_time:g} s)"
    except Exception:  # a task renamed since the CSV was written: no note
        return ""


def _skipped_section(out: Path, df: Any) -> list[str]:
    have = set(zip(df["policy"], df["task"])) if len(df) else set()
    have3 = set(zip(df["policy"], df["task"], df["scenario"])) if len(df) else set()
    records = read_skipped(out)
    skipped = [s for s in records if not s["scenario"] and (s["policy"], s["task"]) not in have]
    by_scenario: dict[tuple[str, str], tuple[str, list[str]]] = {}
    for s in records:
        if s["scenario"] and (s["policy"], s["task"], s["scenario"]) not in have3:
            by_scenario.setdefault((s["task"], s["scenario"]), (s["reason"], []))[1].append(s["policy"])
    lines: list[str] = []
    if skipped:
        lines += ["## Skipped", "", "Policies that cannot serve a task (no rows for the pair):", "",
                  "| policy | task | reason |", "|---|---|---|"]
        lines += [f"| `{s['policy']}` | {s['task']} | {_md(s['reason'])} |" for s in skipped]
        lines.append("")
    if by_scenario:
        lines += ["## Scenarios not run", "", "Scenarios without effect on a task (not evaluated there):", "",
                  "| task | scenario | policies | reason |", "|---|---|---|---|"]
        rank = {n: i for i, n in enumerate(scenario_order({k[1] for k in by_scenario}))}
        for (task, scn) in sorted(by_scenario, key=lambda k: (k[0], rank[k[1]])):
            reason, policies = by_scenario[(task, scn)]
            lines.append(f"| {task} | {scn} | {len(policies)} | {_md(reason)} |")
        lines.append("")
    return lines


def _errors_section(errors: Iterable[Mapping[str, Any]]) -> list[str]:
    errors = list(errors)
    if not errors:
        return []
    lines = ["## Failed episodes (this run)", "", "| policy | task | scenario | seed | episode | error |",
             "|---|---|---|---|---|---|"]
    lines += [f"| `{e['policy']}` | {e['task']} | {e.get('scenario', '')} | {e['seed']} | {e['episode']} | "
              f"{_md(e['error'])} |" for e in errors]
    return lines + [""]


def _md(text: Any) -> str:
    """First line of ``text``, safe inside a Markdown table cell."""
    lines = str(text).splitlines() or [""]
    return lines[0].replace("|", "\\|")
