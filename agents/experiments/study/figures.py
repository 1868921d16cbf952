"""The study's figures: learning curves, IQM bars with CIs, performance profiles (matplotlib, Agg).

* ``learning_curves.png``: per task, the headline error on the curve episodes
  against env steps, median and interquartile band over training seeds per
  agent family, with the priors' and the best baseline's level as horizontal
  lines; log scale when the values span more than a decade.
* ``iqm.png``: per task and scenario group, every row's IQM with its 95 % CI.
* ``profiles.png``: per task and group, the fraction of evaluation episodes
  with error below τ per family, with 95 % CI bands over training seeds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.experiments.study.analysis import GROUPS, TaskAnalysis, curve_table
from agents.experiments.study.evaluation import evaluation_scenarios
from agents.experiments.study.report import GROUP_TITLES, unit
from agents.experiments.study.statistics import performance_profiles
from agents.experiments.study.tables import StudyResults, cube


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _log_if_wide(ax, values: list[float]) -> None:
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0])
    if len(v) and v.max() / v.min() > 10:
        ax.set_yscale("log")


def learning_curves(results: StudyResults, analyses: list[TaskAnalysis], out: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, len(analyses), figsize=(5.5 * len(analyses), 4.2), squeeze=False)
    for ax, a in zip(axes[0], analyses, strict=True):
        u, scale = unit(a.headline)
        values = []
        for row in a.rows:
            if row.kind != "agent":
                continue
            t = curve_table(results, row.family, a.task)
            if t.empty:
                continue
            line, = ax.plot(t["step"], t["median"] * scale, label=row.family)
            ax.fill_between(t["step"], t["q25"] * scale, t["q75"] * scale, color=line.get_color(), alpha=0.2)
            values += list(t["median"] * scale)
        for i, (name, level) in enumerate(sorted(a.levels.items())):
            style = "--" if name != a.best_baseline else ":"
            ax.axhline(level * scale, color=f"C{7 + i % 3}", ls=style, lw=1.2,
                       label=f"{name} ({'best baseline' if name == a.best_baseline else 'prior'})")
            values.append(level * scale)
        _log_if_wide(ax, values)
        ax.set_title(a.task)
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"{a.headline} [{u}] (curve episodes)")
        ax.legend(fontsize=7)
    return _save(plt, fig, out / "learning_curves.png")


def iqm_bars(analyses: list[TaskAnalysis], out: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, len(analyses), figsize=(5.5 * len(analyses), 4.5), squeeze=False)
    for ax, a in zip(axes[0], analyses, strict=True):
        u, scale = unit(a.headline)
        names = [r.family for r in a.rows]
        x = np.arange(len(names))
        values = []
        for j, g in enumerate(GROUPS):
            est = [r.cells[g].iqm if g in r.cells else None for r in a.rows]
            v = np.array([e.value * scale if e else np.nan for e in est])
            lo = np.array([(e.value - e.low) * scale if e else 0.0 for e in est])
            hi = np.array([(e.high - e.value) * scale if e else 0.0 for e in est])
            ax.bar(x + (j - 0.5) * 0.38, v, 0.38, yerr=[lo, hi], capsize=2, label=GROUP_TITLES[g])
            values += list(v)
        _log_if_wide(ax, values)
        ax.set_xticks(x, names, rotation=60, ha="right", fontsize=7)
        ax.set_title(a.task)
        ax.set_ylabel(f"IQM {a.headline} [{u}]")
        ax.legend(fontsize=7)
    return _save(plt, fig, out / "iqm.png")


def profiles(results: StudyResults, analyses: list[TaskAnalysis], out: Path, seed: int = 0) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(len(GROUPS), len(analyses), figsize=(5.5 * len(analyses), 4.0 * len(GROUPS)),
                             squeeze=False)
    for col, a in enumerate(analyses):
        u, scale = unit(a.headline)
        groups = evaluation_scenarios(results.study, a.task)
        for row_i, g in enumerate(GROUPS):
            ax = axes[row_i][col]
            cubes = {r.family: c for r in a.rows if (c := cube(results.episodes, r.family, a.task, groups[g]))
                     is not None}
            if not cubes:
                continue
            pooled = np.concatenate([c.ravel() for c in cubes.values()])
            lo, hi = max(pooled.min(), 1e-12), pooled.max()
            taus = np.geomspace(lo, hi, 60) if hi / lo > 10 else np.linspace(0.0, hi, 60)
            prof, cis = performance_profiles(cubes, taus, reps=min(results.study.bootstrap_reps, 1000), seed=seed)
            for name in cubes:
                line, = ax.plot(taus * scale, prof[name], label=name)
                ax.fill_between(taus * scale, cis[name][0], cis[name][1], color=line.get_color(), alpha=0.15)
            if hi / lo > 10:
                ax.set_xscale("log")
            ax.set_title(f"{a.task}, {GROUP_TITLES[g]}")
            ax.set_xlabel(f"τ: {a.headline} [{u}]")
            ax.set_ylabel("fraction of episodes with error < τ")
            ax.legend(fontsize=6)
    return _save(plt, fig, out / "profiles.png")


__all__ = ["iqm_bars", "learning_curves", "profiles"]
