"""A synthetic study rows folder with planted effects (known answers) for the report's tests.

:func:`synthetic_study` is the ``tiny`` study with more seeds, episodes and a
reward ablation; :func:`write_rows` writes the CSVs a study leaves
(``episodes.csv``, ``curves.csv``, ``trials.csv``, ``sessions.csv``,
``tuning.csv``) with these planted answers (task FineMotion, headline
``task_err_rms_post`` in m):

* ``parra_vega_fine`` (the prior): ``10 mm · (1 + 0.3 u_e)`` per episode;
  ``fault_push`` leaves it unchanged (the fault check must flag it),
  ``fault_push_strong`` multiplies it by 1.5;
* ``parra_vega_fine@tuned``: half the prior (the best tuned controller: the
  lowest tuning objective); ``pd`` and ``pd@tuned`` fail every episode;
* ``residual_sac[parra_vega_fine]``: a tenth of the best tuned controller
  (seed spread 2 %), same safety metrics, except 35× its chattering under
  ``fault_push_strong``;
* ``sac``: 3× the best tuned controller; its learning curve still falls
  linearly at the end; ``sac_clipped``: fails every episode (flat curve).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from agents.experiments.study.config import StudyConfig, load_study, parse_study
from agents.experiments.study.trials import plan_trials
from agents.results import CSV_COLUMNS

TASK = "FineMotion"
PRIOR = "parra_vega_fine"
SCENARIOS = ("randomised", "control", "fault_push", "fault_push_strong")
FACTOR = {"randomised": 1.0, "control": 1.0, "fault_push": 1.0, "fault_push_strong": 1.5}
CHATTER = 0.2  # N m per physics step
CLEARANCE = 1e-3  # m


def synthetic_study(reps: int = 2000) -> StudyConfig:
    data = load_study("tiny").model_dump(mode="json")
    agent = {"algo": "residual_sac", "reward": "dense", "timesteps": 1000, "seeds": [0, 1, 2, 3, 4],
             "curve_interval": 250, "tuning": "own", "overrides": []}
    data["agents"] = {"residual_sac": agent, "sac": {**agent, "algo": "sac", "seeds": [0, 1, 2]},
                      "sac_clipped": {**agent, "algo": "sac", "reward": "clipped", "seeds": [0, 1, 2],
                                      "tuning": "sac"}}
    data["tasks"][TASK]["held_out"] = ["fault_push", "fault_push_strong"]
    data["evaluation"] = {"seeds": [0], "episodes": 12}
    data["curves"] = {"seed": 900, "episodes": 4}
    data["bootstrap_reps"] = reps
    return parse_study(data)


def _base(e: int) -> float:
    return 0.010 * (1 + 0.3 * np.sin(1.7 * e + 0.4))


def _row(policy: str, kind: str, scenario: str, episode: int, score: float | None, *, chatter: float = CHATTER,
         failed: bool = False) -> dict:
    row = {c: None for c in CSV_COLUMNS}
    row.update({"policy": policy, "policy_kind": kind, "task": TASK, "env_id": "constrained_envs/FineMotion-v0",
                "seed": 0, "episode": episode, "scenario": scenario, "scenario_values": json.dumps({}),
                "task_err_rms_post": score, "collision_steps": 0.0, "min_clearance": CLEARANCE, "force_max": 0.0,
                "chattering": chatter, "steps": 200, "return": -1.0,
                "termination": "workspace" if failed else "time_limit", "wall_clock_s": 0.1})
    return row


def _baseline_score(policy: str, scenario: str, e: int) -> float | None:
    if policy.startswith("pd"):
        return None
    scale = 0.5 if policy.endswith("@tuned") else 1.0
    return scale * _base(e) * FACTOR[scenario]


def _trial_score(family: str, seed: int, scenario: str, e: int) -> tuple[float | None, float]:
    best = 0.5 * _base(e) * FACTOR[scenario]
    if family == "residual_sac":
        chatter = CHATTER * (35.0 if scenario == "fault_push_strong" else 1.0)
        return 0.1 * best * (1 + 0.02 * np.sin(seed + 1.0)), chatter
    if family == "sac":
        return 3.0 * best * (1 + 0.02 * np.sin(seed + 2.0)), CHATTER
    return None, CHATTER


def _write(path: Path, columns, rows) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r[c] for c in columns])


def episode_rows(study: StudyConfig) -> list[dict]:
    rows = []
    for policy in ("parra_vega_fine", "parra_vega_fine@tuned", "pd", "pd@tuned"):
        for s in SCENARIOS:
            for e in range(study.evaluation.episodes):
                score = _baseline_score(policy, s, e)
                rows.append(_row(policy, "baseline", s, e, score, failed=score is None))
    for t in plan_trials(study):
        for s in SCENARIOS:
            for e in range(study.evaluation.episodes):
                score, chatter = _trial_score(t.family, t.seed, s, e)
                rows.append(_row(t.label, "agent", s, e, score, chatter=chatter, failed=score is None))
    return rows


def curve_rows(study: StudyConfig) -> list[dict]:
    """Baselines at step 0; residual falls from the prior's level to a tenth of the best's by half its
    budget; sac falls linearly to the end; sac_clipped fails throughout."""
    rows = []
    for policy in ("parra_vega_fine", "parra_vega_fine@tuned", "pd", "pd@tuned"):
        for e in range(study.curves.episodes):
            score = _baseline_score(policy, "randomised", e)
            rows.append({"step": 0, **_row(policy, "baseline", "randomised", e, score, failed=score is None)})
    for t in plan_trials(study):
        for step in range(0, t.timesteps + 1, t.curve_interval):
            x = step / t.timesteps
            for e in range(study.curves.episodes):
                prior = _base(e)
                if t.family == "residual_sac":
                    score = prior * max(1 - 1.9 * x, 0.05) * (1 + 0.01 * t.seed)
                elif t.family == "sac":
                    score = 0.5 * prior * (6.0 - 2.0 * x) * (1 + 0.01 * t.seed)
                else:
                    score = None
                rows.append({"step": step, **_row(t.label, "agent", "randomised", e, score, failed=score is None)})
    return rows


#: tuning.csv: (method, kind, name, prior, default objective, best objective, CPU s per trial)
TUNING = (("agent:residual_sac/FineMotion[parra_vega_fine]", "agent", "residual_sac", PRIOR, 0.010, 0.005, 60.0),
          ("agent:sac/FineMotion", "agent", "sac", None, 0.030, 0.029, 30.0),
          ("controller:parra_vega_fine/FineMotion", "controller", "parra_vega_fine", None, 0.010, 0.004, 1.5),
          ("controller:pd/FineMotion", "controller", "pd", None, 0.5, 0.5, 1.5))


def write_rows(folder: Path, study: StudyConfig) -> Path:
    """Write the synthetic rows folder (see the module docstring); returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    _write(folder / "episodes.csv", CSV_COLUMNS, episode_rows(study))
    _write(folder / "curves.csv", ("step",) + CSV_COLUMNS, curve_rows(study))
    trials = [{"label": t.label, "family": t.family, "algo": t.algo, "task": t.task, "prior": t.prior, "seed": t.seed,
               "timesteps": t.timesteps, "status": "trained", "num_timesteps": t.timesteps, "wall_s": 70.0,
               "cpu_s": 60.0, "curve_s": 6.0, "curve_cpu_s": 5.0, "finished_at": 1.0 + i}
              for i, t in enumerate(plan_trials(study))]
    _write(folder / "trials.csv", ("label", "family", "algo", "task", "prior", "seed", "timesteps", "status",
                                   "num_timesteps", "wall_s", "cpu_s", "curve_s", "curve_cpu_s", "resumed_from",
                                   "error", "finished_at"), trials)
    _write(folder / "sessions.csv", ("started_at", "wall_s", "ray_start_s", "num_cpus", "trials_run", "trials_failed",
                                     "train_cpu_s", "curve_s", "eval_cpu_s", "tune_cpu_s", "rows_written"),
           [{"started_at": 1.0, "wall_s": 1800.0, "ray_start_s": 5.0, "num_cpus": 2.0, "trials_run": len(trials),
             "trials_failed": 0, "train_cpu_s": 60.0 * len(trials), "curve_s": 6.0 * len(trials), "eval_cpu_s": 120.0,
             "tune_cpu_s": 186.0, "rows_written": 0}])
    tuning = []
    for method, kind, name, prior, default, best, cpu in TUNING:
        for number, value in enumerate((default, best)):
            tuning.append({"method": method, "kind": kind, "name": name, "task": TASK, "prior": prior,
                           "number": number, "state": "COMPLETE", "value": value, "intermediate": "{}",
                           "params": "{}", "cpu_s": cpu})
    _write(folder / "tuning.csv", ("method", "kind", "name", "task", "prior", "number", "state", "value",
                                   "intermediate", "params", "cpu_s"), tuning)
    return folder


__all__ = ["PRIOR", "SCENARIOS", "TASK", "synthetic_study", "write_rows"]
