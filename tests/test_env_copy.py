"""Pickling re-creates an env from its constructor arguments (in any process); ``copy.deepcopy`` gives an env in
the same state that steps identically (bit for bit on one machine) and independently of the original."""

import copy
import pickle
import subprocess
import sys

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import constrained_envs  # noqa: F401
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.scenarios import load_scenario

CASES = [
    ("WallPolish", {"prior": "parra_vega_force"}),
    ("CircleConstraint", {"prior": "su_stepanenko", "scenario": "stress"}),
    ("FineMotion", {"prior": "parra_vega_fine", "scenario": ["friction", "sensor"]}),
    ("WallPolish", {"prior": "parra_vega_force", "scenario": "stiffness_3e4"}),
    ("PayloadTracking", {"prior": "slotine_li", "scenario": "payload_jump"}),
    ("FreeMotion", {"scenario": "disturbance"}),
]


def _steps(env, actions):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info["q"], info["dq"], info["torque"], info["normal_force"]))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize(("task", "kwargs"), CASES, ids=[f"{c[0]}-{c[1].get('scenario')}" for c in CASES])
def test_a_deep_copy_steps_identically_and_independently(task, kwargs):
    env = gym.make(f"constrained_envs/{task}-v0", **kwargs)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    _steps(env, rng.uniform(-0.3, 0.3, (50, 2)))
    clone = copy.deepcopy(env)
    sim, sim_clone = env.unwrapped.sim, clone.unwrapped.sim
    assert sim_clone.client_id != sim.client_id
    assert sim_clone.readings() == sim.readings() and sim_clone.contact_normal_force() == sim.contact_normal_force()
    actions = rng.uniform(-0.3, 0.3, (120, 2))
    from_clone = _steps(clone, actions)  # the clone first: the original must not have moved meanwhile
    from_env = _steps(env, actions)
    assert len(from_clone) == len(from_env) > 1
    for a, b in zip(from_clone, from_env):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        for x, y in zip(a[4:], b[4:]):
            np.testing.assert_array_equal(x, y)
    env.close()
    clone.close()


def test_a_deep_copy_at_an_episode_end_needs_a_reset_and_a_closed_env_is_not_copied():
    env = ConstrainedArmEnv("FreeMotion", duration=0.05)
    env.reset(seed=0)
    _steps(env, np.zeros((10, 2)))
    clone = copy.deepcopy(env)
    with pytest.raises(RuntimeError, match="reset"):
        clone.step(np.zeros(2))
    clone.close()
    env.close()
    with pytest.raises(ValueError, match="closed"):
        copy.deepcopy(env)


def _rollout_bytes(env, seed=0, steps=20):
    env.reset(seed=seed)
    obs = [env.step(np.full(2, 0.1))[0] for _ in range(steps)]
    return np.stack(obs).tobytes().hex()


_CHILD = """
import pickle, sys
import numpy as np
env = pickle.loads(open(sys.argv[1], "rb").read())
env.reset(seed=0)
print(np.stack([env.step(np.full(2, 0.1))[0] for _ in range(20)]).tobytes().hex())
"""


@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps], ids=["pickle", "cloudpickle"])
def test_an_env_unpickles_into_a_working_env_in_another_process(dumps, tmp_path):
    kwargs = {"prior": "parra_vega_force", "scenario": load_scenario("friction_0.6"), "duration": 1.0}
    env = gym.make("constrained_envs/WallPolish-v0", **kwargs)
    env.reset(seed=5)
    env.step(np.zeros(2))  # mid-episode: the pickle holds the constructor arguments, not the state
    path = tmp_path / "env.pkl"
    path.write_bytes(dumps(env))
    child = subprocess.run([sys.executable, "-c", _CHILD, str(path)], capture_output=True, text=True, check=True)
    fresh = gym.make("constrained_envs/WallPolish-v0", **kwargs)
    assert child.stdout.strip() == _rollout_bytes(fresh)
    env.close()
    fresh.close()


def test_an_unpickled_env_keeps_its_arguments():
    env = ConstrainedArmEnv("FineMotion", prior="parra_vega_fine", residual_scale=0.1, control_hz=50,
                            render_mode="rgb_array", render_width=100, render_height=80, duration=1.0)
    copy_ = pickle.loads(pickle.dumps(env))
    assert (copy_.control_hz, copy_.residual_scale, copy_.render_size, copy_.max_steps) == (50, 0.1, (100, 80), 50)
    assert copy_.prior is not None and copy_.sim.client_id != env.sim.client_id
    env.close()
    copy_.close()
