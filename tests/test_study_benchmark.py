"""The study benchmark's work units (``agents.experiments.study.benchmark``): balanced batches, the machine
reference. The Ray rows themselves are measured by ``constrained-bench``, not timed here."""

from __future__ import annotations

import math

import pytest

from agents.experiments.study import benchmark


def test_bench_batches_are_equal_so_two_workers_can_share_them_evenly():
    batches = benchmark.bench_batches(3)
    assert len(batches) == benchmark.BATCHES and benchmark.BATCHES % 2 == 0
    assert {len(b) for b in batches} == {3}
    assert {(j.spec.label, j.task, j.scenario) for b in batches for j in b} == \
        {(benchmark.BENCH_POLICY, benchmark.BENCH_TASK, benchmark.BENCH_SCENARIO)}
    assert [{j.seed for j in b} for b in batches] == [{s} for s in range(benchmark.BATCHES)]
    assert len({j.key for b in batches for j in b}) == 3 * benchmark.BATCHES  # no episode twice


def test_cpu_loop_does_the_work_it_names():
    assert benchmark.cpu_loop(1000) == sum(i * i for i in range(1000))


def test_machine_scaling_is_a_positive_ratio():
    # Its value depends on the machine and its load (measured by constrained-bench), not asserted here.
    ratio = benchmark.machine_scaling(iterations=200_000)
    assert math.isfinite(ratio) and ratio > 0


@pytest.mark.slow
def test_study_rows_quick_pairs_each_scaling_within_a_round(monkeypatch):
    """The Ray rows run on a real local Ray (slow: two Ray starts); each scaling is a round's own ratio."""
    rounds = []
    real = benchmark.study_round
    monkeypatch.setattr(benchmark, "study_round", lambda *a: rounds.append(real(*a)) or rounds[-1])
    rows = benchmark.study_rows(quick=True)
    assert len(rounds) == 1
    value = {(r["name"], r["metric"]): r["value"] for r in rows}
    assert value[("ray_evaluation", "scaling_2_over_1")] == pytest.approx(
        value[("ray_evaluation", "episodes_per_s_2workers")] / value[("ray_evaluation", "episodes_per_s_1worker")])
    assert value[("process_pool_evaluation", "scaling_2_over_1")] == rounds[0]["pool_scaling"]
    assert all(math.isfinite(v) and v > 0 for v in value.values())
