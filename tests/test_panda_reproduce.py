"""The Panda reproduction: its rule, its tables, and (slow) every claim reproduced by a fresh run."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from agents.experiments.reproduction import panda  # noqa: E402
from agents.experiments.reproduction.rules import NOT, REP  # noqa: E402


def test_touches_rule():
    assert panda.Touches().verdict(0.2) == REP
    assert panda.Touches().verdict(0.0) == REP
    assert panda.Touches().verdict(None) == NOT


def _result(label: str, **metrics) -> panda.PandaResult:
    run = next(r for r in panda.RUNS if r.label == label)
    base = dict.fromkeys(panda.METRIC_KEYS, 0.0) | {"termination": "time_limit", "steps": 10}
    return panda.PandaResult(run, base | metrics, True, {"t": np.array([0.0, 3.0, 6.0]),
                                                          "task_err": np.array([0.05, 1e-3, 1e-4]),
                                                          "force_err": np.array([10.0, 0.1, 0.01])})


def test_payload_claim_compares_both_errors_with_both_comparisons():
    res = {"payload_pd": _result("payload_pd", joint_err_max=0.04, joint_err_rms_post=0.03),
           "payload_pd_ff": _result("payload_pd_ff", joint_err_max=0.04, joint_err_rms_post=0.01),
           "payload_slotine_li": _result("payload_slotine_li", joint_err_max=0.03, joint_err_rms_post=0.02)}
    better, text = panda._payload(res)
    assert better == [True, True, True, False]
    assert "Slotine–Li" in text and f"{math.degrees(0.03):.3g}°" in text


def test_wall_numbers_read_the_judged_time():
    d = panda.wall_numbers(_result("wall_parra_vega_force"))
    assert d == {"dz0": 0.05, f"dz_{panda.WALL_TIME:g}s": 1e-3, f"df_{panda.WALL_TIME:g}s": 0.1, "dz_final": 1e-4,
                 "df_final": 0.01}


def test_metrics_csv_one_row_per_run():
    text = panda.metrics_csv([_result("payload_pd"), _result("fine_computed_torque", first_collision_time=None)])
    lines = text.splitlines()
    assert lines[0].split(",")[:4] == ["label", "task", "controller", "gain_set"]
    assert len(lines) == 3 and lines[2].startswith("fine_computed_torque,PandaFineMotion,computed_torque,default")


@pytest.mark.slow
def test_every_panda_claim_reproduces(tmp_path):
    judged = panda.reproduce_panda(tmp_path)
    assert [v for _, _, v in judged] == [REP] * len(judged), [(c.statement, t, v) for c, t, v in judged]
    assert {p.name for p in tmp_path.iterdir()} == {"REPORT.md", "metrics.csv", "panda_runs.png", "panda_frame.png"}
