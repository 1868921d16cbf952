"""Figures of the paper reproduction, in the manner of the papers' figures.

One PNG per experiment (a 2 × 3 grid): position error, force against desired
(or task error), sliding surfaces, parameter estimates, torques and clearance
(or τ1), the ideal-RK4, ideal-Euler and PyBullet runs overlaid (solid / dotted
/ dashed; the ideal-RK4 run with a one-step-late force dash-dot-dotted). Input:
the :class:`~agents.experiments.reproduction.simulation.RunResult` s of
:func:`~agents.experiments.reproduction.simulation.execute`. Each PNG has its
data beside it (``<experiment>.csv``, :func:`agents.figure_data.save_figure`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.experiments.reproduction.simulation import RunResult
from agents.figure_data import save_figure
from constrained_envs.model.params import THETA_NAMES

#: Line style per simulation (``RunResult.run.simulation``).
STYLES = {"ideal_rk4": "-", "ideal_euler": ":", "pybullet": "--", "ideal_rk4+delayed_force": (0, (3, 1, 1, 1, 1, 1))}


def _moving(th: np.ndarray, i: int) -> bool:
    """True when estimate ``i`` moves by more than 1e-6 from its first finite value."""
    finite = th[np.isfinite(th[:, i]), i]
    return bool(len(finite)) and np.nanmax(np.abs(th[:, i] - finite[:1])) > 1e-6


def _draw_run(ax: Any, r: RunResult, color: str, first_label: str, n_runs: int) -> None:
    """One run's lines on the six axes."""
    p, lab, sim = r.plot, r.run.label, r.run.simulation
    tag = "" if r.completed else " (stopped)"
    kw = {"color": color, "ls": STYLES[sim], "lw": 1.8 if sim == "ideal_rk4" else 1.0, "label": f"{lab} [{sim}]{tag}"}
    ax[0].semilogy(p["t"], np.maximum(p["joint_err"], 1e-12), **kw)
    if np.any(p["f_d"] != 0):
        ax[1].plot(p["t"], p["f_n"], **kw)
        ax[1].plot(p["t"], p["f_d"], color="k", lw=0.8, ls="-.")
    else:
        ax[1].semilogy(p["t"], np.maximum(p["task_err"], 1e-12), **kw)
    for j, (k, v) in enumerate(p["sliding"].items()):
        ax[2].plot(p["t"], v, color=color, ls=STYLES[sim], lw=0.8, alpha=1.0 if j == 0 else 0.5,
                   label=f"{k} {lab} [{sim}]" if n_runs <= 4 else None)
    if p["theta_hat"] is not None and lab == first_label:
        th, tt = p["theta_hat"], p["theta_true"]
        for i, name in enumerate(THETA_NAMES):
            if _moving(th, i):
                ax[3].plot(p["t"], th[:, i], color=f"C{i}", ls=STYLES[sim], lw=1.0,
                           label=f"{name}̂" if sim == "ideal_rk4" else None)
                ax[3].axhline(tt[i], color=f"C{i}", lw=0.6, ls="-.")
    ax[4].plot(p["t"], np.linalg.norm(p["tau"], axis=1), **kw)
    if p["clearance"] is not None:
        ax[5].plot(p["t"], p["clearance"] * 1e3, **kw)
    else:
        ax[5].plot(p["t"], p["tau"][:, 0], **kw)


def _experiment_figure(plt: Any, exp: str, rs: list[RunResult], out: Path) -> Path:
    labels = sorted({r.run.label for r in rs}, key=lambda s: [r.run.label for r in rs].index(s))
    colors = {lab: f"C{i % 10}" for i, lab in enumerate(labels)}
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    ax = ax.ravel()
    # completed runs first; runs that diverged / terminated early are drawn afterwards without
    # changing the axis limits (marked "(stopped)" in the legend)
    rs = sorted(rs, key=lambda r: not r.completed)
    limits = None
    for r in rs:
        if limits is None and not r.completed and any(a.lines for a in ax):
            limits = [a.get_ylim() if a.lines else None for a in ax]
        _draw_run(ax, r, colors[r.run.label], labels[0], len(rs))
    if limits is not None:
        for a, lim in zip(ax, limits):
            if lim is not None:
                a.set_ylim(lim)
    titles = [
        "|q − q_d| (rad)",
        "normal force f_n vs desired (N, dash-dot)" if any(np.any(r.plot["f_d"] != 0) for r in rs) else "|x − x_d| (m)",
        "sliding surfaces",
        f"θ̂ of {labels[0]} (dash-dot: true θ)",
        "|τ| (N m)",
        "clearance to surface (mm)" if rs[0].plot["clearance"] is not None else "τ1 (N m)",
    ]
    for a, ttl in zip(ax, titles):
        a.set_title(ttl, fontsize=9)
        a.set_xlabel("t (s)", fontsize=8)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=6)
    if ax[3].lines:
        ax[3].legend(fontsize=6)
    if ax[2].get_legend_handles_labels()[0]:
        ax[2].legend(fontsize=6)
    fig.suptitle(f"{exp}: ideal-constraint simulation RK4 (solid) and Euler (dotted), PyBullet (dashed), "
                 "ideal RK4 + late force (dash-dot-dot)")
    fig.tight_layout()
    path = out / f"{exp}.png"
    save_figure(fig, path, dpi=90)
    plt.close(fig)
    return path


def figures(results: Sequence[RunResult], out: Path) -> list[Path]:
    """One PNG per experiment (sorted by name) in ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return [_experiment_figure(plt, exp, [r for r in results if r.run.experiment == exp], out)
            for exp in sorted({r.run.experiment for r in results})]


__all__ = ["STYLES", "figures"]
