"""The paper reproduction (constrained-reproduce: agents/cli/reproduce.py, agents/experiments/reproduction/)."""

from __future__ import annotations

import csv
import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from agents.experiments.reproduction import paper_claims as paper_claims_module
from agents.experiments.reproduction import rules
from agents.experiments.reproduction.claims import SIM_TITLES, Claim, Measured, ResultIndex, judge, judge_all
from agents.experiments.reproduction.figures import figures
from agents.experiments.reproduction.paper_claims import paper_claims
from agents.experiments.reproduction.report import DOCUMENTED_CHOICES, write_csv, write_report
from agents.experiments.reproduction.rules import NA, NOT, PART, REP, RULE_KINDS, gap, overall
from agents.experiments.reproduction.runs import IDENTIFIED_FOLLOW_UPS, SIMS, Run, experiment_runs
from agents.experiments.reproduction.simulation import RunResult, execute, simulate
from constrained_envs.metrics import METRIC_COLUMNS
from constrained_envs.tasks import make_task


def test_short_circle_experiment_writes_row_and_figure(tmp_path: Path) -> None:
    runs = [dataclasses.replace(r, duration=0.3) for r in experiment_runs()["CircleConstraint"]]
    results = [execute(r, tmp_path) for r in runs]
    write_csv(results, tmp_path / "metrics.csv")
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert [r["simulation"] for r in rows] == list(SIMS)
    assert all(c in rows[0] for c in METRIC_COLUMNS)
    assert all(float(r["sim_time"]) > 0.25 for r in rows)
    figs = figures(results, tmp_path)
    assert figs and all(p.exists() and p.stat().st_size > 1000 for p in figs)
    assert (tmp_path / "traces" / "CircleConstraint_su_stepanenko_ideal_rk4.npz").exists()
    verdicts = write_report(results, tmp_path, 1.0, figs)
    assert [v.claim.experiment for v in verdicts] == ["CircleConstraint"] * 2
    assert all(v.overall in (REP, PART, NOT) and set(v.measured) == set(SIMS) for v in verdicts)
    report = (tmp_path / "REPORT.md").read_text()
    assert "| claim | paper | ideal-RK4 measured | ideal-Euler measured | PyBullet measured |" in report
    assert "## Integration gap and contact gap" in report and "CircleConstraint max \\|Δq1\\|" in report
    assert all(title in report for title in SIM_TITLES.values())
    # generated sections: every documented choice, the description of each rule the claims use, and no other
    assert all(f"* {choice}" in report for choice in DOCUMENTED_CHOICES)
    assert rules.Below.DESCRIPTION in report and rules.Factor.DESCRIPTION in report
    assert rules.Converge.DESCRIPTION not in report


def test_reproduction_rejects_unknown_simulation_and_pybullet_delayed_force() -> None:
    run = experiment_runs()["CircleConstraint"][0]
    with pytest.raises(ValueError, match="Run.sim must be one of"):
        simulate(dataclasses.replace(run, sim="ideal", duration=0.01))
    with pytest.raises(ValueError, match="delayed_force needs an ideal simulation"):
        simulate(dataclasses.replace(run, sim="pybullet", delayed_force=True, duration=0.01))


@pytest.mark.parametrize("verdicts, expected", [
    ((REP, REP, REP), "—"),
    ((REP, NOT, NOT), "integration"),
    ((REP, REP, NOT), "contact/sensing"),
    ((REP, NOT, REP), "integration, contact/sensing"),
    ((REP, NA, NA), "—"),
])
def test_report_gap_names_the_step_where_the_verdict_changes(verdicts, expected) -> None:
    assert gap(dict(zip(SIMS, verdicts))) == expected


@pytest.mark.parametrize("rk4, pybullet, expected", [
    (REP, REP, REP), (NOT, NOT, NOT), (REP, NOT, PART), (PART, NOT, PART), (REP, NA, REP), (NA, NA, NA),
])
def test_overall_verdict_from_ideal_rk4_and_pybullet(rk4, pybullet, expected) -> None:
    assert overall({"ideal_rk4": rk4, "ideal_euler": NOT, "pybullet": pybullet}) == expected


