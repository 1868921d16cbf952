"""Scenarios in the evaluation harness and in training: --scenario, scenario_values, resume, domain randomisation."""

from __future__ import annotations

import csv
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.results import CSV_COLUMNS, LEGACY_COLUMNS, ResultsWriter, read_episodes  # noqa: E402
from agents.specs import expand_scenarios, parse_policy, plan_jobs  # noqa: E402
from constrained_envs.env import ConstrainedArmEnv  # noqa: E402
from constrained_envs.scenarios import suite_members  # noqa: E402

FRICTION = list(suite_members("friction"))
#: FineMotion is the fastest task (2 s) with a surface (the friction suite acts on it).
ARGS = ["--policies", "pd", "--tasks", "FineMotion", "--seeds", "0", "--no-progress", "--no-plots"]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"_scn_script_{name}", ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def evaluate():
    from agents.cli import evaluate

    return evaluate


# --- constrained-evaluate --scenario ----------------------------------------------------------------------
def test_a_suite_expands_to_its_members_and_rows_record_the_drawn_values(evaluate, tmp_path):
    out = tmp_path / "eval"
    assert evaluate.main([*ARGS, "--scenario", "nominal", "friction", "--out", str(out)]) == 0
    df = read_episodes(out / "episodes.csv")
    assert tuple(df.columns) == CSV_COLUMNS
    assert CSV_COLUMNS.index("scenario_values") == CSV_COLUMNS.index("scenario") + 1
    assert sorted(df["scenario"]) == sorted(["nominal", *FRICTION])
    for _, row in df.iterrows():
        text = row["scenario_values"]
        values = json.loads(text)
        assert text == json.dumps(values, sort_keys=True, separators=(",", ":"))  # compact, sorted keys
        assert all(k.startswith("model_error.") for k in values if "friction" not in k)
        if row["scenario"] == "nominal":
            assert "contact.friction" not in values
        else:
            assert values["contact.friction"] == pytest.approx(float(row["scenario"].split("_")[1]))
    summary = (out / "summary.md").read_text()
    assert "## Degradation by scenario" in summary and "### FineMotion: collision steps" in summary
    assert all(f"| {s} |" in summary for s in FRICTION)


def test_resume_with_scenarios_adds_no_duplicates(evaluate, tmp_path):
    out = tmp_path / "eval"
    argv = [*ARGS, "--seeds", "0", "1", "--out", str(out), "--scenario", "friction_0.3", "sensor_noise"]
    assert evaluate.main(argv) == 0
    first = read_episodes(out / "episodes.csv")
    assert len(first) == 4
    assert evaluate.main(argv) == 0  # nothing new
    assert evaluate.main([*argv, "friction"]) == 0  # only friction_0.1 and 0.6 are new
    df = read_episodes(out / "episodes.csv")
    key = ["policy", "task", "seed", "episode", "scenario"]
    assert len(df) == 2 * 4 and not df.duplicated(key).any()
    # the rows of the first run are untouched (same draw per seed)
    again = df.merge(first, on=key, suffixes=("", "_first"))
    assert (again["scenario_values"] == again["scenario_values_first"]).all()


