"""Do trained agents reproduce? A statistical judgement over training seeds, not a bitwise one.

RL training amplifies any last-bit difference (another CPU's BLAS kernels):
one agent trained on two machines ends with errors apart by 2-3×, so a fresh
run of trained agents cannot match the committed numbers cell for cell. As a
reviewer would, a fresh run *reproduces* an agent family (one algorithm on one
task, or whatever the caller groups) when

* its score (the mean over its training seeds of each seed's score) lies
  inside the committed run's interval over training seeds: the Student-t
  prediction interval, at ``level``, of the mean of ``m`` new seeds given the
  committed run's ``n`` seeds, ``mean ± t_{n−1} · s · sqrt(1/n + 1/m)``
  (on ``log(score)`` with ``scale="log"``: errors spread by factors, not by
  newtons), and
* every verdict drawn from the scores is the same (e.g. "beats the best
  baseline").

A committed run with fewer than two training seeds has no interval: its
families are *not judged* (said so, never counted as reproduced). On the same
machine the bitwise comparison of :mod:`agents.experiments.committed_check`
stays the stronger statement. :func:`judge_families` is the API (the study and
the main job group their own families); :class:`MainJobAgents` applies it to
the main job's ``episodes.csv``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

REPRODUCED = "reproduced"
DIFFERS = "differs"
NOT_JUDGED = "not judged"
SCALES = ("log", "linear")


@dataclass(frozen=True)
class FamilyVerdict:
    """One agent family: the fresh score against the committed interval, and the verdicts of both runs."""

    family: str
    fresh_score: float
    n_fresh: int
    committed_score: float
    low: float
    high: float
    n_committed: int
    fresh_verdict: str | None
    committed_verdict: str | None
    status: str

    def line(self) -> str:
        """One line of the reproduction report."""
        head = (f"`{self.family}`: {self.status}: score {self.fresh_score:.4g} ({self.n_fresh} seed(s)), committed "
                f"{self.committed_score:.4g} ({self.n_committed} seed(s))")
        if self.n_committed >= 2:
            head += f", interval [{self.low:.4g}, {self.high:.4g}]"
        else:
            head += ", no interval (fewer than 2 committed training seeds)"
        if self.fresh_verdict is not None or self.committed_verdict is not None:
            same = "same" if self.fresh_verdict == self.committed_verdict else "DIFFERENT"
            head += f"; verdict {same}: {self.fresh_verdict!r} vs committed {self.committed_verdict!r}"
        return head


def prediction_interval(committed: Sequence[float], n_fresh: int, level: float = 0.95,
                        scale: str = "log") -> tuple[float, float]:
    """Interval in which the mean of ``n_fresh`` new seeds' scores lies with probability ``level``, given
    the committed seeds' scores (Student-t, on ``log`` scores with ``scale="log"``); NaNs for < 2 seeds."""
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {list(SCALES)}, got {scale!r}")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    if n_fresh < 1:
        raise ValueError(f"n_fresh must be >= 1, got {n_fresh}")
    x = np.asarray(committed, dtype=float)
    if len(x) < 2 or not np.all(np.isfinite(x)):
        return math.nan, math.nan
    if scale == "log":
        if np.any(x <= 0):
            raise ValueError(f"scale 'log' needs positive scores, got {x.tolist()}")
        x = np.log(x)
    from scipy.stats import t

    half = float(t.ppf(0.5 + level / 2, len(x) - 1)) * float(np.std(x, ddof=1)) * math.sqrt(1 / len(x) + 1 / n_fresh)
    low, high = float(np.mean(x)) - half, float(np.mean(x)) + half
    return (math.exp(low), math.exp(high)) if scale == "log" else (low, high)


def _mean(scores: Sequence[float], scale: str) -> float:
    x = np.asarray(scores, dtype=float)
    if len(x) == 0 or not np.all(np.isfinite(x)):
        return math.nan
    return float(np.exp(np.mean(np.log(x)))) if scale == "log" and np.all(x > 0) else float(np.mean(x))


def judge_families(fresh: Mapping[str, Sequence[float]], committed: Mapping[str, Sequence[float]], *,
                   fresh_verdicts: Mapping[str, str] | None = None,
                   committed_verdicts: Mapping[str, str] | None = None,
                   level: float = 0.95, scale: str = "log") -> list[FamilyVerdict]:
    """Judge every family of either run: ``fresh`` and ``committed`` map a family to its per-seed scores,
    the verdicts (optional) map a family to a verdict string drawn from the scores. The score shown is the
    mean over seeds (geometric with ``scale="log"``). A family missing on one side differs."""
    fresh_verdicts, committed_verdicts = dict(fresh_verdicts or {}), dict(committed_verdicts or {})
    out = []
    for fam in sorted(set(fresh) | set(committed)):
        f, c = list(fresh.get(fam, ())), list(committed.get(fam, ()))
        low, high = prediction_interval(c, max(len(f), 1), level, scale) if f and c else (math.nan, math.nan)
        score = _mean(f, scale)
        fv, cv = fresh_verdicts.get(fam), committed_verdicts.get(fam)
        if not f or not c:
            status = DIFFERS
        elif len(c) < 2:
            status = NOT_JUDGED
        else:
            status = REPRODUCED if (low <= score <= high and fv == cv) else DIFFERS
        out.append(FamilyVerdict(fam, score, len(f), _mean(c, scale), low, high, len(c), fv, cv, status))
    return out