@pytest.mark.parametrize("rule, cases", [
    (rules.Factor(2.0), [(3.9, REP), (0.5, PART), (10.1, NOT), (0.0, NOT), (None, NOT), (math.nan, NOT)]),
    (rules.Ordering(), [([3.0, 2.0, 1.0], REP), ([3.0, 3.0, 1.0], NOT), ([3.0, None], NOT)]),
    (rules.Below(0.01, "δ"), [(0.01, REP), (0.05, PART), (0.2, NOT), (None, NOT)]),
    (rules.RatioAtLeast(100), [(100.0, REP), (10.0, PART), (9.9, NOT)]),
    (rules.AllLower(), [([True, True], REP), ([True, False], PART), ([False], NOT), (None, NA)]),
    (rules.Toward("m", 7.0), [((8.0, 7.5), REP), ((8.0, 5.0), NOT), (None, NOT)]),
    (rules.NeverCollides(), [(0.0, REP), (3.0, NOT), (None, NOT)]),
    (rules.CollidesAt(0.1), [(0.19, REP), (0.005, PART), (None, NOT)]),
    (rules.DoesNotComplete(), [(False, REP), (True, NOT)]),
])
def test_verdict_rules(rule, cases) -> None:
    assert [rule.verdict(value) for value, _ in cases] == [expected for _, expected in cases]


def test_converge_counts_only_the_estimates_that_moved() -> None:
    d = {"theta_err_start": [1.0, 1.0, 2.0], "theta_hat_start": [0.0, 0.0, 0.0]}
    assert rules.Converge().verdict({**d, "theta_err_end": [0.4, 0.5, 2.0], "theta_hat_end": [1.0, 1.0, 0.0]}) == REP
    assert rules.Converge().verdict({**d, "theta_err_end": [0.4, 0.9, 2.0], "theta_hat_end": [1.0, 1.0, 0.0]}) == PART
    assert rules.Converge().verdict({**d, "theta_err_end": [1.4, 0.9, 2.0], "theta_hat_end": [1.0, 1.0, 0.0]}) == NOT
    assert rules.Converge().verdict({**d, "theta_err_end": [1.0, 1.0, 2.0], "theta_hat_end": [0.0, 0.0, 0.0]}) == NOT
    assert rules.Converge().verdict(None) == NOT


def test_converges_by_judges_at_its_time_then_the_final_values() -> None:
    rule = rules.ConvergesBy(3.0, 0.05, 20.0)
    assert rule.label == "converge (3 s, 5 %)"
    d = {"dz0": 0.2, "dz_3s": 0.009, "df_3s": 0.9, "dz_final": 0.0, "df_final": 0.0}
    assert rule.verdict(d) == REP
    assert rule.verdict({**d, "df_3s": 1.1}) == PART
    assert rule.verdict({**d, "df_3s": 1.1, "df_final": 1.1}) == NOT


def _result(label: str, sim: str, completed: bool = True, **derived) -> RunResult:
    run = Run("FreeMotion", label, "pd", "FreeMotion", sim)
    row = {"termination": "time_limit" if completed else "force_limit", "diverged": False}
    return RunResult(run, row, derived, {})


def _claim(**kw) -> Claim:
    return Claim(**{"experiment": "FreeMotion", "reads": ("a",), "statement": "s", "paper": "p",
                    "rule": rules.Below(1.0, "1"), "reason": "why", "measure": lambda runs: Measured(
                        runs[0].derived["x"] if runs[0] else None, "text"), **kw})


def test_a_claim_needing_a_completed_run_fails_on_a_run_that_ended_early() -> None:
    index = ResultIndex([_result("a", s, completed=s != "pybullet", x=0.5) for s in SIMS])
    plain = judge(_claim(), index)
    assert plain.verdicts == dict.fromkeys(SIMS, REP) and plain.reason == ""
    strict = judge(_claim(needs_completed_run=True), index)
    assert strict.verdicts == {"ideal_rk4": REP, "ideal_euler": REP, "pybullet": NOT}
    assert strict.overall == PART and strict.gap == "contact/sensing" and strict.reason == "why"
    assert strict.claim.rule_text == "below 1; completed run"


