"""The Panda IDs: registered, Gymnasium's and SB3's env checkers, same-seed determinism, the env contract
(action 0 with a prior = the prior, joint_limit enforced, the wrist force reads a static press)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pinocchio")

import constrained_envs  # noqa: E402
from constrained_envs.panda.env import PandaEnv  # noqa: E402

IDS = constrained_envs.PANDA_ENV_IDS


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_checker(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, duration=0.2)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_checker(env_id):
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, duration=0.2)
    sb3.check_env(env.unwrapped, warn=True)
    env.close()


def _rollout(env_id: str, seed: int) -> tuple[np.ndarray, list[float]]:
    env = gym.make(env_id, duration=0.3)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    observations, rewards = [obs], []
    for _ in range(30):
        obs, r, term, trunc, _ = env.step(rng.uniform(-0.05, 0.05, 7).astype(np.float32))
        observations.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    env.close()
    return np.array(observations), rewards


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode(env_id):
    a, ra = _rollout(env_id, 3)
    b, rb = _rollout(env_id, 3)
    np.testing.assert_array_equal(a, b)
    assert ra == rb


def test_joint_limit_ends_the_episode():
    """Joint 4 starts 0.03 rad below its upper limit (−0.0698 rad) and is pushed up under gravity
    compensation: PyBullet would let it pass; the env ends the episode ``joint_limit``."""
    offset = [0.1, -0.1, 0.1, 1.83, -0.1, 0.1, -0.1]
    env = PandaEnv("PandaFreeMotion", duration=2.0, start_offset=offset)
    _, info = env.reset(seed=0)
    robot, limit = env.task.robot, env.task.torque_limit
    reasons = []
    for _ in range(100):
        tau = robot.gravity(info["q"]) + np.array([0, 0, 0, 5.0, 0, 0, 0]) - 2.0 * info["dq"]
        _, _, term, trunc, info = env.step((tau / limit).astype(np.float32))
        if term or trunc:
            reasons.append(info["termination"])
            break
    env.close()
    assert reasons == ["joint_limit"]
    assert info["q"][3] > env.task.upper[3]


def test_wrist_sensor_reads_a_static_press():
    """τ = g(q) + J_φᵀ f with the tool on the wall at rest gives back f_n = f (hard contact)."""
    env = PandaEnv("PandaWallPolish", duration=0.5)
    env.reset(seed=0)
    robot, plane = env.task.robot, env.task.surface
    q0 = env.task.initial_state()[0]
    press = 8.0
    tau = robot.gravity(q0) + plane.J_phi(robot, q0) * press
    f = []
    for _ in range(30):
        _, _, term, _, info = env.step((tau / env.task.torque_limit).astype(np.float32))
        f.append(info["normal_force_step_mean"])
        assert not term
    env.close()
    assert f[-1] == pytest.approx(press, abs=0.05)


def test_rgb_array_frame():
    env = PandaEnv("PandaWallPolish", duration=0.2, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (*env.render_size[::-1], 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20  # arm, wall, tool, background


@pytest.mark.parametrize("control_hz", [100, 50])
def test_render_fps_is_one_frame_per_env_step(control_hz):
    env = PandaEnv("PandaWallPolish", duration=0.2, control_hz=control_hz, render_mode="rgb_array")
    assert env.metadata["render_fps"] == control_hz and PandaEnv.metadata["render_fps"] == 100
    env.close()


def test_action_zero_applies_the_prior_bit_for_bit():
    """With a prior and action 0, every applied torque is clip(prior(measurement, reference)) exactly:
    the PD prior is stateless, so it is recomputed from the trace's previous row."""
    from baselines import make_controller
    from constrained_envs.panda.context import JointMeasurement

    env = PandaEnv("PandaFreeMotion", prior="pd", duration=0.1, record_trace=True)
    env.reset(seed=0)
    done = False
    while not done:
        *_, term, trunc, info = env.step(np.zeros(7, np.float32))
        done = term or trunc
    trace, pd = info["trace"], make_controller("pd", task="PandaFreeMotion")
    pd.reset(env.controller_context())
    limit = env.task.torque_limit
    for k in range(len(trace["t"]) - 1):
        m = JointMeasurement(float(trace["t"][k]), trace["q"][k], trace["dq"][k], trace["force"][k],
                             float(trace["f_n"][k]))
        expected = np.clip(pd.torque(m, env._loop.reference(k)), -limit, limit)
        np.testing.assert_array_equal(trace["tau"][k + 1], expected)
    env.close()


def test_render_frame_is_the_scene_under_a_caption_and_needs_a_reset():
    env = PandaEnv("PandaWallPolish", duration=0.2, prior="parra_vega_force")
    with pytest.raises(RuntimeError, match="call reset"):
        env.render_frame(160, 120)
    env.reset(seed=0)
    env.step(np.zeros(7))
    framed = env.render_frame(320, 240, title="a title")
    plain = env.sim.render(320, 240, target=env._loop.reference(env._loop.k).x)
    env.close()
    assert framed.shape == (240, 320, 3) and framed.dtype == np.uint8
    changed = np.argwhere((framed != plain).any(axis=2))
    assert len(changed) > 100                                   # four lines of text
    assert changed[:, 0].max() < 240 * 0.3 and changed[:, 1].max() < 320 * 0.6   # all in the top-left caption


def test_a_panda_episode_records_to_a_video(tmp_path):
    from constrained_envs.sim.video import Player, record_episodes

    env = PandaEnv("PandaFreeMotion", duration=0.2, prior="pd", residual_scale=0.0)
    report = record_episodes([Player(env, lambda _obs: np.zeros(7), "pd")], tmp_path / "pd.gif", seed=0, fps=25,
                             width=96, height=72)
    env.close()
    assert report.frames == 6 and report.endings == ("time_limit",) and report.path.stat().st_size > 0