@dataclass(frozen=True)
class MainJobAgents:
    """The main job's trained agents in ``episodes.csv``: rows of ``policy_kind == "agent"``, policy
    ``<algo>/<Task>_<seed>``; the family is ``<algo> on <Task> [<scenario>]``; a seed's score is the mean
    over its episodes of the task's headline error (``force_err_rms_post`` where the task's baselines have
    it, else ``task_err_rms_post``, as ``constrained-compare`` words its verdicts), the verdict whether the
    family's mean beats the best baseline's mean on it."""

    file: str = "episodes.csv"
    kind_column: str = "policy_kind"
    agent_kind: str = "agent"

    def is_agent(self, df) -> np.ndarray:
        return (df[self.kind_column] == self.agent_kind).to_numpy()

    def scores(self, df) -> tuple[dict[str, list[float]], dict[str, str]]:
        """Per family, the per-seed scores and the verdict, from one ``episodes.csv`` (text cells)."""
        import pandas as pd

        num = df.copy()
        for col in ("force_err_rms_post", "task_err_rms_post"):
            num[col] = pd.to_numeric(num[col], errors="coerce")
        scores: dict[str, list[float]] = {}
        verdicts: dict[str, str] = {}
        for (task, scenario), g in num.groupby(["task", "scenario"]):
            base = g[g[self.kind_column] != self.agent_kind]
            col = "force_err_rms_post" if base["force_err_rms_post"].notna().any() else "task_err_rms_post"
            best = base.groupby("policy")[col].mean().min() if len(base) else math.nan
            agents = g[g[self.kind_column] == self.agent_kind]
            for policy, rows in agents.groupby("policy"):
                algo = str(policy).split("/")[0]
                fam = f"{algo} on {task} [{scenario}] ({col})"
                scores.setdefault(fam, []).append(float(rows[col].mean()))
            for fam in [k for k in scores if k.endswith(f" on {task} [{scenario}] ({col})")]:
                mean = float(np.mean(scores[fam]))
                verdicts[fam] = ("beats the best baseline" if mean <= best else "worse than the best baseline")
        return scores, verdicts

    def judge(self, fresh, committed) -> list[FamilyVerdict]:
        (fs, fv), (cs, cv) = self.scores(fresh), self.scores(committed)
        return judge_families(fs, cs, fresh_verdicts=fv, committed_verdicts=cv)


@dataclass(frozen=True)
class SeedScoredAgents:
    """Trained-agent rows of a results table that carries its own score: rows of ``kind_column ==
    agent_kind`` in ``file``; the family is the values of ``family_columns``; each training seed
    (``seed_column``) scores the mean of ``score_column`` over its rows; no verdicts unless
    ``verdict(family_mean) -> str`` is given. A study's per-run scores plug in here (e.g. family, task
    and scenario columns, the run column as the seed, its score column)."""

    file: str
    family_columns: tuple[str, ...]
    seed_column: str
    score_column: str
    kind_column: str = "policy_kind"
    agent_kind: str = "agent"
    scale: str = "log"
    verdict: object = None

    def is_agent(self, df) -> np.ndarray:
        return (df[self.kind_column] == self.agent_kind).to_numpy()

    def scores(self, df) -> tuple[dict[str, list[float]], dict[str, str]]:
        import pandas as pd

        rows = df[df[self.kind_column] == self.agent_kind].copy()
        rows[self.score_column] = pd.to_numeric(rows[self.score_column], errors="coerce")
        scores: dict[str, list[float]] = {}
        for keys, g in rows.groupby(list(self.family_columns)):
            fam = " / ".join(str(k) for k in (keys if isinstance(keys, tuple) else (keys,)))
            scores[fam] = [float(s[self.score_column].mean()) for _, s in g.groupby(self.seed_column)]
        verdicts = ({f: self.verdict(_mean(v, self.scale)) for f, v in scores.items()}
                    if callable(self.verdict) else {})
        return scores, verdicts

    def judge(self, fresh, committed) -> list[FamilyVerdict]:
        (fs, fv), (cs, cv) = self.scores(fresh), self.scores(committed)
        return judge_families(fs, cs, fresh_verdicts=fv, committed_verdicts=cv, scale=self.scale)


__all__ = ["DIFFERS", "NOT_JUDGED", "REPRODUCED", "FamilyVerdict", "MainJobAgents", "SeedScoredAgents",
           "judge_families", "prediction_interval"]
