"""Render modes that behave: frames of any size showing the state, ``rgb_array_list``, real-time
``render_fps``, ``human`` without a display, and Gymnasium's ``check_env`` with its default arguments."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import constrained_envs
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.sim.drawing import VIEW_HALF_REACH
from constrained_envs.sim.render import gui_unavailable_reason


def _pixel(env, x, z, width, height):
    """Pixel (row, column) of the plane point (x, z) m, from the view's definition (centred on joint 1,
    ±VIEW_HALF_REACH·reach along the shorter side, z up)."""
    reach = env.task.arm.l1 + env.task.arm.l2
    scale = min(width, height) / (2 * VIEW_HALF_REACH * reach)
    return int(round(height / 2 - scale * z)), int(round(width / 2 + scale * x))


@pytest.mark.parametrize(("width", "height"), [(640, 480), (333, 500)])
def test_a_frame_shows_the_tool_where_the_arm_puts_it(width, height):
    env = ConstrainedArmEnv("FreeMotion", render_mode="rgb_array", render_width=width, render_height=height)
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([0.3, -0.2]))
    img = env.render()
    assert img.shape == (height, width, 3) and img.dtype == np.uint8
    q1, q2 = env.measurement.q1, env.measurement.q2
    l1, l2 = env.task.arm.l1, env.task.arm.l2
    tool = (l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2))
    row, col = _pixel(env, *tool, width, height)
    r, g, b = (int(v) for v in img[row, col])
    assert r > 150 and g < 100 and b < 100, f"tool pixel {(r, g, b)} is not the tool's red"
    elbow_row, elbow_col = _pixel(env, l1 * math.cos(q1), l1 * math.sin(q1), width, height)
    assert img[elbow_row, elbow_col].max() < 80  # the elbow joint is drawn dark
    env.close()


def _green(img):
    return int(((img[:, :, 1] > 120) & (img[:, :, 0] < 80) & (img[:, :, 2] < 120)).sum())


def test_the_desired_force_arrow_appears_where_a_force_is_desired_and_follows_the_state():
    press = ConstrainedArmEnv("WallPolish", prior="parra_vega_force", residual_scale=0.0, render_mode="rgb_array")
    free = ConstrainedArmEnv("FreeMotion", render_mode="rgb_array")
    for env in (press, free):
        env.reset(seed=0)
        env.step(np.zeros(2))
    legend_rows = slice(0, 440)  # the legend at the bottom is green too
    assert _green(press.render()[legend_rows]) > 50
    assert _green(free.render()[legend_rows]) == 0
    before = press.render()
    press.step(np.zeros(2))
    assert np.any(press.render() != before)  # the caption's time at least
    press.close()
    free.close()


def test_render_before_reset_is_a_clear_error():
    env = ConstrainedArmEnv("FreeMotion", render_mode="rgb_array")
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.close()


def test_rgb_array_list_collects_a_frame_per_step():
    env = gym.make("constrained_envs/FreeMotion-v0", render_mode="rgb_array_list", render_width=64,
                   render_height=48)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(2))
    frames = env.render()
    assert len(frames) == 4 and frames[0].shape == (48, 64, 3)
    env.close()


@pytest.mark.parametrize("control_hz", [100, 50])
def test_render_fps_is_the_control_rate_so_record_video_plays_in_real_time(control_hz, tmp_path):
    env = gym.make("constrained_envs/FreeMotion-v0", render_mode="rgb_array", control_hz=control_hz)
    assert env.metadata["render_fps"] == control_hz
    pytest.importorskip("moviepy")
    recorder = gym.wrappers.RecordVideo(env, str(tmp_path))
    assert recorder.frames_per_sec == control_hz
    recorder.close()


def test_human_mode_without_a_display_warns_and_runs_off_screen(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert "DISPLAY is not set" in gui_unavailable_reason()
    monkeypatch.setenv("DISPLAY", ":987")
    assert "cannot connect" in gui_unavailable_reason()
    with pytest.warns(UserWarning, match="needs a display"):
        env = ConstrainedArmEnv("FreeMotion", render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(2))
    assert env.render() is None and env.render_frame(32, 32).shape == (32, 32, 3)
    env.close()


@pytest.mark.parametrize("env_id", constrained_envs.ENV_IDS)
def test_gymnasium_check_env_with_default_arguments_passes_headless(env_id, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)  # check_env also makes the env in every render mode
    env = gym.make(env_id)
    with pytest.warns(UserWarning, match="needs a display"):
        gym_check_env(env.unwrapped)
    env.close()
