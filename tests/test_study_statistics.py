"""The study's statistics on synthetic data with known answers: IQM, the joint paired bootstrap, the
scale-free aggregate, the paired probability of improvement, Holm, the safety guards and the verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from agents.experiments.study.analysis import HELD_OUT, TaskStats, cell, compare, decide, why_unresolved
from agents.experiments.study.safety import GUARDS, guard
from agents.experiments.study.statistics import (
    Estimate,
    Resampler,
    holm,
    iqm,
    p_exceeds,
    p_not_below,
    run_means,
    smallest_p,
    wins,
)
from agents.experiments.study.tables import VALUE_COLUMNS, TaskRows

SCENARIOS = ["randomised", "control", "fault_a", "fault_b"]
GROUPS = {"in_distribution": ["randomised"], "control": ["control"], "held_out": ["fault_a", "fault_b"]}


def task_rows(scores: dict[str, np.ndarray], **columns: dict[str, np.ndarray]) -> TaskRows:
    """A :class:`TaskRows` from score arrays ``[run, scenario, episode]`` (4 scenarios); safety columns 0
    (clearance 1 mm, chattering 0.2) unless given in ``columns[column][row]``."""
    episodes = next(iter(scores.values())).shape[2]
    values = {}
    for row, s in scores.items():
        base = {c: np.zeros_like(s) for c in VALUE_COLUMNS}
        base.update(score=s, min_clearance=np.full_like(s, 1e-3), chattering=np.full_like(s, 0.2))
        for column, by_row in columns.items():
            if row in by_row:
                base[column] = by_row[row]
        values[row] = base
    return TaskRows("T", SCENARIOS, GROUPS, [(0, e) for e in range(episodes)],
                    {r: list(range(s.shape[0])) for r, s in scores.items()}, values)


def _episodes(e: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).lognormal(0.0, 1.0, e)  # errors spread over a decade


# --- IQM and resampling ---------------------------------------------------------------------------
def test_iqm_is_rliables_interquartile_mean():
    from rliable import metrics

    x = np.random.default_rng(1).random((10, 3))
    assert iqm(x, 0) == pytest.approx([metrics.aggregate_iqm(x[:, j]) for j in range(3)])


def test_resampled_means_have_the_bootstrap_variance_of_episodes_and_of_seeds():
    """One run: the variance of the resampled episode means is var(x)/E (ddof 0); episodes all alike: the
    variance of the resampled seed means is var(v)/S. Both known in closed form."""
    rng = np.random.default_rng(2)
    x = rng.normal(size=40)
    r = Resampler(40, 20000, seed=3, task="T")
    draws = r.run_means("baseline", x[None, None, :])[:, 0, 0]
    assert draws.mean() == pytest.approx(x.mean(), abs=0.01)
    assert draws.var() == pytest.approx(x.var() / 40, rel=0.05)
    v = rng.normal(size=8)
    seeds = r.run_means("agent", np.repeat(v[:, None, None], 40, axis=2))[:, :, 0].mean(axis=1)
    assert seeds.var() == pytest.approx(v.var() / 8, rel=0.05)


def test_resamples_are_reproducible_and_independent_of_row_order():
    x = np.random.default_rng(4).random((5, 2, 6))
    a = Resampler(6, 50, seed=0, task="T")
    b = Resampler(6, 50, seed=0, task="T")
    b.run_means("other", x)  # another row drawn first changes nothing
    np.testing.assert_array_equal(a.run_means("row", x), b.run_means("row", x))
    assert not np.array_equal(a.run_means("row", x), Resampler(6, 50, seed=1, task="T").run_means("row", x))


def test_run_means_ignore_missing_values():
    v = np.array([[[1.0, np.nan, 3.0], [np.nan, np.nan, np.nan]]])
    out = run_means(v)
    assert out[0, 0] == pytest.approx(2.0) and np.isnan(out[0, 1])


# --- paired comparisons -------------------------------------------------------------------------
def test_the_ratio_ci_is_paired_over_the_shared_episodes():
    """An agent with half the prior's error on every episode (2 % seed spread) while the episodes' errors span
    a decade: its own error's CI is wide, its paired ratio's CI is tight around 0.5. Resampling the agent's
    and the prior's episodes independently would make the ratio's CI as wide as the error's."""
    e = _episodes(20)
    prior = np.tile(e, (1, 4, 1))
    agent = 0.5 * prior * (1 + 0.02 * np.random.default_rng(5).normal(size=(8, 1, 1)))
    stats = TaskStats(task_rows({"prior": prior, "agent": agent}), reps=2000, seed=0)
    c = cell(stats, "agent", "fault_a", {"prior": "prior"}, claim=True)
    r = c.comparisons["prior"].ratio
    assert r.low > 0.48 and r.high < 0.52
    assert (c.error.high - c.error.low) / c.error.value > 0.3


