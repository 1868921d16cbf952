"""Study statistics with rliable (Agarwal et al. 2021): IQM, stratified bootstrap CIs, P(improvement), profiles.

Scores are *errors* (lower is better) in SI units. An episode's score is its
headline metric, or the task's ``failure_value`` when the episode terminated
early (collision, force limit, unstable, workspace) or the metric does not
exist for it. Every policy is evaluated on the same episodes, so a policy's
results form a cube ``[run, scenario, episode]``: agents have one run per
training seed, a baseline (no training) has one run.

* **IQM** of a policy over a scenario group: for each scenario the
  interquartile mean (``rliable.metrics.aggregate_iqm``) of its run scores (a
  run score: the mean over that scenario's evaluation episodes), then the mean
  over the group's scenarios: the trimming acts on runs within a scenario
  (pooling runs of scenarios whose errors differ by 10^4 would let it pick
  scenarios instead), and the mean is in the metric's units, so scenarios
  with large errors dominate it; the ratio below is the scale-free summary. 95 % CI by rliable's stratified
  bootstrap (``get_interval_estimates``, percentile method): over training
  seeds (stratified by scenario) for agents; for a baseline, which has one
  run, over its evaluation episodes (stratified by scenario). Never over
  copies of one episode: a group whose episodes are all identical gets a
  zero-width CI only if they really are identical.
* **Ratio** to the prior: each run score divided by the prior's mean on the
  same scenario (a prior-normalised score, as rliable normalises per task),
  then the IQM over runs × scenarios; for one scenario this is IQM(agent) /
  mean(prior). CI by rliable's independent stratified bootstrap of both
  (an agent over seeds, a baseline row and the prior over their episodes).
* **P(improvement)**: ``rliable.metrics.probability_of_improvement`` of the
  agent over its prior on negated errors: the probability that a training seed
  of the agent has a lower run score than the prior (Mann-Whitney), averaged
  over the group's scenarios; CI over training seeds.
* **Performance profiles**: the fraction of evaluation episodes with error
  ≤ τ (``rliable.library.create_performance_profile`` on negated errors), CI
  bands over training seeds.

rliable draws its bootstrap indices from NumPy's global RNG: every call here
seeds it (``seed``) and restores the previous state, so the numbers are
reproducible.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

#: Terminations that end an episode early (the episode scores the task's failure value).
from constrained_envs.terminations import TERMINATIONS as EARLY  # the one list the env ends episodes with


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95 % CI; ``basis`` says what the CI resamples."""

    value: float
    low: float
    high: float
    basis: str

    def text(self, scale: float = 1.0, digits: int = 3) -> str:
        """``value [low, high]`` in ``scale`` units (e.g. 1e3 for mm)."""
        def f(x: float) -> str:
            return "n/a" if not math.isfinite(x) else f"{x * scale:.{digits}g}"

        return f"{f(self.value)} [{f(self.low)}, {f(self.high)}]"


def episode_scores(values: Sequence[float | None], terminations: Sequence[str], failure_value: float) -> np.ndarray:
    """Per-episode errors: the metric, or ``failure_value`` for early terminations and missing values."""
    out = np.empty(len(values))
    for i, (v, term) in enumerate(zip(values, terminations, strict=True)):
        bad = term in EARLY or v is None or not math.isfinite(float(v))
        out[i] = failure_value if bad else float(v)
    return out


@contextlib.contextmanager
def _seeded(seed: int) -> Iterator[None]:
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _check(cube: np.ndarray) -> np.ndarray:
    cube = np.asarray(cube, dtype=float)
    if cube.ndim != 3 or 0 in cube.shape:
        raise ValueError(f"a score cube is [run, scenario, episode] with no empty axis, got shape {cube.shape}")
    if not np.all(np.isfinite(cube)):
        raise ValueError("a score cube must be finite (missing episodes are not allowed)")
    return cube


def _mean_of_scenario_iqms(m: np.ndarray) -> np.ndarray:
    """Mean over the columns (scenarios) of each column's IQM over its rows (runs)."""
    from rliable import metrics

    return np.array([np.mean([metrics.aggregate_iqm(m[:, j]) for j in range(m.shape[1])])])


def iqm(cube: np.ndarray, reps: int, seed: int) -> Estimate:
    """Mean over scenarios of the IQM of the run scores, with its stratified-bootstrap 95 % CI (see the
    module docstring)."""
    from rliable import library as rly

    cube = _check(cube)
    if cube.shape[0] > 1:
        matrix, basis, func = cube.mean(axis=2), f"{cube.shape[0]} training seeds", _mean_of_scenario_iqms
    else:
        matrix, basis = cube[0].T, f"{cube.shape[2]} episodes x {cube.shape[1]} scenario(s)"

        def func(m: np.ndarray) -> np.ndarray:
            return _mean_of_scenario_iqms(m.mean(axis=0, keepdims=True))
    with _seeded(seed):
        point, interval = rly.get_interval_estimates({"x": matrix}, func, reps=reps)
    return Estimate(float(point["x"][0]), float(interval["x"][0, 0]), float(interval["x"][1, 0]), basis)


