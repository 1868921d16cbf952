"""The study report on a synthetic rows folder with planted answers (tests/study_rows_helpers.py), and its
parts: references chosen without evaluation data, the fault check, learning curves, ablations, cost."""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest
from study_rows_helpers import PRIOR, TASK, synthetic_study, write_rows

from agents.experiments.study.build import make_report
from agents.experiments.study.findings import ablation_pairs, analyse_task
from agents.experiments.study.learning import TOLERANCE, CurveAnalysis, Curves, match_steps, still_improving
from agents.experiments.study.references import best_tuned_controller
from agents.experiments.study.tables import load_rows, task_rows


@pytest.fixture(scope="module")
def study():
    return synthetic_study()


@pytest.fixture(scope="module")
def report(tmp_path_factory, study):
    folder = write_rows(tmp_path_factory.mktemp("rows"), study)
    make_report(study, folder)
    return folder


def _cells(folder):
    return pd.read_csv(folder / "tables" / "cells.csv")


def _verdict(cells, row, scenario, kind="best"):
    hit = cells[(cells["row"] == row) & (cells["scenario"] == scenario) & (cells["reference_kind"] == kind)]
    assert len(hit) == 1, (row, scenario, kind)
    return hit.iloc[0]


def test_the_report_finds_the_planted_answers(report):
    cells = _cells(report)
    best = f"{PRIOR}@tuned"
    r = _verdict(cells, f"residual_sac[{PRIOR}]", "fault_push")
    assert r["reference"] == best and r["ratio"] == pytest.approx(0.1, rel=0.03) and r["verdict"] == "better"
    assert r["p_better"] == pytest.approx(1.0)
    strong = _verdict(cells, f"residual_sac[{PRIOR}]", "fault_push_strong")
    assert strong["ratio_high"] < 1 and strong["verdict"] == "unresolved"  # 35x chattering
    assert _verdict(cells, "sac", "fault_push")["verdict"] == "worse"
    assert _verdict(cells, "sac", "control")["ratio"] == pytest.approx(3.0, rel=0.03)
    own = _verdict(cells, f"residual_sac[{PRIOR}]", "control", kind="prior")
    assert own["reference"] == PRIOR and own["ratio"] == pytest.approx(0.05, rel=0.03)


def test_the_summary_says_what_the_numbers_say(report):
    text = (report / "summary.md").read_text()
    assert "**20 simultaneous claims**" in text  # (2 refs + 1 + 1) x (4 scenarios + the aggregate)
    assert "Holm–Bonferroni" in text
    assert "not shown within the margin: chattering" in text
    assert "**met with confidence**" in text and "Its held-out verdict is nevertheless unresolved" in text
    assert "`sac` never matches it" in text
    sac = next(line for line in text.splitlines() if line.startswith("- `sac` under `fault_push`:"))
    assert "**budget**" in sac and "insensitive" in sac  # still improving at the end; tuning moved it x0.97
    clipped = next(line for line in text.splitlines() if line.startswith("- `sac_clipped` under `fault_push`:"))
    assert "**reward**" in clipped
    fault = next(line for line in text.splitlines() if line.startswith(f"| `{PRIOR}` | `fault_push` |"))
    assert "does not measurably change" in fault
    strong = next(line for line in text.splitlines() if line.startswith(f"| `{PRIOR}` | `fault_push_strong` |"))
    assert strong.endswith("| yes |")


def test_the_figures_write_the_data_they_plot(report):
    for name in ("learning_curves", "ablation_curves", "ratios"):
        assert (report / "figures" / f"{name}.png").is_file() and (report / "figures" / f"{name}.csv").is_file()
    ratios = pd.read_csv(report / "figures" / "ratios.csv")
    cells = _cells(report)
    row = ratios[(ratios["row"] == "sac") & (ratios["scenario"] == "fault_push")].iloc[0]
    assert row["ratio"] == pytest.approx(_verdict(cells, "sac", "fault_push")["ratio"])
    curves = pd.read_csv(report / "figures" / "learning_curves.csv")
    residual = curves[(curves["row"] == f"residual_sac[{PRIOR}]") & (curves["kind"] == "curve")]
    assert list(residual["step"]) == [0, 250, 500, 750, 1000] and (residual["low"] <= residual["iqm"]).all()


def test_the_report_is_reproducible(tmp_path, study, report):
    again = write_rows(tmp_path / "again", study)
    make_report(study, again)
    for name in ("summary.md", "cost.md", "tables/cells.csv", "figures/learning_curves.csv"):
        assert (again / name).read_text() == (report / name).read_text(), name


def test_cost_md_adds_up_the_stages(report):
    text = (report / "cost.md").read_text()
    assert "| training | 10.1 |" in text  # 11 trials x (60 - 5) CPU s
    assert "| learning curves | 0.9 |" in text  # 11 trials x 5 CPU s of curves
    assert "| tuning | 3.1 |" in text  # 2 trials x (60 + 30 + 1.5 + 1.5) s
    assert "| evaluation | 2.0 |" in text
    assert "| overhead | 43.9 |" in text  # 1800 s x 2 CPUs - (660 + 120 + 186) s


