"""Each function of the study's statistics (agents/experiments/study/statistics.py) against an oracle of its
own: hand loops over resamples, sorted-order quantiles, scipy's gmean, a hand-written Holm step-down, and
the exact counts of the bootstrap p-values at their boundaries (ties)."""

from __future__ import annotations

import math
import warnings
import zlib

import numpy as np
import pytest
from scipy.stats import gmean

from agents.experiments.study import statistics as st


def test_iqm_drops_a_quarter_at_each_end_along_the_axis():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(8, 3))
    expected = np.sort(x, axis=0)[2:6].mean(axis=0)          # 8 values: drop 2 low, 2 high
    np.testing.assert_allclose(st.iqm(x, axis=0), expected, rtol=1e-12)
    np.testing.assert_allclose(st.iqm(x.T, axis=1), expected, rtol=1e-12)
    assert st.iqm(np.array([5.0]), axis=0) == 5.0


def _sorted_quantiles(draws: np.ndarray) -> tuple[float, float]:
    """The inverted-CDF 2.5 and 97.5 % quantiles: the ⌈q·n⌉-th smallest draw."""
    s = np.sort(draws)
    n = len(s)
    return float(s[math.ceil(0.025 * n) - 1]), float(s[math.ceil(0.975 * n) - 1])


def test_an_estimate_is_its_value_with_the_inverted_cdf_quantiles_of_its_draws():
    draws = np.random.default_rng(2).permutation(np.arange(1.0, 201.0))
    est = st.Estimate.of(7, draws)
    assert (est.value, est.low, est.high) == (7.0, *_sorted_quantiles(draws)) == (7.0, 5.0, 195.0)
    assert isinstance(est.value, float) and isinstance(est.low, float)
    with_inf = np.concatenate([np.arange(1.0, 100.0), [np.inf] * 3])
    assert st.Estimate.of(1.0, with_inf).high == math.inf    # a "never" draw stays infinite
    assert est.text() == "7 [5, 195]" and est.text(scale=1e3, digits=2) == "7e+03 [5e+03, 2e+05]"
    np.testing.assert_array_equal(est.draws, draws)          # the draws kept beside the interval
    fine = st.Estimate.of(1.23456, np.array([1.11111, 2.22222]))
    assert fine.text() == "1.23 [1.11, 2.22]" and fine.text(digits=5) == "1.2346 [1.1111, 2.2222]"


@pytest.mark.parametrize("value, draws", [(1.0, [1.0, np.nan]), (math.nan, [1.0, 2.0])])
def test_an_estimate_of_nan_is_refused(value, draws):
    with pytest.raises(ValueError, match=r"^a bootstrap statistic must not be NaN \(0/0 or a missing value\)$"):
        st.Estimate.of(value, np.array(draws))


def test_fmt_gives_significant_digits_and_names_non_finite_values():
    assert [st.fmt(x) for x in (math.nan, math.inf, -math.inf, 0.0123456, 1234.5)] == \
        ["n/a", "∞", "-∞", "0.0123", "1.23e+03"]
    assert st.fmt(2.0 / 3.0, digits=5) == "0.66667"


def test_the_resampler_refuses_empty_designs_naming_both_sizes():
    for n, reps in ((0, 10), (5, 0)):
        with pytest.raises(ValueError, match=rf"needs >= 1 episode and >= 1 resample, got {n}, {reps}"):
            st.Resampler(n, reps, 0, "WallPolish")
    one = st.Resampler(1, 1, 0, "WallPolish")              # the smallest design: one episode, one resample
    np.testing.assert_array_equal(one.weights, [[1.0]])


def test_draws_come_from_the_seed_and_the_crc32_of_the_names_as_documented():
    # the documented derivation, so that the numbers are the same on every machine and in any row order
    r = st.Resampler(6, 50, 11, "CircleConstraint")
    crc = [zlib.crc32(n.encode()) for n in ("CircleConstraint", "episodes")]
    counts = np.random.default_rng([11, *crc]).multinomial(6, np.full(6, 1 / 6), size=50)
    np.testing.assert_array_equal(r.weights, counts / 6)
    crc = [zlib.crc32(n.encode()) for n in ("CircleConstraint", "seeds", "residual_sac")]
    picks = np.random.default_rng([11, *crc]).integers(0, 4, size=(50, 4))
    np.testing.assert_array_equal(r.seed_indices("residual_sac", 4), picks)