def ratio(cube: np.ndarray, prior: np.ndarray, reps: int, seed: int) -> Estimate:
    """IQM of the prior-normalised run scores (see the module docstring) with an independent
    stratified-bootstrap 95 % CI."""
    from rliable import library as rly
    from rliable import metrics

    cube, prior = _check(cube), _check(prior)
    if prior.shape[0] != 1 or cube.shape[1] != prior.shape[1]:
        raise ValueError(f"the prior must be one run on the same scenarios: {cube.shape} vs {prior.shape}")
    # A one-run row (a baseline) resamples its own episodes too, as in :func:`iqm`.
    x, y = (cube.mean(axis=2) if cube.shape[0] > 1 else cube[0].T), prior[0].T

    def func(mx: np.ndarray, my: np.ndarray) -> np.ndarray:
        runs = mx if cube.shape[0] > 1 else mx.mean(axis=0, keepdims=True)
        return np.array([metrics.aggregate_iqm(runs / my.mean(axis=0, keepdims=True))])
    with _seeded(seed):
        point, interval = rly.get_interval_estimates({"r": [x, y]}, func, reps=reps)
    return Estimate(float(point["r"][0]), float(interval["r"][0, 0]), float(interval["r"][1, 0]),
                    f"{cube.shape[0]} seeds; prior over {prior.shape[2]} episodes")


def improvement_probability(cube: np.ndarray, prior: np.ndarray, reps: int, seed: int) -> Estimate:
    """P(a training seed's run score is lower than the prior's), averaged over scenarios, CI over seeds."""
    from rliable import library as rly
    from rliable import metrics

    cube, prior = _check(cube), _check(prior)
    x, y = -cube.mean(axis=2), -prior.mean(axis=2)

    def func(mx: np.ndarray, my: np.ndarray) -> np.ndarray:
        return np.array([metrics.probability_of_improvement(mx, my)])
    with _seeded(seed):
        point, interval = rly.get_interval_estimates({"p": [x, y]}, func, reps=reps)
    return Estimate(float(point["p"][0]), float(interval["p"][0, 0]), float(interval["p"][1, 0]),
                    f"{cube.shape[0]} training seeds")


def episode_noise_share(cube: np.ndarray) -> np.ndarray:
    """Per scenario: how much of the spread of run scores between training seeds episode sampling could explain.

    A run score is the mean of its ``E`` evaluation episodes, so drawing other episodes of the scenario would
    move it by a variance of about ``σ²_episodes / E`` (σ² of that run's episode scores, ddof 1). The share is
    that variance, averaged over runs, divided by the variance of the run scores between training seeds (ddof
    1). The CIs of :func:`iqm` and :func:`ratio` resample training seeds only, on the fixed episodes every
    policy shares; a small share says they are not missing much by that. Well above 1 means the episodes, not
    the seeds, set the spread. 0 when every episode of every run scores the same; ``inf`` when episodes vary but
    the run scores do not. Needs ≥ 2 runs and ≥ 2 episodes (``ValueError``)."""
    cube = _check(cube)
    if cube.shape[0] < 2 or cube.shape[2] < 2:
        raise ValueError(f"episode noise needs >= 2 runs and >= 2 episodes per scenario, got shape {cube.shape}")
    within = cube.var(axis=2, ddof=1).mean(axis=0) / cube.shape[2]
    between = cube.mean(axis=2).var(axis=0, ddof=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = within / between
    return np.where(within == 0.0, 0.0, share)


def profile_matrix(cube: np.ndarray) -> np.ndarray:
    """Rows to resample for a performance profile: training seeds × (scenario·episode), or, for one run,
    episodes × scenarios."""
    cube = _check(cube)
    if cube.shape[0] > 1:
        return cube.reshape(cube.shape[0], -1)
    return cube[0].T


def performance_profiles(cubes: dict[str, np.ndarray], taus: np.ndarray, reps: int, seed: int,
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Fraction of episodes with error ≤ τ per policy, and its 95 % CI band (2 × len(taus))."""
    from rliable import library as rly

    scores = {k: -profile_matrix(c) for k, c in cubes.items()}
    with _seeded(seed):
        profiles, cis = rly.create_performance_profile(scores, -np.asarray(taus, dtype=float), reps=reps)
    return profiles, cis


__all__ = ["EARLY", "Estimate", "episode_noise_share", "episode_scores", "improvement_probability", "iqm",
           "performance_profiles", "profile_matrix", "ratio"]
