"""``summary.md``: per policy and task, mean and 95 % CI of the headline metrics, terminations.

Read from ``episodes.csv`` (:mod:`agents.results`) with pandas. The 95 %
confidence interval of a mean over ``n`` episodes is ``mean ± t_{0.975, n−1} ·
s / √n`` (Student t, ``s`` the sample standard deviation); with ``n = 1``
there is no interval and the table says so. Post-transient errors and
termination counts stand beside the return (SPEC §7: a return alone hides
early terminations).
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

# Two-sided 95 % Student-t critical values t_{0.975, df}, df = 1..30.
_T975 = (12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
         2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
         2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423)


def t_critical_975(df: int) -> float:
    """``t_{0.975, df}``: a table up to 30, then the Cornish-Fisher expansion (error < 1e-4)."""
    if df < 1:
        raise ValueError(f"degrees of freedom must be >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959963984540054
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2) \
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)


def mean_ci(values: Iterable[float]) -> tuple[float, float | None, int]:
    """``(mean, 95 % CI half-width or None when n < 2, n)`` of the finite values (NaN if none)."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return math.nan, None, 0
    if n == 1:
        return float(x[0]), None, 1
    return float(x.mean()), t_critical_975(n - 1) * float(x.std(ddof=1)) / math.sqrt(n), n


def aggregate(df: Any) -> list[dict[str, Any]]:
    """One record per (task, policy): n, termination counts and ``(mean, ci, n)`` per headline metric."""
    records = []
    for (task, policy), g in df.groupby(["task", "policy"], sort=True):
        rec: dict[str, Any] = {"task": task, "policy": policy, "policy_kind": g["policy_kind"].iloc[0],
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
             "(Student t); a policy with a single episode has no CI (marked in the `n` column). "
             "Post = after the task's transient time. `± 0`: identical episodes (the nominal start is "
             "deterministic).", ""]
    lines += [f"- {n}" for n in notes] + ([""] if notes else [])
    records = aggregate(df) if len(df) else []
    for task in sorted({r["task"] for r in records}):
        lines += _task_table(task, [r for r in records if r["task"] == task])
    lines += _skipped_section(out, df)
    lines += _errors_section(errors)
    path = out / "summary.md"
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def _task_table(task: str, records: list[dict[str, Any]]) -> list[str]:
    records = sorted(records, key=lambda r: (r["policy_kind"] != "baseline", r["policy"]))
    cols = [(c, h, s) for c, h, s in HEADLINE_METRICS if any(r[c][2] for r in records)]
    if all(r["force_max"][0] == 0 for r in records):  # no surface, nothing touched
        cols = [m for m in cols if m[0] != "force_max"]
    if not any(r["min_clearance"][2] for r in records):
        cols = [m for m in cols if m[0] not in CLEARANCE_METRICS]
    head = ["policy", "kind", "n"] + [h for _, h, _ in cols] + ["terminations"]
    out = [f"## {task}{_transient_note(task)}", "",
           "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in records:
        n = r["episodes"]
        cells = [f"`{r['policy']}`", r["policy_kind"], f"{n}" if n > 1 else "1 (no CI)"]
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
    skipped = [s for s in read_skipped(out) if (s["policy"], s["task"]) not in have]
    if not skipped:
        return []
    lines = ["## Skipped", "", "Policies that cannot serve a task (no rows for the pair):", "",
             "| policy | task | reason |", "|---|---|---|"]
    lines += [f"| `{s['policy']}` | {s['task']} | {_md(s['reason'])} |" for s in skipped]
    return lines + [""]


def _errors_section(errors: Iterable[Mapping[str, Any]]) -> list[str]:
    errors = list(errors)
    if not errors:
        return []
    lines = ["## Failed episodes (this run)", "", "| policy | task | seed | episode | error |", "|---|---|---|---|---|"]
    lines += [f"| `{e['policy']}` | {e['task']} | {e['seed']} | {e['episode']} | "
              f"{_md(e['error'])} |" for e in errors]
    return lines + [""]


def _md(text: Any) -> str:
    """First line of ``text``, safe inside a Markdown table cell."""
    lines = str(text).splitlines() or [""]
    return lines[0].replace("|", "\\|")
