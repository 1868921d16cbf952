"""The verdict rules at their boundaries: each case follows from the rule's own DESCRIPTION text
(the documented thresholds), so a moved threshold or a < for a ≤ fails here."""

from __future__ import annotations

import math

import pytest

from agents.experiments.reproduction import rules
from agents.experiments.reproduction.rules import MOVED, NOT, PART, REP


@pytest.mark.parametrize("m, expected", [
    (20.0, REP), (40.0, REP), (10.0, REP),         # r = 1, 2, 2 (paper 20)
    (5.0, PART), (60.0, PART), (4.0, PART),        # r = 4, 3, 5
    (100.0, PART), (100.5, NOT), (3.9, NOT),       # r = 5 is partly, beyond 5 not
])
def test_factor_two_and_five(m, expected):
    assert "r ≤ 2 ⇒ reproduced" in rules.Factor.DESCRIPTION and "r ≤ 5 ⇒ partly" in rules.Factor.DESCRIPTION
    assert rules.Factor(20.0).verdict(m) == expected


@pytest.mark.parametrize("m, expected", [(0.01, REP), (0.0100001, PART), (0.1, PART), (0.105, NOT), (0.1001, NOT)])
def test_below_threshold_and_ten_times_it(m, expected):
    assert rules.Below(0.01, "δ").verdict(m) == expected


@pytest.mark.parametrize("m, expected", [(3.0, REP), (2.99, PART), (0.3, PART), (0.299, NOT), (math.nan, NOT)])
def test_ratio_at_least(m, expected):
    assert rules.RatioAtLeast(3.0).verdict(m) == expected


def _estimates(start, end, err_start, err_end):
    return {"theta_hat_start": start, "theta_hat_end": end, "theta_err_start": err_start, "theta_err_end": err_end}


def test_only_estimates_that_moved_are_judged():
    seven = [0.0] * 7
    assert rules.estimate_change(None) == "no estimates"
    assert rules.estimate_change({"x": 1}) == "no estimates"
    still = _estimates([1.0] * 7, [1.0] * 7, [1.0] * 7, [0.0] * 7)  # θ̂ unchanged, far from 0
    assert rules.estimate_change(still) == "estimates did not move / not finite"
    assert rules.Converge().verdict(still) == NOT
    # exactly MOVED is not "moved" (> MOVED); one just above is
    edge = _estimates(seven, [MOVED] + seven[1:], [1.0] * 7, [0.0] * 7)
    assert rules.estimate_change(edge) == "estimates did not move / not finite"
    moved = _estimates(seven, [2 * MOVED, 0.5] + seven[2:], [1.0, 2.0] + [9.0] * 5, [0.25, 0.5] + [9.0] * 5)
    assert rules.estimate_change(moved) == "Σ|θ̂−θ| 3 → 0.75 (theta1, theta2)"
    nan = _estimates(seven, [1.0] * 7, [1.0] * 7, [math.nan] * 7)
    assert rules.estimate_change(nan) == "estimates did not move / not finite"


@pytest.mark.parametrize("err_end, expected", [
    ([1.0, 0.5], REP),      # each error down by exactly 50 %
    ([1.01, 0.2], PART),    # one not halved, the sum down (1.21 < 3)
    ([2.0, 1.0], NOT),      # the sum equal: not down
    ([2.5, 1.0], NOT),
])
def test_converge_halves_every_error_or_lowers_the_sum(err_end, expected):
    d = _estimates([0.0] * 7, [1.0, 1.0] + [0.0] * 5, [2.0, 1.0] + [5.0] * 5, err_end + [5.0] * 5)
    assert rules.Converge().verdict(d) == expected


def test_converges_by_judges_at_its_time_then_the_final_values():
    # bounds (exact in binary): 0.25 · |Δz(0)| = 0.25 · 0.5 = 0.125 m, 0.25 · 8 N = 2 N
    rule = rules.ConvergesBy(time=3.0, fraction=0.25, force_scale=8.0)
    base = {"dz0": 0.5, "dz_final": 0.5, "df_final": 5.0}
    assert rule.verdict({**base, "dz_3s": 0.125, "df_3s": 2.0}) == REP  # on both bounds
    assert rule.verdict({**base, "dz_3s": 0.1251, "df_3s": 2.0}) == NOT
    assert rule.verdict({**base, "dz_3s": 0.125, "df_3s": 2.001}) == NOT
    assert rule.verdict({**base, "dz_3s": 1.5, "df_3s": 2.0}) == NOT  # 1.5 > 0.125 (not 0.25 / 0.5 = 0.5 either)
    assert rule.verdict({**base, "dz_3s": 0.4, "df_3s": 2.0}) == NOT  # 0.4 > 0.125, < 0.25 / 0.5
    assert rule.verdict({**base, "dz_3s": 0.1}) == NOT  # no force error at t: not converged at t
    final_in = {"dz0": 0.5, "dz_final": 0.125, "df_final": 2.0}
    assert rule.verdict({**final_in, "dz_3s": 0.5, "df_3s": 5.0}) == PART
    assert rule.verdict(final_in) == PART  # the run ended before 3 s: judged on its final values alone
    assert rule.verdict({**final_in, "dz_3s": 0.1}) == PART
    assert rule.verdict({"dz0": 0.5, "dz_final": 0.1251, "df_final": 2.0}) == NOT
    assert rule.verdict({"dz0": 0.5, "dz_final": 0.125, "df_final": 2.001}) == NOT
    assert rule.verdict(None) == NOT


@pytest.mark.parametrize("start_end, expected", [((8.75, 7.5), REP), ((8.75, 5.25), NOT), ((8.75, 8.75), NOT),
                                                 (None, NOT)])
def test_toward_needs_strictly_closer(start_end, expected):
    assert rules.Toward("m̂2", 7.0).verdict(start_end) == expected


def test_collisions_and_completion():
    assert rules.NeverCollides().verdict(0.0) == REP and rules.NeverCollides().verdict(1.0) == NOT
    assert rules.NeverCollides().verdict(None) == NOT
    assert rules.CollidesAt(0.01).verdict(0.02) == REP and rules.CollidesAt(0.01).verdict(0.05) == PART
    assert rules.CollidesAt(0.01).verdict(None) == NOT
    assert rules.DoesNotComplete().verdict(False) == REP and rules.DoesNotComplete().verdict(None) == NOT
    assert rules.AllLower().verdict(None) == rules.NA
    assert [rules.AllLower().verdict(b) for b in ([True, True], [True, False], [False])] == [REP, PART, NOT]
    assert rules.Ordering().verdict([3.0, 2.0, 2.0]) == NOT and rules.Ordering().verdict([3.0, 2.0, 1.0]) == REP