def test_a_claim_reads_its_columns_and_is_left_out_without_its_runs() -> None:
    index = ResultIndex([_result("a", "ideal_rk4+delayed_force", x=0.5)])
    only = _claim(columns=(("ideal_rk4", "ideal_rk4+delayed_force"),),
                  elsewhere={"ideal_euler": "not run", "pybullet": "see above"})
    v = judge(only, index)
    assert v.verdicts == {"ideal_rk4": REP, "ideal_euler": NA, "pybullet": NA}
    assert v.measured["pybullet"] == "see above" and v.overall == REP
    assert judge(_claim(reads=("b",)), index) is None
    assert judge_all([_claim(reads=("b",)), only], index) == [v]


def test_every_claim_reads_runs_that_exist_with_a_known_rule() -> None:
    runs = {(r.experiment, r.label, r.simulation) for rs in experiment_runs().values() for r in rs}
    runs |= {("IdentifiedStart", f"{f.label}_{kind}", s)
             for f in IDENTIFIED_FOLLOW_UPS for kind in ("model", "identified") for s in SIMS}
    claims = paper_claims()
    assert len(claims) == 31 and len({c.statement for c in claims}) == len(claims)
    for c in claims:
        assert isinstance(c.rule, RULE_KINDS), c.statement
        for _, simulation in c.columns:
            assert all((c.experiment, label, simulation) in runs for label in c.reads), c.statement
        assert set(c.elsewhere) == set(SIMS) - {column for column, _ in c.columns}, c.statement


def test_claims_read_their_numbers_from_the_task_and_gain_files(monkeypatch) -> None:
    """No config value is typed into a claim: change the files' values and the claims follow."""
    wall = make_task("WallPolish").config
    changed = wall.model_copy(update={"force_mean": 30.0, "arm": dataclasses.replace(wall.arm, m2=8.0)})
    real_make_task, real_load_gains = paper_claims_module.make_task, paper_claims_module.load_gains

    def load_gains(name, task, gain_set=None):
        gains = real_load_gains(name, task, gain_set)
        return {**gains, "kappa": 3.0} if name == "parra_vega_free" else gains

    monkeypatch.setattr(paper_claims_module, "make_task", lambda name: (
        SimpleNamespace(config=changed) if name == "WallPolish" else real_make_task(name)))
    monkeypatch.setattr(paper_claims_module, "load_gains", load_gains)
    paper_claims.cache_clear()
    try:
        claims = paper_claims()
    finally:
        paper_claims.cache_clear()
    m2 = [c for c in claims if isinstance(c.rule, rules.Toward)]
    assert m2 and all(c.rule.true == 8.0 and "8.0 kg" in c.statement for c in m2)
    assert all(c.rule.force_scale == 30.0 for c in claims if isinstance(c.rule, rules.ConvergesBy))
    rate = [c for c in claims if "exponential convergence" in c.statement]
    assert rate[0].rule == rules.Factor(3.0) and rate[0].paper == "rate κ = 3 /s"


def test_cli_only_help_lists_the_experiments() -> None:
    out = subprocess.run([sys.executable, "-m", "agents.cli.reproduce", "--help"], capture_output=True, text=True,
                         check=True).stdout
    assert all(name in out for name in experiment_runs())


@pytest.mark.slow
def test_full_reproduction_runs(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "-m", "agents.cli.reproduce", "--out", str(tmp_path)],
                   check=True, timeout=300, cwd=tmp_path)
    report = (tmp_path / "REPORT.md").read_text()
    assert "| claim | paper |" in report
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    follow_ups = 2 * len(IDENTIFIED_FOLLOW_UPS) * len(SIMS)  # from the model and from the identified θ̂
    assert len(rows) == sum(len(v) for v in experiment_runs().values()) + follow_ups
    assert sum(r["experiment"] == "IdentifiedStart" for r in rows) == follow_ups