def test_episode_weights_are_multinomial_draws_that_sum_to_one():
    r = st.Resampler(7, 500, 3, "FineMotion")
    assert r.weights.shape == (500, 7) and (r.reps, r.seed, r.task) == (500, 3, "FineMotion")
    np.testing.assert_allclose(r.weights.sum(axis=1), 1.0, rtol=1e-12)
    counts = r.weights * 7
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)   # whole episodes drawn
    assert abs(counts.mean() - 1.0) < 0.05 and counts.var() == pytest.approx(6 / 7, rel=0.1)  # multinomial
    again = st.Resampler(7, 500, 3, "FineMotion")
    np.testing.assert_array_equal(again.weights, r.weights)
    assert not np.array_equal(st.Resampler(7, 500, 4, "FineMotion").weights, r.weights)
    assert not np.array_equal(st.Resampler(7, 500, 3, "WallPolish").weights, r.weights)


def test_seed_indices_are_a_rows_own_uniform_draws_and_zero_for_one_run():
    r = st.Resampler(4, 2000, 0, "T")
    one = r.seed_indices("baseline", 1)
    assert one.shape == (2000, 1) and not one.any() and one.dtype.kind == "i"
    a = r.seed_indices("agent", 5)
    assert a.shape == (2000, 5) and a.min() == 0 and a.max() == 4
    assert np.bincount(a.ravel(), minlength=5) == pytest.approx(np.full(5, 2000), rel=0.1)
    np.testing.assert_array_equal(r.seed_indices("agent", 5), a)
    assert not np.array_equal(r.seed_indices("other", 5), a)
    two = r.seed_indices("agent", 2)
    assert two.shape == (2000, 2) and set(np.unique(two)) == {0, 1}


def test_resampled_run_means_equal_a_hand_loop_over_resamples():
    rng = np.random.default_rng(5)
    values = rng.normal(size=(3, 2, 6))
    values[1, 0, 2] = np.nan                                  # one missing episode
    values[2, 1, :] = np.nan                                  # a run with no value in a scenario
    r = st.Resampler(6, 40, 9, "T")
    got = r.run_means("agent", values)
    picks = r.seed_indices("agent", 3)
    assert got.shape == (40, 3, 2)
    for b in range(40):
        for j in range(3):
            run = picks[b, j]
            for s in range(2):
                v, w = values[run, s], r.weights[b]
                ok = ~np.isnan(v)
                if not (w[ok] > 0).any():
                    assert np.isnan(got[b, j, s])
                else:
                    assert got[b, j, s] == pytest.approx(np.sum(v[ok] * w[ok]) / np.sum(w[ok]), rel=1e-12)


@pytest.mark.parametrize("shape", [(2, 6), (1, 2, 5)])
def test_run_means_refuse_values_of_the_wrong_shape_naming_the_row(shape):
    with pytest.raises(ValueError, match=r"agent: values must be \[run, scenario, 6 episodes\], got"):
        st.Resampler(6, 3, 0, "T").run_means("agent", np.zeros(shape))


def test_plain_run_means_are_nan_means_with_nan_for_no_value():
    values = np.array([[[1.0, 2.0, np.nan], [np.nan, np.nan, np.nan]], [[3.0, 5.0, 10.0], [np.nan, 4.0, np.nan]]])
    got = st.run_means(values)
    np.testing.assert_allclose(got, [[1.5, np.nan], [6.0, 4.0]], rtol=1e-15)   # one value: its own mean


def test_wins_count_lower_errors_one_and_ties_half():
    row = np.array([[[1.0, 2.0, 3.0]], [[3.0, 2.0, 1.0]]])
    ref = np.array([[[2.0, 2.0, 2.0]]])
    np.testing.assert_array_equal(st.wins(row, ref), [[[1.0, 0.5, 0.0]], [[0.0, 0.5, 1.0]]])
    for bad in (np.zeros((2, 1, 3)), np.zeros((1, 1, 4)), np.zeros((1, 2, 3))):
        with pytest.raises(ValueError, match="the reference must be one run on the same episodes"):
            st.wins(row, bad)