def test_the_best_tuned_controller_is_chosen_by_tuning_not_by_evaluation(tmp_path, study):
    """pd@tuned scores far better than parra_vega_fine@tuned in evaluation, but its tuning objective is higher:
    the reference stays parra_vega_fine@tuned."""
    folder = write_rows(tmp_path, study)
    episodes = pd.read_csv(folder / "episodes.csv")
    pd_rows = episodes["policy"] == "pd@tuned"
    episodes.loc[pd_rows, ["task_err_rms_post", "termination"]] = [1e-6, "time_limit"]
    episodes.to_csv(folder / "episodes.csv", index=False)
    rows = load_rows(study, folder)
    assert best_tuned_controller(rows, TASK).row == f"{PRIOR}@tuned"
    tuning = pd.read_csv(folder / "tuning.csv")
    tuning.loc[tuning["name"] == "pd", "value"] = 0.001
    tuning.to_csv(folder / "tuning.csv", index=False)
    assert best_tuned_controller(load_rows(study, folder), TASK).row == "pd@tuned"


def test_missing_files_and_unevaluated_seeds_are_named(tmp_path, study):
    folder = write_rows(tmp_path, study)
    episodes = pd.read_csv(folder / "episodes.csv")
    episodes = episodes[~((episodes["policy"] == "sac/FineMotion_2") & (episodes["episode"] == 3))]
    episodes.to_csv(folder / "episodes.csv", index=False)
    data = task_rows(load_rows(study, folder), TASK)
    assert data.runs["sac"] == [0, 1]
    assert any("sac run 2" in x for x in data.incomplete)
    assert any("sac: training seeds [2]" in x for x in data.incomplete)
    (folder / "tuning.csv").unlink()
    with pytest.raises(ValueError, match="tuning.csv is missing"):
        load_rows(study, folder)


def test_ablation_pairs_follow_the_tuning_source(study):
    assert ablation_pairs(study) == [("sac_clipped", "sac", "reward clipped (source: dense)")]
    data = copy.deepcopy(study.model_dump(mode="json"))
    data["agents"]["sac_utd"] = {**data["agents"]["sac"], "tuning": "sac", "overrides": ["gradient_steps=8"]}
    from agents.experiments.study.config import parse_study

    pairs = ablation_pairs(parse_study(data))
    assert ("sac_utd", "sac", "overrides gradient_steps=8 (source: none)") in pairs


# --- learning curves -------------------------------------------------------------------------------
@pytest.mark.parametrize("curve, expected", [
    ([1.00, 0.80, 0.70], 0),            # within the tolerance of a 1.0 level from the start
    ([1.20, 1.04, 0.70], 1000),         # 1.04 is within 5 %
    ([1.20, 1.06, 0.70], 2000),         # 1.06 is not
    ([1.20, 0.80, 1.10, 0.90], 3000),   # dipped, rose again: counts from the last run within it
    ([1.20, 0.80, 1.20], np.inf),       # ends above: not within the budget
])
def test_steps_to_match_is_where_the_curve_stays_within_the_tolerance(curve, expected):
    assert TOLERANCE == 0.05
    steps = 1000.0 * np.arange(len(curve))
    assert match_steps(np.array(curve), np.array(1.0), steps) == expected


def _curve_analysis(per_step: list[float], seeds: int = 6) -> CurveAnalysis:
    values = np.array(per_step)[None, :, None] * (1 + 0.01 * np.arange(seeds))[:, None, None] * np.ones((1, 1, 4))
    steps = 100.0 * np.arange(len(per_step))
    curves = Curves("T", {"a": steps}, {"a": values}, {"ref": np.full((1, 1, 4), per_step[-1])}, [])
    return CurveAnalysis(curves, 4, reps=500, seed=0)


@pytest.mark.parametrize("per_step, state", [
    ([1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3], "still improving"),
    ([1.0, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3], "flat"),   # constant to round-off: never "rising"
    ([0.3, 0.3, 0.3, 0.3, 0.4, 0.5, 0.6, 0.7], "rising"),
])
def test_the_end_slope_says_whether_the_curve_is_still_improving(per_step, state):
    assert still_improving(_curve_analysis(per_step).end_slope("a")) == state


def test_steps_to_match_has_a_ci_over_seeds():
    a = _curve_analysis([2.0, 1.5, 1.0, 0.9, 0.9])
    e = a.steps_to_match("a", "ref")
    assert e.low <= e.value <= e.high and np.isfinite(e.value)


def test_findings_of_a_task_hold_every_row_and_reference(report, study):
    f = analyse_task(load_rows(study, report), TASK)
    assert f.best.row == f"{PRIOR}@tuned"
    assert [a.row for a in f.agents] == [f"residual_sac[{PRIOR}]", "sac", "sac_clipped"]
    assert {(x.controller, x.scenario): x.measurable for x in f.faults} == {
        (PRIOR, "fault_push"): False, (PRIOR, "fault_push_strong"): True,
        (f"{PRIOR}@tuned", "fault_push"): False, (f"{PRIOR}@tuned", "fault_push_strong"): True}
