"""Fuzzed gym.make configurations (issue 9): every rejection is a ValueError naming the field,
every accepted configuration runs with finite observations and rewards.

The cases (``tests/config_fuzz.py``) perturb task fields, nested ``arm`` /
``model_error`` / ``contact`` / ``reward`` keys, the env's own arguments and
every scenario section (``start`` included) with valid and invalid values.
"""

from __future__ import annotations

from collections import Counter

import pytest
from config_fuzz import TASKS, generate, run_case

N_CASES = 1200


@pytest.fixture(scope="module")
def outcomes():
    cases = generate(N_CASES, seed=0)
    return cases, [run_case(case, steps=20) for case in cases]


def test_enough_cases_of_every_kind(outcomes):
    cases, results = outcomes
    counts = Counter(kind for kind, _ in results)
    assert len(cases) >= 1000
    assert {c.task for c in cases} == set(TASKS)
    assert counts["accepted"] >= 100  # accepted configurations that ran 20 steps
    assert counts["clean"] >= 300
    assert sum(1 for c in cases if any(p.startswith("scenario.start.") for p in c.paths)) >= 50


def test_every_rejection_is_a_value_error_naming_the_field(outcomes):
    cases, results = outcomes
    bad = [(c.task, c.kwargs, message) for c, (kind, message) in zip(cases, results)
           if kind not in ("clean", "accepted", "accepted-bad", "accepted NaN")]
    assert not bad, f"{len(bad)} rejections without a ValueError naming the field, e.g. {bad[:3]}"


def test_invalid_values_are_never_accepted(outcomes):
    cases, results = outcomes
    bad = [(c.task, c.kwargs) for c, (kind, _) in zip(cases, results) if kind == "accepted-bad"]
    assert not bad, f"{len(bad)} invalid configurations accepted, e.g. {bad[:3]}"


def test_accepted_configurations_stay_finite(outcomes):
    cases, results = outcomes
    bad = [(c.task, c.kwargs) for c, (kind, _) in zip(cases, results) if kind == "accepted NaN"]
    assert not bad, f"{len(bad)} accepted configurations gave non-finite observations or rewards: {bad[:3]}"
