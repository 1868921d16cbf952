"""``cost.md``: the core-minutes of each stage of a study (tuning, training, learning curves, evaluation,
overhead) from its ``sessions.csv``, ``trials.csv`` and ``tuning.csv``.

* **tuning**: the CPU time of every told tuning trial (``tuning.csv``
  ``cpu_s``); the sessions' ``tune_cpu_s`` also counts trials of batches that
  were interrupted and run again;
* **training**: the CPU time of every trained or resumed trial (``trials.csv``
  ``cpu_s``) less its learning-curve evaluations (``curve_cpu_s``), which run
  inside the trial's process;
* **learning curves**: that evaluation CPU time (``curve_cpu_s``);
* **evaluation**: the sessions' ``eval_cpu_s`` (final evaluation episodes and
  the baselines' curve levels);
* **overhead**: the core-minutes the sessions had (``wall_s · num_cpus``)
  less what their units of work used (``train_cpu_s + eval_cpu_s +
  tune_cpu_s``): Ray start, scheduling, the tail of a run with fewer units
  than cores, and cores taken by other processes of the machine.
"""

from __future__ import annotations

import pandas as pd

from agents.experiments.study.tables import StudyRows, tuning_summary

TRAINED = ("trained", "resumed")
#: The rows of the stage table: stage and how it is measured.
STAGES = (("tuning", "CPU of the told tuning trials (`tuning.csv`)"),
          ("training", "CPU of the trials' processes less their learning curves (`trials.csv` `cpu_s - curve_cpu_s`)"),
          ("learning curves", "CPU of the trials' curve evaluations (`trials.csv` `curve_cpu_s`)"),
          ("evaluation", "CPU of the evaluation episodes and baseline curve levels (`sessions.csv`)"),
          ("overhead", "the sessions' wall × CPUs less the CPU of their units of work"))


def _sum(df: pd.DataFrame, column: str) -> float:
    return float(df[column].fillna(0).sum()) if len(df) and column in df else 0.0


def stage_minutes(rows: StudyRows) -> dict[str, float]:
    """Core-minutes per stage (see the module docstring) and the sessions' wall minutes."""
    t = rows.trials
    done = t[t["status"].isin(TRAINED)] if len(t) else t
    s = rows.sessions
    available = float((s["wall_s"] * s["num_cpus"]).sum()) if len(s) else 0.0
    used = _sum(s, "train_cpu_s") + _sum(s, "eval_cpu_s") + _sum(s, "tune_cpu_s")
    return {"tuning": _sum(rows.tuning, "cpu_s") / 60, "tuning (sessions)": _sum(s, "tune_cpu_s") / 60,
            "training": (_sum(done, "cpu_s") - _sum(done, "curve_cpu_s")) / 60,
            "learning curves": _sum(done, "curve_cpu_s") / 60,
            "evaluation": _sum(s, "eval_cpu_s") / 60, "available": available / 60,
            "overhead": (available - used) / 60, "wall": _sum(s, "wall_s") / 60}


def cost_lines(rows: StudyRows) -> list[str]:
    """The lines of ``cost.md``."""
    m = stage_minutes(rows)
    lines = [f"# Cost of study `{rows.study.name}`", "",
             "Core-minutes per stage (CPU time of the units of work; see "
             "`agents/experiments/study/cost.py` for where each number comes from).", "",
             "| stage | core-min | share of the available | measured as |", "|---|---|---|---|"]
    for stage, how in STAGES:
        share = m[stage] / m["available"] if m["available"] > 0 else float("nan")
        lines.append(f"| {stage} | {m[stage]:.1f} | {share:.1%} | {how} |")
    n = len(rows.sessions)
    cpus = float(rows.sessions["num_cpus"].max()) if n else 0.0
    lines += ["", f"- {n} session(s): wall {m['wall']:.1f} min on up to {cpus:g} CPUs, {m['available']:.1f} core-min "
                  "available",
              f"- tuning as the sessions counted it (interrupted batches run again included): "
              f"{m['tuning (sessions)']:.1f} core-min"]
    tuning = tuning_summary(rows)
    if len(tuning):
        lines += ["", "| tuned method | trials | CPU core-min |", "|---|---|---|"]
        lines += [f"| `{r['method']}` | {r['complete'] + r['pruned'] + r['failed']} | {r['cpu_min']:.1f} |"
                  for r in tuning.to_dict("records")]
    t = rows.trials
    if len(t):
        done = t[t["status"].isin(TRAINED)]
        lines += ["", "| family | trials trained | training core-min | learning-curve core-min |",
                  "|---|---|---|---|"]
        for family, g in done.groupby("family"):
            curves = _sum(g, "curve_cpu_s")
            lines.append(f"| `{family}` | {g['label'].nunique()} | {(_sum(g, 'cpu_s') - curves) / 60:.1f} | "
                         f"{curves / 60:.1f} |")
        failed = int((t["status"] == "failed").sum())
        if failed:
            lines.append(f"\n- {failed} failed trial attempt(s) (their CPU time is not recorded)")
    return lines


__all__ = ["cost_lines", "stage_minutes"]
