"""The study's schema, its plan, the equal tuning and the runner (the tiny study through local Ray)."""

from __future__ import annotations

import copy
import sqlite3

import pandas as pd
import pytest
import yaml

from agents.experiments.study import tuning
from agents.experiments.study.config import load_study, parse_study
from agents.experiments.study.objective import report_points, tune_controller_trial
from agents.experiments.study.plan import all_scenarios, controllers_by_task
from agents.experiments.study.runner import run_study
from agents.experiments.study.scoring import episode_score
from agents.experiments.study.stores import StudyFolders
from agents.experiments.study.trials import plan_trials


@pytest.fixture(scope="module")
def tiny() -> dict:
    return load_study("tiny").model_dump(mode="json")


# --- schema ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["fair", "tiny"])
def test_shipped_studies_are_valid(name):
    assert plan_trials(load_study(name))


def test_the_fair_study_meets_the_design_the_issue_asks_for():
    s = load_study("fair")
    assert set(s.tasks) == {"WallPolish", "CircleConstraint", "FineMotion"}
    # the compared families (an ablation changes one thing of a compared family: its overrides)
    compared = {f: p for f, p in s.agents.items() if not p.overrides}
    residual = {f: p for f, p in compared.items() if p.residual}
    pure = {f: p for f, p in compared.items() if not p.residual}
    assert all(len(p.seeds) >= 10 for p in residual.values()) and all(len(p.seeds) >= 5 for p in pure.values())
    assert all(len(p.seeds) >= 5 for p in s.agents.values())
    for f, p in pure.items():  # pure RL gets >= 10x its residual twin's budget (same algorithm)
        twin = next(q for q in residual.values() if q.algo == f"residual_{p.algo}")
        assert p.timesteps >= 10 * twin.timesteps, f
    assert s.evaluation.episodes * len(s.evaluation.seeds) >= 20 and s.curves.episodes >= 10
    assert s.tuning.trials >= 24
    assert all(p.tuning != "none" for p in s.agents.values())  # every family tuned (own or shared)
    assert {p.reward for f, p in pure.items()} == {"dense", "clipped"}  # the reward ablation
    assert "tuned" in s.baselines.gain_sets and "paper" in s.baselines.gain_sets
    for plan in s.tasks.values():
        assert plan.control not in plan.held_out and plan.held_out


def _with(data: dict, path: str, value) -> dict:
    out = copy.deepcopy(data)
    node = out
    *head, last = path.split(".")
    for k in head:
        node = node[k]
    node[last] = value
    return out


@pytest.mark.parametrize("path, value, names", [
    ("agents.sac.algo", "dqn", "agents.sac.algo"),
    ("agents.sac.timesteps", 0, "agents.sac.timesteps"),
    ("agents.sac.timesteps", True, "agents.sac.timesteps"),
    ("agents.sac.reward", "shaped", "agents.sac.reward"),
    ("agents.sac.curve_interval", 10_000, "curve_interval"),
    ("agents.sac.seeds", [0, 0], "seeds"),
    ("agents.sac.tuning", "nobody", "agents.sac.tuning"),
    ("agents.sac.tuning", "residual_sac", "agents.sac.tuning"),  # another algorithm's values
    ("tasks.FineMotion.priors", ["nonexistent_controller"], "tasks.FineMotion.priors"),
    ("tasks.FineMotion.headline", "speed", "tasks.FineMotion.headline"),
    ("tasks.FineMotion.failure_value", float("nan"), "tasks.FineMotion.failure_value"),
    ("tasks.FineMotion.held_out", ["no_such_scenario"], "tasks.FineMotion.held_out"),
    ("tasks.FineMotion.held_out", ["randomised"], "tasks.FineMotion"),
    ("tasks.FineMotion.control", "randomised", "tasks.FineMotion"),
    ("baselines.controllers", ["pd", "nope"], "baselines"),
    ("baselines.gain_sets", ["default"], "tuned"),
    ("curves.seed", 0, "curves.seed"),
    ("tuning.seed", 0, "tuning.seed"),
    ("tuning.seed", 900, "tuning.seed and curves.seed"),
    ("tuning.budget_share", 0.0, "tuning.budget_share"),
    ("evaluation.episodes", 0, "evaluation.episodes"),
    ("colour", "blue", "colour"),
])
def test_bad_study_is_a_value_error_naming_the_field(tiny, path, value, names):
    with pytest.raises(ValueError, match=names.replace(".", r"\.")):
        parse_study(_with(tiny, path, value), source="t.yaml")