def test_the_held_out_aggregate_is_the_geometric_mean_of_ratios():
    """10x worse on a fault where the prior errs by 1 µm, 10x better on one where it errs by 1 m: the
    geometric mean is 1 (an arithmetic mean of errors or ratios would say 10x better or 5x worse)."""
    e = _episodes(12)
    prior = np.stack([e, e, 1e-6 * e, 1.0 * e])[None]
    agent = prior * np.array([1.0, 1.0, 10.0, 0.1])[None, :, None] * np.ones((6, 1, 1))
    stats = TaskStats(task_rows({"prior": prior, "agent": agent}), reps=500, seed=0)
    c = cell(stats, "agent", HELD_OUT, {"prior": "prior"}, claim=True).comparisons["prior"]
    assert c.ratio.value == pytest.approx(1.0) and c.ratio.low == pytest.approx(1.0)


def test_probability_of_improvement_is_paired_with_ties_counted_half():
    ref = np.array([[[1.0, 2.0, 3.0, 4.0]]])
    row = np.array([[[0.5, 2.0, 3.5, 1.0]], [[0.5, 2.5, 2.0, 5.0]]])  # wins 1+0.5+0+1, 1+0+1+0
    assert wins(row, ref).mean() == pytest.approx((2.5 + 2.0) / 8)
    stats = TaskStats(task_rows({"ref": np.tile(ref, (1, 4, 1)), "row": np.tile(row, (1, 4, 1))}), reps=200, seed=0)
    c = compare(stats, "row", "ref", [0], claim=False)
    assert c.improvement.value == pytest.approx(4.5 / 8)


def test_ratio_ci_covers_the_true_ratio_about_95_percent_of_the_time():
    """200 synthetic studies whose true ratio is 0.5: agent = 0.5 · prior + an episode effect every seed shares
    (mean 0 over the population of episodes) + a seed effect + noise. The paired percentile CI must cover 0.5
    in 88-99 % of them (binomial 95 % range of 200 draws at 0.95: 0.92-0.98, widened for the percentile
    method); resampling seeds only, it would miss the shared episode effect and cover about half the time."""
    rng = np.random.default_rng(7)
    covered = 0
    for _ in range(200):
        e = rng.lognormal(0.0, 0.5, 20)
        prior = np.tile(e, (1, 4, 1))
        agent = (0.5 * prior + rng.normal(0, 0.15, (1, 1, 20)) + rng.normal(0, 0.03, (10, 1, 1))
                 + rng.normal(0, 0.1, (10, 4, 20)))
        stats = TaskStats(task_rows({"prior": prior, "agent": agent}), reps=400, seed=int(rng.integers(1 << 30)))
        r = compare(stats, "agent", "prior", [2], claim=False).ratio
        covered += r.low <= 0.5 <= r.high
    assert 0.88 <= covered / 200 <= 0.99, covered


