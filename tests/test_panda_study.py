"""The study schema accepts the Panda tasks (n-joint priors, scenarios that apply in 7 joints), and residual
SAC trains on PandaWallPolish through the project's training entry point (a few hundred steps)."""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.experiments.study.config import parse_study

REPO = Path(__file__).resolve().parents[1]
PANDA_TASK = {"priors": ["parra_vega_force"], "headline": "task_err_rms_post", "failure_value": 0.3,
              "train_scenario": "randomised", "in_distribution": ["randomised"], "control": "control",
              "held_out": ["fault_push", "fault_payload_jump", "fault_delay_2ms"]}


def _study(**task_changes):
    study = yaml.safe_load((REPO / "configs" / "studies" / "tiny.yaml").read_text())
    study["tasks"] = {"PandaWallPolish": {**copy.deepcopy(PANDA_TASK), **task_changes}}
    study["baselines"]["controllers"] = ["parra_vega_force", "pd"]
    return study


def test_a_small_panda_study_is_valid():
    study = parse_study(_study(), "panda study")
    assert list(study.tasks) == ["PandaWallPolish"]
    assert study.tasks["PandaWallPolish"].priors == ["parra_vega_force"]


@pytest.mark.parametrize(("change", "message"), [
    ({"priors": ["su_stepanenko"]}, r"tasks.PandaWallPolish.priors: controller 'su_stepanenko' has no n-joint form"),
    ({"held_out": ["fault_surface_tilt"]},
     r"tasks.PandaWallPolish.held_out: scenario 'fault_surface_tilt': surface.tilt cannot apply to PandaWallPolish"),
    ({"train_scenario": ["stiffness_3e4"]}, r"train_scenario: scenario 'stiffness_3e4': contact.stiffness cannot"),
])
def test_a_panda_study_that_cannot_run_is_an_error_naming_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        parse_study(_study(**change), "panda study")


def test_an_unknown_task_names_the_panda_tasks_too():
    data = _study()
    data["tasks"] = {"PandaWipe": data["tasks"]["PandaWallPolish"]}
    with pytest.raises(ValueError, match=r"unknown task 'PandaWipe'; known: \[.*'PandaWallPolish'"):
        parse_study(data, "panda study")


def test_residual_sac_trains_on_panda_wall_polish_through_the_training_script(tmp_path):
    pytest.importorskip("pinocchio")
    spec = importlib.util.spec_from_file_location("train_script", REPO / "scripts" / "train.py")
    train = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(train)
    run_dir = tmp_path / "run"
    env_id = "constrained_envs/PandaWallPolish-v0"
    rc = train.main(["--algo", "residual_sac", "--env", env_id, "--timesteps", "200", "--run-dir", str(run_dir),
                     "--eval-freq", "100", "--checkpoint-freq", "200", "--no-progress-bar",
                     "--set", "env_kwargs.duration=0.2", "--set", "policy_kwargs.net_arch=[16,16]",
                     "--set", "learning_starts=50", "--set", "batch_size=32"])
    assert rc == 0 and (run_dir / "model.zip").is_file()
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert cfg["env_kwargs"] == {"prior": "parra_vega_force", "residual_scale": 0.2, "duration": 0.2}
    with np.load(run_dir / "eval" / "evaluations.npz") as d:
        steps, results = d["timesteps"].tolist(), d["results"]
    assert steps == [0, 100, 200] and np.all(np.isfinite(results))
    # a fresh residual agent starts at the prior: its first evaluation is the prior's own return
    from constrained_envs.panda.env import PandaEnv

    env = PandaEnv("PandaWallPolish", prior="parra_vega_force", residual_scale=0.2, duration=0.2)
    env.reset(seed=0)
    ret, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(np.zeros(7))
        ret, done = ret + r, term or trunc
    env.close()
    assert results[0].mean() == pytest.approx(ret, rel=1e-6)