def test_study_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ValueError, match="bad.yaml"):
        load_study(bad)
    with pytest.raises(ValueError, match="unknown study 'nope'"):
        load_study("nope")


def test_trials_cover_every_family_prior_and_seed():
    s = load_study("fair")
    trials = plan_trials(s)
    labels = [t.label for t in trials]
    assert len(labels) == len(set(labels))
    n = sum(len(p.seeds) * (sum(len(t.priors) for t in s.tasks.values()) if p.residual else len(s.tasks))
            for p in s.agents.values())
    assert len(trials) == n
    assert {t.row for t in trials if t.task == "CircleConstraint" and t.family == "residual_sac"} == {
        "residual_sac[su_stepanenko]", "residual_sac[parra_vega_force]"}


# --- scoring and tuning ------------------------------------------------------------------------
def test_a_failure_never_beats_a_survivor():
    assert episode_score(0.3, "time_limit", 0.5) == 0.3
    assert episode_score(7.0, "time_limit", 0.5) == 0.5  # capped at the failure value
    assert episode_score(0.001, "collision", 0.5) == 0.5 and episode_score(None, "time_limit", 0.5) == 0.5
    assert episode_score(float("nan"), "time_limit", 0.5) == 0.5 and episode_score(0.1, "joint_limit", 0.5) == 0.5


def test_report_points_are_whole_rollouts_ending_at_the_budget():
    assert report_points(7500, 2) == [3750, 7500]
    assert report_points(76800, 2, 2048) == [38912, 76800]
    assert report_points(100, 4, 50) == [50, 100]


def _tiny_controller_method():
    study = load_study("tiny")
    return study, tuning.Method("controller", "pd", "FineMotion")


def test_every_method_starts_from_its_default_and_its_space_holds_it():
    study = load_study("fair")
    for method in tuning.plan_methods(study, controllers_by_task(study)):
        params = tuning.default_params(study, method)
        values = tuning.values_of(study, method, params)
        if method.kind == "controller":
            from baselines import load_gains

            assert values == load_gains(method.name, method.task)  # factors 1: the default gains exactly


def test_tuning_records_do_not_depend_on_the_order_trials_finish(tmp_path):
    """Batches are told in trial order: finishing them in another order gives the same records."""
    study, method = _tiny_controller_method()
    records = []
    for name, order in (("forward", 1), ("backward", -1)):
        rows = tmp_path / name
        rows.mkdir()
        while True:
            asked = tuning.next_batch(study, method, rows)
            if not asked:
                break
            outcomes = [tune_controller_trial(a, study) for a in asked[::order]]
            tuning.record_batch(study, method, rows, outcomes)
        frame = pd.DataFrame(tuning.trial_rows(study, [method], rows)).drop(columns="cpu_s")
        records.append(frame)
    pd.testing.assert_frame_equal(records[0], records[1])
    assert list(records[0]["number"]) == [0, 1] and records[0].loc[0, "params"] == '{"K_D": 1.0, "K_P": 1.0}'


