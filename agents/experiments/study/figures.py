"""The study's figures (matplotlib, Agg), each with the data it plots as a CSV beside it.

* ``learning_curves.png`` / ``.csv``: per task, the headline error on the
  curve episodes against env steps: per agent row the IQM over training seeds
  with its 95 % band, and the references' levels as horizontal lines;
* ``ablation_curves.png`` / ``.csv``: per ablation pair, the variant's curve
  beside its source's;
* ``ratios.png`` / ``.csv``: per task, every agent row's error ratio to the
  best tuned controller on each scenario and across the held-out faults, with
  95 % CIs, on a log axis with 1 and the target marked.

A reproduction compares the CSVs (data), not the PNG bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from agents.atomic import atomic_write_text
from agents.experiments.study.answers import TARGET_FACTOR
from agents.experiments.study.findings import TaskFindings, scenario_columns
from agents.experiments.study.report import unit


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, data: pd.DataFrame, path: Path) -> Path:
    plt = _plt()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    atomic_write_text(path.with_suffix(".csv"), data.to_csv(index=False, float_format="%.10g"))
    return path


def _log_if_wide(ax, values: list[float]) -> None:
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0])
    if len(v) and v.max() / v.min() > 10:
        ax.set_yscale("log")


def curve_data(findings: list[TaskFindings], rows: dict[str, list[str]] | None = None) -> pd.DataFrame:
    """Curve points (``kind`` curve) and reference levels (``kind`` level, step empty) of each task's agent
    rows (``rows[task]``: only those)."""
    frames = []
    for f in findings:
        wanted = rows.get(f.task, []) if rows is not None else list(f.curves.curves.agents)
        for row in wanted:
            if row in f.curves.curves.agents:
                frames.append(f.curves.curve(row).table.assign(task=f.task, row=row, kind="curve"))
        refs = {r for a in f.agents if a.row in wanted for r in a.references.values()}
        for ref in sorted(refs & set(f.curves.curves.levels)):
            value, draws = f.curves.level(ref)
            low, high = np.quantile(draws, [0.025, 0.975], method="inverted_cdf")
            frames.append(pd.DataFrame({"task": [f.task], "row": [ref], "kind": ["level"], "step": [np.nan],
                                        "iqm": [value], "low": [low], "high": [high], "seeds": [1]}))
    columns = ["task", "row", "kind", "step", "iqm", "low", "high", "seeds"]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)


def _plot_curves(ax, data: pd.DataFrame, scale: float) -> list[float]:
    values = []
    for row, g in data[data["kind"] == "curve"].groupby("row", sort=False):
        line, = ax.plot(g["step"], g["iqm"] * scale, label=row)
        ax.fill_between(g["step"], g["low"] * scale, g["high"] * scale, color=line.get_color(), alpha=0.2)
        values += list(g["iqm"] * scale)
    for i, r in enumerate(data[data["kind"] == "level"].itertuples()):
        ax.axhline(r.iqm * scale, color=f"C{(7 + i) % 10}", ls="--", lw=1.2, label=f"{r.row} (level)")
        values.append(r.iqm * scale)
    return values


def learning_curves(findings: list[TaskFindings], out: Path) -> Path:
    """``learning_curves.png`` and its CSV (see the module docstring)."""
    plt = _plt()
    data = curve_data(findings)
    fig, axes = plt.subplots(1, len(findings), figsize=(5.5 * len(findings), 4.2), squeeze=False)
    for ax, f in zip(axes[0], findings, strict=True):
        u, scale = unit(f.headline)
        _log_if_wide(ax, _plot_curves(ax, data[data["task"] == f.task], scale))
        ax.set(title=f.task, xlabel="env steps", ylabel=f"{f.headline} [{u}] (curve episodes)")
        ax.legend(fontsize=6)
    return _save(fig, data, out / "learning_curves.png")


def ablation_curves(findings: list[TaskFindings], out: Path) -> Path | None:
    """``ablation_curves.png`` and its CSV: one panel per task and ablation pair; ``None`` without pairs."""
    pairs = [(f, a) for f in findings for a in f.ablations]
    if not pairs:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, len(pairs), figsize=(5.0 * len(pairs), 4.0), squeeze=False)
    frames = []
    for ax, (f, a) in zip(axes[0], pairs, strict=True):
        u, scale = unit(f.headline)
        data = curve_data([f], {f.task: [a.source, a.variant]})
        frames.append(data.assign(pair=f"{a.variant} vs {a.source}"))
        _log_if_wide(ax, _plot_curves(ax, data, scale))
        ax.set(title=f"{f.task}: {a.variant}", xlabel="env steps", ylabel=f"{f.headline} [{u}]")
        ax.legend(fontsize=6)
    return _save(fig, pd.concat(frames, ignore_index=True), out / "ablation_curves.png")


def ratio_data(findings: list[TaskFindings]) -> pd.DataFrame:
    """Every agent row's ratio to the best tuned controller per scenario and held-out aggregate."""
    records = []
    for f in findings:
        names = {a.row for a in f.agents}
        for c in f.cells:
            b = c.comparisons.get("best")
            if c.row in names and b is not None:
                records.append({"task": f.task, "scenario": c.scenario, "group": c.group, "row": c.row,
                                "ratio": b.ratio.value, "low": b.ratio.low, "high": b.ratio.high,
                                "verdict": b.verdict})
    return pd.DataFrame(records, columns=["task", "scenario", "group", "row", "ratio", "low", "high", "verdict"])


def ratio_plot(findings: list[TaskFindings], out: Path) -> Path:
    """``ratios.png`` and its CSV (see the module docstring)."""
    plt = _plt()
    data = ratio_data(findings)
    fig, axes = plt.subplots(1, len(findings), figsize=(6.0 * len(findings), 4.5), squeeze=False)
    for ax, f in zip(axes[0], findings, strict=True):
        d = data[data["task"] == f.task]
        scenarios = scenario_columns(f.data)
        rows = list(dict.fromkeys(d["row"]))
        for j, row in enumerate(rows):
            g = d[d["row"] == row].set_index("scenario").reindex(scenarios)
            y = np.arange(len(scenarios)) + (j - (len(rows) - 1) / 2) * 0.8 / max(len(rows), 1)
            high = g["high"].clip(upper=1e12)  # an infinite bound (a zero reference error) drawn as a long bar
            ax.errorbar(g["ratio"], y, xerr=[g["ratio"] - g["low"], high - g["ratio"]], fmt="o", ms=3,
                        capsize=2, label=row)
        ax.axvline(1.0, color="k", lw=1)
        ax.axvline(1 / TARGET_FACTOR, color="C3", ls=":", lw=1, label=f"target ×{1 / TARGET_FACTOR:g}")
        ax.set_xscale("log")
        ax.set_yticks(np.arange(len(scenarios)), scenarios, fontsize=7)
        ax.set(title=f"{f.task}: error / {f.best.row}", xlabel="ratio (log; < 1: lower error)")
        ax.legend(fontsize=6)
    return _save(fig, data, out / "ratios.png")


__all__ = ["ablation_curves", "curve_data", "learning_curves", "ratio_data", "ratio_plot"]