def test_an_unknown_scenario_exits_2_listing_the_known_names(evaluate, tmp_path, capsys):
    out = tmp_path / "eval"
    assert evaluate.main([*ARGS, "--scenario", "friction", "windy", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "windy" in err and "friction_0.3" in err and "sensor_noise" in err and "suites" in err
    assert not out.exists()
    with pytest.raises(ValueError, match="unknown scenario"):
        expand_scenarios(["nominal", "windy"])


def test_a_surface_only_scenario_is_not_run_on_a_task_without_surface(tmp_path):
    jobs, not_run = plan_jobs([parse_policy("pd")], ["FreeMotion", "FineMotion"], [0], 1,
                              ["nominal", "friction_0.1"], out_dir=tmp_path)
    assert sorted((j.task, j.scenario) for j in jobs) == [("FineMotion", "friction_0.1"), ("FineMotion", "nominal"),
                                                          ("FreeMotion", "nominal")]
    assert [(n["task"], n["scenario"]) for n in not_run] == [("FreeMotion", "friction_0.1")]


def test_a_legacy_csv_without_scenario_values_is_upgraded_and_resumes(tmp_path):
    path = tmp_path / "episodes.csv"
    row = {c: 0.0 for c in LEGACY_COLUMNS}
    row.update(policy="pd", policy_kind="baseline", task="FreeMotion", env_id="x", seed=0, episode=0,
               scenario="nominal", termination="time_limit")
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(LEGACY_COLUMNS)
        w.writerow([row[c] for c in LEGACY_COLUMNS])
    with ResultsWriter(path) as writer:
        assert writer.done == {("pd", "FreeMotion", 0, 0, "nominal")}
        new = {**row, "episode": 1, "scenario_values": "{}"}
        assert writer.write(new) and not writer.write(new)
    df = read_episodes(path)
    assert tuple(df.columns) == CSV_COLUMNS and list(df["episode"]) == [0, 1]
    assert df["scenario_values"].isna().iloc[0] and df["scenario_values"].iloc[1] == "{}"


# --- the env: a list of scenarios -------------------------------------------------------------------
def _names(env, seeds):
    return [env.reset(seed=s)[1]["scenario"]["name"] for s in seeds]


def test_env_list_of_scenarios_draws_members_per_reset_deterministically():
    sticky = {"name": "sticky", "contact": {"friction": 0.9}}
    env = ConstrainedArmEnv("FineMotion", scenario=["friction", "nominal", sticky])
    try:
        assert [s.name for s in env.scenarios] == [*FRICTION, "nominal", "sticky"]
        seeds = list(range(24))
        names = _names(env, seeds)
        assert len(set(names)) >= 4  # different members across resets
        assert _names(env, seeds) == names  # the same member for the same seed
        other = ConstrainedArmEnv("FineMotion", scenario=("friction", "nominal", sticky))
        assert _names(other, seeds) == names
        other.close()
        # resets without a seed continue one seed sequence: still varied, and reproducible
        env.reset(seed=123)
        seq = [env.reset()[1]["scenario"]["name"] for _ in range(12)]
        env.reset(seed=123)
        assert [env.reset()[1]["scenario"]["name"] for _ in range(12)] == seq and len(set(seq)) > 1
        # a member that sets no contact restores the contact a previous member changed
        by_name = dict(zip(names, seeds))
        _, info = env.reset(seed=by_name["sticky"])
        assert env.sim.contact.friction == 0.9 and info["scenario"]["values"]["contact.friction"] == 0.9
        _, info = env.reset(seed=by_name["nominal"])
        assert env.sim.contact.friction == env.task.config.contact.get("friction", 0.0)
        assert env.scenario.name == "nominal" and "contact.friction" not in info["scenario"]["values"]
    finally:
        env.close()


def test_env_list_member_episode_equals_the_single_scenario_episode():
    listed = ConstrainedArmEnv("FineMotion", scenario="friction", prior="pd", residual_scale=0.0)
    try:
        _, info = listed.reset(seed=5)
        name = info["scenario"]["name"]
        single = ConstrainedArmEnv("FineMotion", scenario=name, prior="pd", residual_scale=0.0)
        single.reset(seed=5)
        while True:
            a = listed.step(np.zeros(2))
            b = single.step(np.zeros(2))
            np.testing.assert_array_equal(a[0], b[0])
            assert a[1:4] == b[1:4]
            if a[2] or a[3]:
                break
        assert a[4]["episode_metrics"] == b[4]["episode_metrics"]
        single.close()
    finally:
        listed.close()
    with pytest.raises(ValueError, match="hard vs compliant"):
        ConstrainedArmEnv("FineMotion", scenario=["nominal", "stiffness"])
    assert [s.name for s in ConstrainedArmEnv("FineMotion", scenario=["friction_0.3"]).scenarios] == ["friction_0.3"]


# --- train.py --scenario -----------------------------------------------------------------------------
def test_train_scenario_flag_is_recorded_and_trains(tmp_path):
    pytest.importorskip("stable_baselines3")
    train = _script("train")
    run_dir = tmp_path / "run"
    rc = train.main(["--algo", "sac", "--env", "constrained_envs/FineMotion-v0", "--timesteps", "300",
                     "--run-dir", str(run_dir), "--scenario", "friction", "--no-progress-bar",
                     "--set", "learning_starts=50", "--set", "batch_size=32", "--set", "policy_kwargs.net_arch=[16,16]",
                     "--eval-freq", "300", "--checkpoint-freq", "300"])
    assert rc == 0 and (run_dir / "model.zip").is_file()
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert cfg["env_kwargs"]["scenario"] == "friction" and cfg["eval_scenario"] is None
    from agents.config_resolution import RunOptions, resolve_config
    from agents.run_dir import load_config

    assert "scenario" not in load_config(run_dir).eval_env_kwargs()  # the training eval env is nominal
    # the same through --set, as a list; both at once is an error; a bad name is rejected before anything runs
    cfg2 = resolve_config("sac", "constrained_envs/FineMotion-v0", RunOptions(
        overrides=["env_kwargs.scenario=[friction_0.1, sensor_noise]"], eval_scenario=["paper"]))
    assert cfg2.env_kwargs["scenario"] == ["friction_0.1", "sensor_noise"] and cfg2.eval_scenario == "paper"
    assert cfg2.eval_env_kwargs()["scenario"] == "paper"
    with pytest.raises(ValueError, match="not both"):
        resolve_config("sac", "constrained_envs/FineMotion-v0", RunOptions(
            overrides=["env_kwargs.scenario=friction"], scenario=["friction"]))
    assert train.main(["--algo", "sac", "--env", "constrained_envs/FineMotion-v0", "--timesteps", "300",
                       "--run-dir", str(tmp_path / "bad"), "--scenario", "windy"]) == 2
    assert not (tmp_path / "bad").exists()
