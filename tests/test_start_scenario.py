"""The scenario section ``start``: start-state offsets drawn at every reset, the constraint kept."""

from __future__ import annotations

import numpy as np
import pytest

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.scenarios import load_scenario
from constrained_envs.scenarios.runtime import start_state
from constrained_envs.tasks import make_task

START = {"start": {"q1": [-0.05, 0.05], "q2": [-0.05, 0.05], "dq1": [-0.3, 0.3], "dq2": [-0.3, 0.3]}}
SURFACE_TASKS = ("WallPolish", "CircleConstraint", "FineMotion")


def _reset_state(task: str, scenario, seed: int) -> tuple[np.ndarray, np.ndarray, dict]:
    env = ConstrainedArmEnv(task, scenario=scenario)
    _, info = env.reset(seed=seed)
    env.close()
    return np.array(info["q"]), np.array(info["dq"]), info["scenario"]["values"]


@pytest.mark.parametrize("task", ["WallPolish", "FreeMotion"])
def test_same_seed_same_start_other_seed_other_start(task):
    q_a, dq_a, values_a = _reset_state(task, START, 3)
    q_b, dq_b, values_b = _reset_state(task, START, 3)
    q_c, dq_c, values_c = _reset_state(task, START, 4)
    np.testing.assert_array_equal(q_a, q_b)
    np.testing.assert_array_equal(dq_a, dq_b)
    assert values_a == values_b and values_a != values_c
    assert not np.array_equal(q_a, q_c) and not np.array_equal(dq_a, dq_c)
    assert {"start.q1", "start.q2", "start.dq1", "start.dq2"} <= set(values_a)


@pytest.mark.parametrize("task", SURFACE_TASKS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_surface_tasks_keep_phi_and_its_rate(task, seed):
    """The tool keeps the nominal start's φ (pressing tasks 1e-5 m inside, FineMotion its clearance)
    and dφ/dt = J_φ dq; the independent joint moves by the drawn offsets."""
    spec = make_task(task)
    surface, arm = spec.surface, spec.arm
    q0, dq0 = spec.initial_state()
    q, dq, values = _reset_state(task, START, seed)
    ind = surface.independent_joint
    assert abs(surface.phi(arm, q) - surface.phi(arm, q0)) <= 1e-12
    assert abs(surface.J_phi(arm, q) @ dq - surface.J_phi(arm, q0) @ dq0) <= 1e-12
    assert q[ind] == pytest.approx(q0[ind] + values[f"start.q{ind + 1}"], abs=1e-12)
    assert dq[ind] == pytest.approx(dq0[ind] + values[f"start.dq{ind + 1}"], abs=1e-12)
    # the offsets acted (drawn from ranges of width 0.1 rad and 0.6 rad/s: far from 0 for these seeds)
    assert abs(q[ind] - q0[ind]) > 1e-4 and abs(dq[ind] - dq0[ind]) > 1e-4
    # the dependent joint's rate is the one J_φ dq = J_φ(q0) dq0 solves for (exactly 0 on the circle,
    # whose radius depends on q2 alone: a closed form, not round-off)
    dep = surface.dependent_joint
    J = surface.J_phi(arm, q)
    expected_dq_dep = (surface.J_phi(arm, q0) @ dq0 - J[ind] * dq[ind]) / J[dep]
    assert dq[dep] == pytest.approx(expected_dq_dep, abs=1e-9)


@pytest.mark.parametrize("task", ["FreeMotion", "PayloadTracking"])
def test_free_tasks_take_both_offsets(task):
    spec = make_task(task)
    q0, dq0 = spec.initial_state()
    q, dq, values = _reset_state(task, START, 5)
    np.testing.assert_allclose(q, q0 + [values["start.q1"], values["start.q2"]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(dq, dq0 + [values["start.dq1"], values["start.dq2"]], rtol=0, atol=1e-15)


@pytest.mark.parametrize("task", SURFACE_TASKS + ("FreeMotion",))
def test_zero_offsets_are_the_nominal_env_bit_for_bit(task):
    def rollout(scenario):
        env = ConstrainedArmEnv(task, scenario=scenario)
        obs, _ = env.reset(seed=7)
        out = [obs]
        for _ in range(15):
            obs, reward, terminated, truncated, _ = env.step(np.array([0.1, -0.1]))
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        env.close()
        return np.concatenate(out)

    np.testing.assert_array_equal(rollout({"start": {"q1": 0.0, "dq1": 0.0, "q2": 0.0, "dq2": 0.0}}),
                                  rollout(None))


def test_an_unreachable_start_range_is_a_clear_error():
    # WallPolish starts at q1 = -1.08 rad pressing on the wall x = 1.2 m: from q1 = -1.16 rad on
    # (cos q1 < 0.4) link 2 (0.8 m) cannot reach it; the range's low end goes there
    with pytest.raises(ValueError, match=r"start\.q1 = .* puts WallPolish's start out of reach"):
        ConstrainedArmEnv("WallPolish", scenario={"start": {"q1": [-0.3, 0.05]}})
    with pytest.raises(ValueError, match=r"start\.q1"):
        ConstrainedArmEnv("FineMotion", scenario={"start": {"q1": -1.2}})
    with pytest.raises(ValueError, match=r"start\.q1"):  # the same check when one member of a list draws it
        ConstrainedArmEnv("WallPolish", scenario=["nominal", {"name": "far", "start": {"q1": -0.3}}])


def test_start_state_direct_and_bounds():
    wall = make_task("WallPolish")
    q0, dq0 = wall.initial_state()
    q, dq = start_state(wall, {})
    np.testing.assert_array_equal(q, q0)
    with pytest.raises(ValueError, match=r"start\.q1 must be a finite number in \[-3\.14159, 3\.14159\] rad"):
        load_scenario({"start": {"q1": 4.0}})
    with pytest.raises(ValueError, match=r"start\.dq2 must be"):
        load_scenario({"start": {"dq2": [1.0, "x"]}})
    with pytest.raises(ValueError, match=r"start\.dq8 is not a known field"):  # joints 1-7 (the Panda's)
        load_scenario({"start": {"dq8": 0.1}})