def test_ratio_defines_zero_over_zero_as_one_and_a_over_zero_as_inf():
    got = st.ratio(np.array([2.0, 0.0, 3.0, 0.0]), np.array([4.0, 0.0, 0.0, 5.0]))
    np.testing.assert_array_equal(got, [0.5, 1.0, np.inf, 0.0])
    assert st.ratio(6, 3) == 2.0


def test_the_geometric_mean_is_scipys_with_zero_and_inf_propagating():
    x = np.random.default_rng(7).uniform(0.1, 10.0, size=(5, 4))
    np.testing.assert_allclose(st.geometric_mean(x, axis=1), gmean(x, axis=1), rtol=1e-12)
    np.testing.assert_allclose(st.geometric_mean(x, axis=0), gmean(x, axis=0), rtol=1e-12)
    assert st.geometric_mean(np.array([0.0, 4.0]), axis=0) == 0.0
    assert st.geometric_mean(np.array([np.inf, 4.0]), axis=0) == np.inf


def test_p_values_count_the_null_side_with_ties_where_the_null_puts_them():
    draws = np.array([0.5, 1.0, 1.0, 1.5, 2.0])
    assert st.p_not_below(draws, 1.0) == 5 / 6        # H0: ≥ 1 holds for 4 draws (ties included)
    assert st.p_not_above(draws, 1.0) == 4 / 6        # H0: ≤ 1 holds for 3 draws
    assert st.p_exceeds(np.array([-1.0, 0.0, 0.0, 2.0])) == 2 / 5   # H0: > 0 for 1 draw; a tie is H1's
    assert st.p_not_below(np.array([3.0, 4.0]), 1.0) == 1.0 and st.p_not_above(np.array([3.0]), 1.0) == 0.5


def _holm_by_hand(p: list[float], alpha: float) -> tuple[list[bool], list[float]]:
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    adjusted, reject, running, stop = [0.0] * m, [False] * m, 0.0, False
    for k, i in enumerate(order):
        running = max(running, min(1.0, (m - k) * p[i]))
        adjusted[i] = running
        stop = stop or p[i] > alpha / (m - k)
        reject[i] = not stop
    return reject, adjusted


@pytest.mark.parametrize("alpha", [0.05, 0.2])
def test_holm_is_the_step_down_by_hand(alpha):
    p = [0.01, 0.04, 0.03, 0.2, 0.005]
    reject, adjusted = st.holm(p, alpha=alpha)
    want_reject, want_adjusted = _holm_by_hand(p, alpha)
    assert reject.tolist() == want_reject
    np.testing.assert_allclose(adjusted, want_adjusted, rtol=1e-12)
    single_reject, single_adjusted = st.holm([0.01], alpha=alpha)   # a family of one: no correction
    assert single_reject.tolist() == [True] and single_adjusted.tolist() == [0.01]
    empty_reject, empty_adjusted = st.holm([])
    assert empty_reject.shape == (0,) and empty_reject.dtype == bool and empty_adjusted.shape == (0,)


def test_holm_uses_the_default_familywise_level():
    reject, _ = st.holm([0.03, 0.2])                   # 0.03 > 0.05 / 2: nothing at 5 %
    assert reject.tolist() == [False, False] and st.ALPHA == 0.05 and st.TRIM == 0.25
    assert st.holm([0.02, 0.2])[0].tolist() == [True, False]


def test_the_smallest_two_sided_p_value_of_b_resamples():
    assert st.smallest_p(9999) == 2 / 10000


def test_the_edge_cases_are_computed_without_numpy_warnings():
    # 0/0, a/0, log 0 and runs without a value are defined results here, not numerical accidents
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert st.ratio(np.array([0.0, 1.0]), np.array([0.0, 0.0])).tolist() == [1.0, np.inf]
        assert st.geometric_mean(np.array([0.0, 2.0]), axis=0) == 0.0
        assert st.geometric_mean(np.array([np.inf, 0.0]), axis=0) != 1.0       # inf·0: NaN, no warning
        assert np.isnan(st.run_means(np.full((1, 1, 3), np.nan))).all()
        r = st.Resampler(3, 5, 0, "T")
        assert np.isnan(r.run_means("a", np.full((1, 1, 3), np.nan))).all()
