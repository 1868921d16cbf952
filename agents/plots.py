"""PNG plots of an evaluation directory (matplotlib, Agg backend).

* ``timeseries_<task>.png``: tracking error ``|x − x_d|`` (m, log scale) and,
  where a surface is involved, normal force ``f_n`` against the desired
  ``f_d`` (N) over time, every policy on shared axes. One trace per policy:
  the lowest (seed, episode) of the first scenario found under ``traces/``
  (written with ``--traces``).
* ``bars_<metric>.png`` for ``task_err_rms_post``, ``force_err_rms_post``,
  ``force_max``, ``collision_steps`` and ``return``: one panel per task
  where the metric applies, one bar per policy (mean over episodes) with the
  95 % CI of :func:`agents.summary.mean_ci` as error bars (none when n = 1).
  With several scenarios in the CSV the bars show the ``nominal`` rows only
  (else the first scenario of :func:`agents.summary.scenario_order`).
* ``degradation.png`` (several scenarios only): one heat map per task of
  the task's headline metric (:func:`agents.summary.headline_metric`) per
  scenario (rows) and policy (columns), coloured by log10 of the ratio to the
  policy's nominal value (grey: not run or no nominal value), annotated with
  the mean.

A policy keeps its colour in every figure. Each PNG has its data beside it
(``<name>.csv``, :func:`agents.figure_data.save_figure`): the reproduction
check compares figures through it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.figure_data import save_figure
from agents.results import EPISODES_CSV, list_traces, load_trace, read_episodes
from agents.summary import aggregate, headline_metric, mean_ci, scenario_order

#: (column, axis label, display scale, log axis allowed)
BAR_METRICS = (
    ("task_err_rms_post", "task error RMS after transient [mm]", 1e3, True),
    ("force_err_rms_post", "force error RMS after transient [N]", 1.0, True),
    ("force_max", "max normal force [N]", 1.0, True),
    ("collision_steps", "collision steps", 1.0, False),
    ("return", "return", 1.0, False),
)
#: Floor (m) of the log-scale tracking error axis.
ERROR_FLOOR = 1e-6


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def policy_colors(policies: list[str]) -> dict[str, Any]:
    """A fixed colour per policy (sorted order, tab10 then tab20)."""
    plt = _pyplot()
    names = sorted(policies)
    cmap = plt.get_cmap("tab10" if len(names) <= 10 else "tab20")
    return {p: cmap(i % cmap.N) for i, p in enumerate(names)}


def plot_all(out_dir: str | Path) -> list[Path]:
    """Every plot of ``out_dir`` (from ``episodes.csv`` and ``traces/``); returns the PNG paths."""
    out = Path(out_dir)
    df = read_episodes(out / EPISODES_CSV)
    traces = _select_traces(out)
    colors = policy_colors(sorted(set(df["policy"]) | {p for t in traces.values() for p in t}))
    paths = [plot_timeseries(out, task, traces[task], colors) for task in sorted(traces)]
    if len(df):
        scenarios = scenario_order(df["scenario"].unique())
        bars = df[df["scenario"] == scenarios[0]] if len(scenarios) > 1 else df
        note = f" [scenario {scenarios[0]}]" if len(scenarios) > 1 else ""
        paths += [p for m in BAR_METRICS if (p := plot_bars(out, bars, m, colors, note)) is not None]
        if len(scenarios) > 1:
            paths.append(plot_degradation(out, df, scenarios))
    return paths


def _select_traces(out: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """task -> policy -> trace arrays (lowest seed/episode of the first scenario)."""
    chosen: dict[tuple[str, str], tuple[tuple, Path]] = {}
    for path in list_traces(out):
        meta = _trace_meta(path)
        key = (meta["task"], meta["policy"])
        rank = (meta["scenario"] != "nominal", meta["scenario"], int(meta["seed"]), int(meta["episode"]))
        if key not in chosen or rank < chosen[key][0]:
            chosen[key] = (rank, path)
    result: dict[str, dict[str, dict[str, Any]]] = {}
    for (task, policy), (_, path) in sorted(chosen.items()):
        result.setdefault(task, {})[policy] = load_trace(path)[1]
    return result


def _trace_meta(path: Path) -> dict[str, Any]:
    """The key fields of a trace file without loading its arrays."""
    with np.load(path, allow_pickle=False) as z:
        return {k[5:]: z[k].item() for k in z.files if k.startswith("meta_")}


def plot_timeseries(out: Path, task: str, traces: dict[str, dict[str, Any]], colors: dict[str, Any]) -> Path:
    """``timeseries_<task>.png``: tracking error and (if any) normal force vs desired."""
    plt = _pyplot()
    with_force = any(np.any(tr["f_d"] != 0) or np.any(tr["f_n"] > 0) for tr in traces.values())
    rows = 2 if with_force else 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 3.2 * rows + 0.6), sharex=True, squeeze=False)
    ax_err = axes[0, 0]
    for policy, tr in traces.items():
        ax_err.semilogy(tr["t"], np.maximum(tr["task_err"], ERROR_FLOOR), color=colors[policy], lw=1.0,
                        label=policy)
    ax_err.set_ylabel("|x − x_d| [m]")
    ax_err.set_title(f"{task}: tracking error and normal force (one episode per policy)")
    ax_err.grid(True, which="both", alpha=0.3)
    if with_force:
        ax_f = axes[1, 0]
        longest = max(traces.values(), key=lambda tr: len(tr["t"]))
        for policy, tr in traces.items():
            ax_f.plot(tr["t"], tr["f_n"], color=colors[policy], lw=0.8, label=policy)
        ax_f.plot(longest["t"], longest["f_d"], "k--", lw=1.2, label="desired f_d")
        fd_max = float(np.max(np.abs(longest["f_d"])))
        top = max(3.0 * fd_max, 10.0) if fd_max > 0 else None
        peak = max(float(np.max(tr["f_n"])) for tr in traces.values())
        if top is not None and peak > top:
            ax_f.set_ylim(bottom=-0.05 * top, top=top)
            ax_f.text(0.99, 0.95, f"clipped: peak {peak:.0f} N", transform=ax_f.transAxes, ha="right",
                      va="top", fontsize=8)
        ax_f.legend(handles=ax_f.get_lines()[-1:], loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                    frameon=False)
        ax_f.set_ylabel("normal force [N]")
        ax_f.grid(True, alpha=0.3)
    transient = _transient_time(task)
    if transient:
        for ax in axes[:, 0]:
            ax.axvline(transient, color="0.5", ls=":", lw=1.0)
    axes[-1, 0].set_xlabel("time [s] (dotted: end of the transient)" if transient else "time [s]")
    axes[0, 0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    path = out / f"timeseries_{task}.png"
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _transient_time(task: str) -> float | None:
    try:
        from constrained_envs.tasks import make_task

        return float(make_task(task).config.transient_time)
    except Exception:  # a task renamed since the traces were written
        return None


def plot_bars(out: Path, df: Any, metric: tuple[str, str, float, bool], colors: dict[str, Any],
              note: str = "") -> Path | None:
    """``bars_<column>.png``: one panel per task where the column has values; None if none has."""
    col, label, scale, log_ok = metric
    if col not in df:
        return None
    tasks = [t for t, g in df.groupby("task") if g[col].notna().any() and _applies(col, g)]
    if not tasks:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(tasks), figsize=(max(4.0, 3.2 * len(tasks)), 4.2), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        g = df[df["task"] == task]
        policies = sorted(g["policy"].unique())
        stats = [mean_ci(g.loc[g["policy"] == p, col].tolist()) for p in policies]
        means = np.array([m * scale for m, _, _ in stats])
        errs = np.array([(c or 0.0) * scale for _, c, _ in stats])
        x = np.arange(len(policies))
        ax.bar(x, np.nan_to_num(means), yerr=errs, capsize=3, color=[colors[p] for p in policies])
        finite = means[np.isfinite(means)]
        if log_ok and len(finite) and np.all(finite > 0) and finite.max() / finite.min() > 100:
            ax.set_yscale("log")
        ax.set_xticks(x, policies, rotation=60, ha="right", fontsize=7)
        ax.set_title(task, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0, 0].set_ylabel(label)
    fig.suptitle(f"{col} per policy (mean, 95 % CI){note}", fontsize=10)
    fig.tight_layout()
    path = out / f"bars_{col}.png"
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def plot_degradation(out: Path, df: Any, scenarios: list[str]) -> Path:
    """``degradation.png``: per task, headline metric per scenario and policy, coloured by log10(ratio to nominal)."""
    plt = _pyplot()
    records = aggregate(df)
    tasks = sorted({r["task"] for r in records})
    panels = []
    for task in tasks:
        recs = [r for r in records if r["task"] == task]
        col, heading, scale = headline_metric(recs)
        policies = sorted({r["policy"] for r in recs})
        cell = {(r["policy"], r["scenario"]): r[col][0] for r in recs if r[col][2]}
        rows = [s for s in scenarios if any((p, s) in cell for p in policies)]
        mean = np.array([[cell.get((p, s), np.nan) for p in policies] for s in rows], dtype=float)
        nominal = np.array([cell.get((p, "nominal"), np.nan) for p in policies], dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(nominal > 0, mean / nominal, np.nan)
            logr = np.log10(ratio)
        logr[~np.isfinite(logr)] = np.nan
        panels.append((task, heading, scale, policies, rows, mean, logr))
    width = max(6.0, 0.9 * max(len(p[3]) for p in panels) + 3.0)
    heights = [0.28 * len(p[4]) + 1.6 for p in panels]
    fig, axes = plt.subplots(len(panels), 1, figsize=(width, sum(heights)), squeeze=False,
                             gridspec_kw={"height_ratios": heights})
    cmap = plt.get_cmap("RdBu_r").copy()
    cmap.set_bad("0.85")
    for ax, (task, heading, scale, policies, rows, mean, logr) in zip(axes[:, 0], panels):
        im = ax.imshow(np.ma.masked_invalid(logr), cmap=cmap, vmin=-1.0, vmax=1.0, aspect="auto")
        for i in range(len(rows)):
            for j in range(len(policies)):
                if np.isfinite(mean[i, j]):
                    ax.text(j, i, f"{mean[i, j] * scale:.3g}", ha="center", va="center", fontsize=6)
        ax.set_xticks(np.arange(len(policies)), policies, rotation=30, ha="right", fontsize=7)
        ax.set_yticks(np.arange(len(rows)), rows, fontsize=7)
        ax.set_title(f"{task}: {heading} by scenario (annotated: mean; colour: ratio to the policy's nominal; "
                     "grey: not run / n/a)", fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.03, pad=0.01).set_label("log10(value / nominal)", fontsize=7)
    fig.tight_layout()
    path = out / "degradation.png"
    save_figure(fig, path, dpi=90)
    plt.close(fig)
    return path


def _applies(col: str, g: Any) -> bool:
    """Collision steps only where contact must be avoided (``min_clearance`` has values); max force
    only where some policy touched a surface."""
    if col == "collision_steps":
        return bool(g["min_clearance"].notna().any())
    if col == "force_max":
        return bool((g[col].fillna(0) != 0).any())
    return True


__all__ = ["BAR_METRICS", "plot_all", "plot_bars", "plot_degradation", "plot_timeseries", "policy_colors"]