# --- p-values, Holm, guards, verdicts --------------------------------------------------------------
def test_bootstrap_p_values_count_the_null_side_plus_one():
    draws = np.array([0.5, 0.8, 1.0, 1.2])
    assert p_not_below(draws, 1.0) == pytest.approx(3 / 5)
    assert p_exceeds(np.array([-1.0, 0.0, 0.5])) == pytest.approx(2 / 4)  # a tie at 0 is not harm
    assert smallest_p(999) == pytest.approx(0.002)


def test_holm_matches_a_hand_computation():
    reject, adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])
    assert list(reject) == [True, False, False, True]


@pytest.mark.parametrize("factor, holds", [(1.0, True), (1.05, True), (1.2, False), (35.0, False)])
def test_chattering_guard_is_non_inferiority_within_10_percent(factor, holds):
    spec = next(g for g in GUARDS if g.name == "chattering")
    rng = np.random.default_rng(8)
    ref = 0.2 + 0.002 * rng.normal(size=1000)
    result = guard(spec, (0.2 * factor, ref * factor), (0.2, ref))
    assert result.holds(0.05) is holds


def test_clearance_guard_treats_less_clearance_as_worse_and_zero_rates_as_equal():
    spec = next(g for g in GUARDS if g.name == "min_clearance")
    ref = np.full(100, 1e-3)
    assert guard(spec, (0.27e-3, ref * 0.27), (1e-3, ref)).holds(0.05) is False
    assert guard(spec, (2e-3, ref * 2), (1e-3, ref)).holds(0.05) is True
    failures = next(g for g in GUARDS if g.name == "failures")
    assert guard(failures, (0.0, np.zeros(100)), (0.0, np.zeros(100))).holds(0.05) is True
    assert guard(spec, (1e-3, ref), (float("nan"), np.full(100, np.nan))) is None  # not applicable


def test_verdicts_need_a_lower_error_and_safety_and_are_corrected_together():
    e = _episodes(30)
    prior = np.tile(e, (1, 4, 1))
    seeds = 1 + 0.01 * np.random.default_rng(9).normal(size=(6, 1, 1))
    rows = {"prior": prior, "good": 0.5 * prior * seeds, "chatty": 0.5 * prior * seeds, "bad": 2 * prior * seeds,
            "same": prior * (1 + 0.3 * np.random.default_rng(10).normal(size=(6, 1, 30)))}
    chatter = {"chatty": np.full((6, 4, 30), 7.0)}
    stats = TaskStats(task_rows(rows, chattering=chatter), reps=2000, seed=0)
    cells = [cell(stats, r, "fault_a", {"prior": "prior"}, claim=True) for r in rows if r != "prior"]
    assert decide(cells) == 4
    verdicts = {c.row: c.comparisons["prior"] for c in cells}
    assert verdicts["good"].verdict == "better" and verdicts["bad"].verdict == "worse"
    assert verdicts["chatty"].verdict == "unresolved" and "chattering" in why_unresolved(verdicts["chatty"])
    assert verdicts["same"].verdict == "unresolved"
    assert verdicts["good"].p_adjusted == pytest.approx(4 * smallest_p(2000))  # Holm: 4 x the floor


def test_too_few_resamples_cannot_resolve_a_large_family():
    """With 200 resamples the smallest p is 0.01: 10 claims at Holm's 0.005 first step resolve nothing."""
    e = _episodes(30)
    prior = np.tile(e, (1, 4, 1))
    rows = {"prior": prior, **{f"good{i}": 0.2 * prior * np.ones((5, 1, 1)) for i in range(10)}}
    stats = TaskStats(task_rows(rows), reps=200, seed=0)
    cells = [cell(stats, r, "fault_a", {"prior": "prior"}, claim=True) for r in rows if r != "prior"]
    decide(cells)
    assert all(c.comparisons["prior"].verdict == "unresolved" for c in cells)
    assert all(c.comparisons["prior"].ratio.high < 1 for c in cells)


def test_an_estimate_refuses_nan_draws():
    with pytest.raises(ValueError, match="NaN"):
        Estimate.of(1.0, np.array([1.0, np.nan]))