def test_an_interrupted_batch_is_asked_again_with_the_same_trials(tmp_path):
    study, method = _tiny_controller_method()
    first = tuning.next_batch(study, method, tmp_path)
    again = tuning.next_batch(study, method, tmp_path)  # nothing told in between: a restart
    assert [(a.number, a.params) for a in again] == [(a.number, a.params) for a in first]
    tuning.record_batch(study, method, tmp_path, [tune_controller_trial(a, study) for a in again])
    assert tuning.is_tuned(study, method, tmp_path) and tuning.next_batch(study, method, tmp_path) == []
    number, value, values = tuning.best(study, method, tmp_path)
    assert number in (0, 1) and value >= 0 and set(values) == {"K_P", "K_D", "gravity_compensation"}


# --- the runner --------------------------------------------------------------------------------
def test_tiny_study_tunes_trains_evaluates_and_resumes(tmp_path):
    study = load_study("tiny")
    folders = StudyFolders(rows=tmp_path / "rows", work=tmp_path / "work")
    run = run_study(study, folders, num_cpus=2, progress=False)
    assert not run.failed and not run.eval_errors
    episodes = pd.read_csv(folders.rows / "episodes.csv")
    policies = set(episodes["policy"])
    assert {"pd", "pd@tuned", "parra_vega_fine", "parra_vega_fine@tuned",
            "sac/FineMotion_0", "residual_sac/FineMotion_parra_vega_fine_0"} == policies
    per_policy = len(all_scenarios(study, "FineMotion")) * study.evaluation.episodes
    assert (episodes.groupby("policy").size() == per_policy).all()
    assert len(list((folders.rows / "tuned").glob("*.yaml"))) == 3  # residual_sac, pd, parra_vega_fine
    tuned = yaml.safe_load((folders.rows / "tuned" / "controller_pd_FineMotion.yaml").read_text())
    assert set(tuned) == {"K_P", "K_D", "gravity_compensation"}
    assert len(pd.read_csv(folders.rows / "tuning.csv")) == 3 * study.tuning.trials
    curves = pd.read_csv(folders.rows / "curves.csv")
    assert set(curves.loc[curves["step"] == 300, "policy"]) == {"sac/FineMotion_0",
                                                                "residual_sac/FineMotion_parra_vega_fine_0"}
    with sqlite3.connect(folders.rows / "tuning.sqlite") as con:
        assert con.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 3 * study.tuning.trials
    again = run_study(study, folders, num_cpus=2, progress=False)  # nothing left to do
    assert not again.trials and again.rows_written == 0 and again.tune_cpu_s == 0
    pd.testing.assert_frame_equal(pd.read_csv(folders.rows / "episodes.csv"), episodes)


# --- a fresh study's agents against the committed one ------------------------------------------
def _episodes(shift: float = 1.0):
    rows = []
    for seed, err in ((0, 0.010), (1, 0.012), (2, 0.011)):
        for e in range(3):
            rows.append({"policy": f"residual_sac/FineMotion_parra_vega_fine_{seed}", "policy_kind": "agent",
                         "task": "FineMotion", "scenario": "control", "task_err_rms_post": str(err * shift + 1e-4 * e),
                         "termination": "time_limit"})
    rows += [{"policy": "pd", "policy_kind": "baseline", "task": "FineMotion", "scenario": "control",
              "task_err_rms_post": "", "termination": "collision"} for _ in range(3)]
    return pd.DataFrame(rows)


def test_a_fresh_studys_agents_are_judged_over_training_seeds():
    from agents.experiments.study.agents_check import StudyAgents, run_of

    assert run_of("residual_sac/CircleConstraint_su_stepanenko_3") == ("residual_sac[su_stepanenko]", 3)
    assert run_of("sac_clipped/WallPolish_0") == ("sac_clipped", 0)
    assert run_of("x/FineMotion_parra_vega_fine_12")[1] == 12
    check = StudyAgents(load_study("tiny"))
    (verdict,) = check.judge(_episodes(1.02), _episodes())  # another machine: 2 % off, inside the interval
    assert verdict.status == "reproduced"
    assert verdict.fresh_verdict == "beats the best baseline" == verdict.committed_verdict
    (verdict,) = check.judge(_episodes(3.0), _episodes())  # 3x worse: outside it
    assert verdict.status == "differs"
