"""The reproduction check: identical / within tolerance / differs, figures by their data, agents by seeds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from agents.cli import reproduce as reproduce_cli
from agents.experiments import agent_check
from agents.experiments.agent_check import MainJobAgents, judge_families, prediction_interval
from agents.experiments.committed_check import (
    DIFFERS,
    IDENTICAL,
    WITHIN,
    compare_figure,
    compare_file,
    compare_folders,
    compare_tables,
    update_committed,
)
from agents.experiments.reproduction import runner as reproduction_runner
from agents.experiments.reproduction.runner import Reproduction
from agents.experiments.tolerances import MEASURED_SPREAD, SWITCHING, TOLERANCES, Tolerance
from agents.figure_data import FIGURE_COLUMNS, data_path, figure_rows, save_figure


def _table(**cols) -> pd.DataFrame:
    return pd.DataFrame({k: [str(v) for v in vals] for k, vals in cols.items()})


def test_a_cell_within_its_tolerance_reproduces_and_one_beyond_differs():
    committed = _table(run=[0, 1], chattering=[0.5, 2.0], collision_steps=[0.0, 1.0])
    assert compare_tables(committed, committed, ("run",)) == (IDENTICAL, [])
    tol = TOLERANCES["chattering"]
    edge = 2.0 + tol.abs + tol.rel * 2.0  # exactly on the tolerance: reproduces
    status, details = compare_tables(_table(run=[0, 1], chattering=[0.5, edge], collision_steps=[0.0, 1.0]),
                                     committed, ("run",))
    assert status == WITHIN and "all within tolerance" in details[0] and tol.describe() in details[0]
    assert "max relative" in details[0] and "max |Δ|" in details[0]
    beyond = 2.0 + 1.01 * (tol.abs + tol.rel * 2.0)
    status, details = compare_tables(_table(run=[0, 1], chattering=[0.5, beyond], collision_steps=[0.0, 1.0]),
                                     committed, ("run",))
    assert status == DIFFERS and "1 beyond tolerance" in details[0]
    # a column without a declared tolerance must be identical: a collision more is a different result
    status, details = compare_tables(_table(run=[0, 1], chattering=[0.5, 2.0], collision_steps=[0.0, 2.0]),
                                     committed, ("run",))
    assert status == DIFFERS and "no tolerance declared" in details[0]
    # the relative part scales with the committed value, not the fresh one
    assert Tolerance(0.1, 0.0, "").allows(1.0, 1.105) and not Tolerance(0.1, 0.0, "").allows(1.105, 1.0)


def test_rows_and_text_cells_must_match():
    committed = _table(run=[0, 1], termination=["time_limit", "collision"])
    status, details = compare_tables(_table(run=[0, 2], termination=["time_limit", "collision"]), committed, ("run",))
    assert status == DIFFERS and any("only in the fresh run" in d for d in details)
    status, details = compare_tables(_table(run=[0, 1], termination=["time_limit", "unstable"]), committed, ("run",))
    assert status == DIFFERS and "'unstable' vs 'collision'" in details[0]
    status, _ = compare_tables(_table(run=[0, 1], chattering=[1.0, math.nan]), _table(run=[0, 1], chattering=[1, 1]))
    assert status == DIFFERS  # a value that vanished is no round-off


def test_every_tolerance_holds_the_measured_spread_ten_times_over():
    assert set(MEASURED_SPREAD) <= set(TOLERANCES)
    assert all(share < 0.1 for _, share in MEASURED_SPREAD.values())
    assert TOLERANCES["chattering"] is SWITCHING and TOLERANCES["joint_err_rms"].rel <= 1e-6
    with pytest.raises(ValueError, match="Tolerance.rel must be a finite number >= 0"):
        Tolerance(-1.0, 0.0, "")


@pytest.mark.parametrize("fresh, committed, status", [
    ("err 0.123 N", "err 0.123 N", IDENTICAL),
    ("err 0.124 N", "err 0.123 N", WITHIN),       # one unit of the last printed digit
    ("err 1.24e-3 N", "err 1.23e-3 N", WITHIN),
    ("err 0.125 N", "err 0.123 N", DIFFERS),      # two units
    ("err 0.123 kN", "err 0.123 N", DIFFERS),     # text changed
    ("err 0.12 N", "err 0.123 N", DIFFERS),       # 0.003 > one unit of either
])
def test_markdown_numbers_may_move_by_one_unit_of_their_last_digit(tmp_path, fresh, committed, status):
    (tmp_path / "a.md").write_text(f"# report\n{fresh}\n")
    (tmp_path / "b.md").write_text(f"# report\n{committed}\n")
    assert compare_file(tmp_path / "a.md", tmp_path / "b.md")[0] == status


def _figure(plt, y_end: float):
    fig, ax = plt.subplots(1, 2)
    ax[0].semilogy([0.0, 5.0, 10.0], [1.0, 10.0, y_end], label="err")
    ax[0].set_xlim(0, 10)
    ax[0].set_ylim(1, 100)
    ax[1].bar([0, 1], [2.0, 4.0])
    ax[1].set_xticks([0, 1], ["pd", "su"])
    ax[1].set_ylim(0, 8)
    return fig


def test_figure_data_is_what_the_axes_draw_in_panel_fractions(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = _figure(plt, 100.0)
    rows = figure_rows(fig)
    assert list(rows[0]) == list(FIGURE_COLUMNS)
    line = [r for r in rows if r["kind"] == "line" and r["axes"] == "0"]
    assert [r["point"] for r in line] == ["0", "1", "2", "min", "max"] and line[0]["label"] == "err"
    # log axis 1..100: y = 10 is half way up; x = 5 of 0..10 half way across
    assert (float(line[1]["u"]), float(line[1]["v"])) == pytest.approx((0.5, 0.5), abs=1e-6)
    assert float(line[2]["v"]) == pytest.approx(1.0) and line[4]["u"] == "" and line[0]["n"] == "3"
    bars = [r for r in rows if r["kind"] == "bar"]
    assert [(r["label"], float(r["v"])) for r in bars] == [("pd", pytest.approx(0.25)), ("su", pytest.approx(0.5))]
    path = save_figure(fig, tmp_path / "fig.png", dpi=50)
    plt.close(fig)
    assert path.is_file() and data_path(path).read_text().startswith(",".join(FIGURE_COLUMNS))


def test_figures_are_judged_by_their_data_not_their_bytes(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def save(folder: str, y_end: float, dpi: int) -> Path:
        (tmp_path / folder).mkdir()
        fig = _figure(plt, y_end)
        path = save_figure(fig, tmp_path / folder / "fig.png", dpi=dpi)
        plt.close(fig)
        return path

    committed = save("committed", 100.0, 50)
    same_data = save("bytes", 100.0, 60)  # another resolution: other bytes, the same data
    tiny = save("tiny", 100.0 * 10 ** (2 * 1e-3), 50)  # moved by 1e-3 of the log panel: under a pixel
    moved = save("moved", 50.0, 50)
    assert compare_figure(committed, committed)[0] == IDENTICAL
    status, details = compare_figure(same_data, committed)
    assert status == WITHIN and "judged by its data" in details[0]
    assert compare_figure(tiny, committed)[0] == WITHIN
    status, details = compare_figure(moved, committed)
    assert status == DIFFERS and any("`v`" in d and "beyond tolerance" in d for d in details)
    data_path(committed).unlink()
    assert compare_figure(same_data, committed)[0] == DIFFERS  # nothing committed to judge it by


def test_folder_verdicts_and_the_figure_data_travel_with_the_figure(tmp_path):
    fresh, committed = tmp_path / "fresh", tmp_path / "committed"
    fresh.mkdir()
    (fresh / "metrics.csv").write_text("run,chattering\n0,1.0\n")
    (fresh / "fig.png").write_bytes(b"png")
    (fresh / "fig.csv").write_text(",".join(FIGURE_COLUMNS) + "\n")
    copied = update_committed(fresh, committed, ("metrics.csv", "*.png"))
    assert sorted(p.name for p in copied) == ["fig.csv", "fig.png", "metrics.csv"]
    check = compare_folders(fresh, committed, ("metrics.csv", "*.png"))
    assert check.reproduced and check.passed and [f.name for f in check.files] == ["fig.png", "metrics.csv"]
    (fresh / "metrics.csv").write_text("run,chattering\n0,1.000001\n")
    check = compare_folders(fresh, committed, ("metrics.csv", "*.png"))
    assert not check.reproduced and check.passed and "reproduced within tolerance" in check.verdict()
    (fresh / "metrics.csv").write_text("run,chattering\n0,1.1\n")
    check = compare_folders(fresh, committed, ("metrics.csv", "*.png"))
    assert not check.passed and "not reproduced" in check.verdict()
    (fresh / "fig.png").unlink()
    assert compare_folders(fresh, committed, ("*.png",)).files[0].status == "missing in the fresh run"


def test_the_prediction_interval_is_students_over_log_scores():
    from scipy.stats import t

    scores = [1.0, 2.0, 4.0]  # logs: 0, ln 2, 2 ln 2: mean ln 2, sd ln 2
    low, high = prediction_interval(scores, n_fresh=1)
    half = t.ppf(0.975, 2) * math.log(2) * math.sqrt(1 / 3 + 1)
    assert (low, high) == pytest.approx((2 * math.exp(-half), 2 * math.exp(half)), rel=1e-12)
    lin = prediction_interval(scores, n_fresh=3, scale="linear")
    half = t.ppf(0.975, 2) * np.std(scores, ddof=1) * math.sqrt(2 / 3)
    assert lin == pytest.approx((7 / 3 - half, 7 / 3 + half), rel=1e-12)
    assert all(math.isnan(v) for v in prediction_interval([1.0], 1))
    with pytest.raises(ValueError, match="scale must be one of"):
        prediction_interval(scores, 1, scale="logit")


def test_agent_families_are_judged_over_training_seeds():
    committed = {"sac on A": [1.0, 1.2, 0.9], "ppo on A": [30.0], "td3 on A": [1.0, 1.1]}
    fresh = {"sac on A": [1.1], "ppo on A": [75.0], "sac on B": [2.0]}
    verdicts = {v.family: v for v in judge_families(fresh, committed,
                                                    fresh_verdicts={"sac on A": "beats"},
                                                    committed_verdicts={"sac on A": "beats"})}
    assert verdicts["sac on A"].status == agent_check.REPRODUCED
    assert verdicts["ppo on A"].status == agent_check.NOT_JUDGED  # one committed seed: no interval
    assert verdicts["td3 on A"].status == verdicts["sac on B"].status == agent_check.DIFFERS  # one side only
    far = judge_families({"sac on A": [3.0]}, committed)[1]
    assert far.family == "sac on A" and far.status == agent_check.DIFFERS and far.high < 3.0
    flipped = judge_families({"sac on A": [1.0]}, committed, fresh_verdicts={"sac on A": "beats"},
                             committed_verdicts={"sac on A": "worse"})[1]
    assert flipped.status == agent_check.DIFFERS and "DIFFERENT" in flipped.line()


def test_main_job_agents_are_scored_on_the_tasks_headline_error():
    rows = []
    for policy, kind, err in (("pd", "baseline", 0.5), ("sac/Wall_0", "agent", 0.2), ("sac/Wall_1", "agent", 0.3)):
        for ep in range(2):
            rows.append({"policy": policy, "policy_kind": kind, "task": "Wall", "scenario": "s",
                         "force_err_rms_post": str(err + 0.01 * ep), "task_err_rms_post": "9.0"})
    scores, verdicts = MainJobAgents().scores(pd.DataFrame(rows))
    fam = "sac on Wall [s] (force_err_rms_post)"
    assert scores == {fam: [pytest.approx(0.205), pytest.approx(0.305)]}
    assert verdicts == {fam: "beats the best baseline"}


def test_reproduce_check_exits_non_zero_when_the_run_does_not_reproduce(tmp_path, monkeypatch):
    committed = tmp_path / "committed"
    committed.mkdir()
    (committed / "metrics.csv").write_text("run,chattering\n0,1.0\n")

    def fake(value):
        def run(out, names, workers):
            (out / "metrics.csv").write_text(f"run,chattering\n0,{value}\n")
            return Reproduction([], [], 0.0)
        return run

    args = ["--committed", str(committed), "--check", "--workers", "1"]
    monkeypatch.setattr(reproduction_runner, "reproduce", fake("1.0000001"))
    assert reproduce_cli.main([*args, "--out", str(tmp_path / "ok")]) == 0
    monkeypatch.setattr(reproduction_runner, "reproduce", fake("1.5"))
    assert reproduce_cli.main([*args, "--out", str(tmp_path / "bad")]) == 1
    assert "beyond tolerance" in (tmp_path / "bad" / "reproduction.md").read_text()
    assert reproduce_cli.main([*args[:2], "--out", str(tmp_path / "nocheck")]) == 0  # reports, gates nothing
    assert reproduce_cli.main([*args, "--only", "FreeMotion", "--out", str(tmp_path / "x")]) == 2


def test_a_table_with_its_own_scores_is_judged_per_family_over_its_seeds():
    from agents.experiments.agent_check import SeedScoredAgents

    def table(scores: dict[tuple[str, int], list[float]]) -> pd.DataFrame:
        rows = [{"policy_kind": "agent", "family": fam, "task": "T", "run": str(seed), "score": str(v)}
                for (fam, seed), vals in scores.items() for v in vals]
        return pd.DataFrame(rows + [{"policy_kind": "baseline", "family": "pd", "task": "T", "run": "0",
                                     "score": "9.0"}])

    rule = SeedScoredAgents(file="episodes.csv", family_columns=("family", "task"), seed_column="run",
                            score_column="score", verdict=lambda m: "beats" if m < 1.0 else "worse")
    committed = table({("sac", 0): [0.5, 0.7], ("sac", 1): [0.8], ("sac", 2): [0.6, 0.6]})
    scores, verdicts = rule.scores(committed)
    assert scores == {"sac / T": [pytest.approx(0.6), pytest.approx(0.8), pytest.approx(0.6)]}
    assert verdicts == {"sac / T": "beats"}
    near = rule.judge(table({("sac", 7): [0.65]}), committed)
    assert [v.status for v in near] == [agent_check.REPRODUCED]
    far = rule.judge(table({("sac", 7): [3.0]}), committed)
    assert [v.status for v in far] == [agent_check.DIFFERS] and "DIFFERENT" in far[0].line()
