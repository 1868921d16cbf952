"""Scenario definitions: files and suites, include/override, bad input (naming the field), the nominal
scenario being the plain env, the seeded draw and what info records. The effects are in test_scenarios_effects.py."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scenario_helpers import WallSlide, run

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.scenarios import load_scenario, scenario_names, suite_members, suite_names

SUITES = {
    "nominal": ("nominal",),
    "paper": ("paper",),
    "model_error": ("model_error_10", "model_error_25", "model_error_50",
                    "model_error_minus_10", "model_error_minus_25", "model_error_minus_50"),
    "friction": ("friction_0.1", "friction_0.3", "friction_0.6"),
    "stiffness": ("stiffness_3e4", "stiffness_1e5"),
    "sensor": ("sensor_noise", "sensor_bias", "sensor_lowpass", "sensor_delay", "sensor_quantisation",
               "encoder_noise", "sensor_all"),
    "disturbance": ("disturbance_step", "disturbance_impulse", "disturbance_sinusoid"),
    "payload_jump": ("payload_jump",),
    "stress": ("stress",),
    "study": ("varied_start", "randomised", "control", "fault_delay_2ms", "fault_force_bias", "fault_payload_jump",
              "fault_payload_heavy", "fault_friction_0.6", "fault_push", "fault_push_strong", "fault_impulse",
              "fault_surface_tilt"),
}


# ------------------------------------------------------------------- files and API
def test_suites_and_members():
    assert set(suite_names()) == set(SUITES)
    for suite, members in SUITES.items():
        assert suite_members(suite) == members
    assert set(scenario_names()) == {m for ms in SUITES.values() for m in ms}
    for name in scenario_names():
        assert load_scenario(name).name == name
    stress = load_scenario("stress").params
    assert stress["model_error.m2"] == 0.25 and stress["contact.friction"] == 0.3
    assert stress["sensor.force_noise"] == 0.5 and stress["disturbance.sinusoid.torque1"] == 3.0
    assert load_scenario("nominal").is_nominal and load_scenario(None).is_nominal


def test_include_and_override_and_dict():
    s = load_scenario({"name": "mine", "include": ["stress"], "contact": {"friction": 0.6},
                       "sensor": {"force_noise": [0.1, 0.2]}})
    assert s.name == "mine" and s.params["contact.friction"] == 0.6
    assert s.params["sensor.force_noise"] == (0.1, 0.2) and s.params["model_error.m1"] == 0.25
    assert s.ranges() == {"sensor.force_noise": (0.1, 0.2)}


@pytest.mark.parametrize("scenario, field", [
    ("no_such_scenario", "unknown scenario"),
    ("friction", "is a scenario suite"),
    ({"sensr": {"force_noise": 1}}, "sensr is not a known field; allowed: ['model_error'"),
    ({"sensor": {"noise": 1}}, "sensor.noise is not a known field; allowed: ['force_noise'"),
    ({"sensor": {"force_noise": -0.1}}, "sensor.force_noise must be a finite number in [0, 1000] N"),
    ({"sensor": {"encoder_noise": [-1, 1]}}, "sensor.encoder_noise"),
    ({"contact": {"stiffness": -1.0}}, "contact.stiffness must be a finite number in (0, "),
    ({"contact": {"friction": 11.0}}, "contact.friction must be a finite number in [0, 10]"),
    ({"contact": {"friction": -0.1}}, "contact.friction must be a finite number in [0, 10]"),
    ({"sensor": {"force_delay": 1.5}}, "sensor.force_delay must be an integer"),
    ({"sensor": {"force_noise": [0.3, 0.1]}}, "sensor.force_noise must be a finite number in [0, 1000] N or a "
     "[low, high] range of them (low <= high)"),
    ({"model_error": {"m3": 0.1}}, "model_error.m3"),
    ({"model_error": {"m1": -1.0}}, "model_error.m1 must be a finite number in (-1, 10]"),
    ({"payload": {"jump_mass": 2.0}}, "payload: jump_mass and jump_time"),
    ({"payload": {"position": [0.1, 0.2]}}, "payload.position must be a finite number in [0, 10] m (a fixed value"),
    ({"include": ["nope"]}, "includes unknown scenario 'nope'"),
    ({"actuator": {"torque_scale": 0.0}}, "actuator.torque_scale must be a finite number in (0, 10]"),
])
def test_bad_scenarios_name_the_field(scenario, field):
    with pytest.raises(ValueError, match=re.escape(field)):
        load_scenario(scenario)


def test_bad_scenarios_for_a_task():
    with pytest.raises(ValueError, match=r"sensor\.force_delay \(2001 physics steps\) is longer than the episode"):
        ConstrainedArmEnv("FineMotion", scenario={"sensor": {"force_delay": 2001}})
    with pytest.raises(ValueError, match=r"surface\.tilt applies to plane surfaces only"):
        ConstrainedArmEnv("CircleConstraint", scenario={"surface": {"tilt": 0.1}})
    with pytest.raises(ValueError, match=r"payload\.position"):
        ConstrainedArmEnv("WallPolish", scenario={"payload": {"mass": 1.0, "position": 0.9}})
    with pytest.raises(ValueError, match=r"sensor\.force_cutoff"):
        ConstrainedArmEnv("WallPolish", scenario={"sensor": {"force_cutoff": 600.0}})


# ---------------------------------------------------------- nominal, draws, info keys
def test_nominal_and_paper_are_bit_for_bit_the_plain_env():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.3, 0.3, (15, 2))

    def obs_of(scenario):
        env = ConstrainedArmEnv("WallPolish")
        slide = WallSlide(env.task.arm)
        env.close()
        env = ConstrainedArmEnv("WallPolish", scenario=scenario, prior=slide)
        out = [np.append(env.reset(seed=1)[0], [0.0, 0.0])]
        for a in actions:
            obs, r, term, trunc, info = env.step(a)
            out.append(np.append(obs, [r, info["normal_force"]]))
        env.close()
        return np.array(out)

    base = obs_of(None)
    np.testing.assert_array_equal(base, obs_of("nominal"))
    np.testing.assert_array_equal(base, obs_of("paper"))


def test_info_records_name_and_values():
    env, _, infos = run("WallPolish", {"name": "r", "contact": {"friction": [0.1, 0.5]}}, duration=0.05)
    first, last = infos[0]["scenario"], infos[-1]["scenario"]
    assert first == last and first["name"] == "r"
    assert 0.1 <= first["values"]["contact.friction"] <= 0.5
    assert first["values"]["model_error.m2"] == 0.25  # the task's own error, inherited
    metrics = infos[-1]["episode_metrics"]
    assert metrics["scenario"] == "r" and metrics["scenario_values"] == first["values"]
    _, _, infos = run("WallPolish", None, duration=0.02)
    assert infos[0]["scenario"] == {"name": "nominal", "values": {f"model_error.{k}": 0.25
                                                                   for k in ("I1", "I2", "m1", "m2")}}


def test_same_seed_same_draw():
    scn = {"contact": {"friction": [0.0, 1.0]}, "sensor": {"force_noise": [0.1, 1.0], "force_delay": [0, 5]},
           "model_error": {"m1": [-0.5, 0.5]}}
    draws = []
    for seed in (4, 4, 5):
        _, obs, infos = run("WallPolish", scn, seed=seed, duration=0.05)
        draws.append((infos[0]["scenario"]["values"], infos[-1]["trace"]["sensed_force"]))
    assert draws[0][0] == draws[1][0] and draws[0][0] != draws[2][0]
    np.testing.assert_array_equal(draws[0][1], draws[1][1])
    assert isinstance(draws[0][0]["sensor.force_delay"], int)
