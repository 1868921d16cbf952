"""The Gymnasium environment: API conformance, determinism, terminations, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import constrained_envs
from constrained_envs.env import OBS_DIM, ConstrainedArmEnv
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model import gravity_torque

IDS = constrained_envs.ENV_IDS


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    sb3_env_checker.check_env(env.unwrapped, warn=False)
    env.close()


def _rollout(env_id, seed, steps=40, **kwargs):
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, 2))
        out.append(np.append(obs, [r, info["normal_force"]]))
        if term or trunc:
            break
    env.close()
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_rollouts_are_identical(env_id):
    a, b = _rollout(env_id, 3), _rollout(env_id, 3)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_the_env_alone_owns_the_episode_length():
    """No registered TimeLimit: gym.make adds none, and a longer duration is not cut short."""
    for env_id in IDS:
        assert gym.spec(env_id).max_episode_steps is None
        env = gym.make(env_id)
        wrapper = env
        while wrapper is not env.unwrapped:
            assert not isinstance(wrapper, gym.wrappers.TimeLimit)
            wrapper = wrapper.env
        env.close()
    env = gym.make(IDS[3], duration=0.2, control_hz=200, prior="pd", residual_scale=0.0)
    assert env.unwrapped.max_steps == 40
    env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        *_, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        assert not term
    assert steps == 40 and info["episode_metrics"]["termination"] == "time_limit"
    env.close()


def test_registration_builds_no_task():
    import subprocess
    import sys

    code = ("import constrained_envs, gymnasium as gym; from constrained_envs.tasks import config; "
            "assert config._packaged_values.cache_info().currsize == 0, 'a task was built at import'; "
            "assert all(i in gym.registry for i in constrained_envs.ENV_IDS)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_env_truncates_itself_at_a_shorter_duration():
    env = gym.make(IDS[3], duration=0.05)  # FreeMotion; registered limit is longer
    env.reset(seed=0)
    steps = 0
    while True:
        *_, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        if term or trunc:
            break
    assert trunc and steps == 5 and info["episode_metrics"]["termination"] == "time_limit"
    env.close()


def test_observation_layout_and_info_fields():
    env = ConstrainedArmEnv("WallPolish")
    obs, info = env.reset(seed=0)
    assert obs.shape == (OBS_DIM,) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[:4], [np.cos(info["q"][0]), np.sin(info["q"][0]),
                                          np.cos(info["q"][1]), np.sin(info["q"][1])], atol=1e-6)
    # starts 0.2 m below the reference on the wall: task error (0, -0.2) / 0.1 m
    np.testing.assert_allclose(obs[6:8], [0.0, -2.0], atol=1e-3)
    for key in ("time", "q", "dq", "tool_position", "tool_velocity", "force", "normal_force", "q_d", "dq_d",
                "ddq_d", "x_d", "dx_d", "f_d", "phi", "clearance", "torque"):
        assert key in info
    obs, r, term, trunc, info = env.step(np.zeros(2))
    assert set(info["reward_terms"]) >= {"position", "force", "effort", "termination"}
    assert r == pytest.approx(sum(info["reward_terms"].values()))
    assert info["time"] == pytest.approx(0.01)
    env.close()


class GravityPress:
    """Exact-model feed-forward ``τ = G + J_φᵀ f_d``: holds the arm against the wall."""

    def __init__(self, arm):
        self.arm = arm

    def reset(self, context: ControllerContext) -> None:
        self.constraint = context.constraint
        self.calls = 0

    def torque(self, m: Measurement, r: Reference) -> np.ndarray:
        self.calls += 1
        return gravity_torque(self.arm, m.q) + self.constraint.J_phi(self.arm, m.q) * 20.0

    def signals(self) -> dict[str, float]:
        return {"calls": float(self.calls)}


def test_prior_runs_every_physics_step_and_presses():
    env = ConstrainedArmEnv("WallPolish", path_speed=0.0, start_offset_z=0.0)
    prior = GravityPress(env.task.arm)
    env.close()
    env = ConstrainedArmEnv("WallPolish", path_speed=0.0, start_offset_z=0.0, prior=prior, residual_scale=0.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (OBS_DIM + 2,)
    for _ in range(30):
        obs, r, term, trunc, info = env.step(np.zeros(2))
    assert prior.calls == 30 * env.substeps + 1  # once per physics step, plus the observation at reset
    assert info["normal_force"] == pytest.approx(20.0, rel=0.01)
    assert info["contact_normal_force"] == pytest.approx(20.0, rel=0.01)
    env.close()


def test_zero_residual_reproduces_prior_bit_for_bit():
    def run(scale):
        env = ConstrainedArmEnv("WallPolish", path_speed=0.0, start_offset_z=0.0)
        prior = GravityPress(env.task.arm)
        env.close()
        env = ConstrainedArmEnv("WallPolish", path_speed=0.0, start_offset_z=0.0, prior=prior, residual_scale=scale)
        env.reset(seed=0)
        qs = [env.step(np.zeros(2))[4]["q"] for _ in range(20)]
        env.close()
        return np.array(qs)

    np.testing.assert_array_equal(run(0.0), run(0.2))


def test_episode_end_metrics_and_truncation():
    env = gym.make(IDS[0], duration=0.1, max_episode_steps=10)
    env.reset(seed=0)
    for i in range(10):  # noqa: B007  (i is the step count after the loop)
        obs, r, term, trunc, info = env.step(np.zeros(2))
        if term:
            break
    m = info["episode_metrics"]
    assert m["termination"] in ("time_limit", "workspace", "force_limit", "unstable")
    assert m["physics_steps"] == (i + 1) * 10 + 1
    assert np.isfinite(m["task_err_max"]) and m["task_err_max"] > 0.19  # starts 0.2 m off
    env.close()


def _push_into_mirror(env, force):
    """Action holding gravity and pushing ``force`` N towards the mirror at the start pose."""
    arm, q0 = env.task.arm, env.task.initial_state()[0]
    tau = gravity_torque(arm, q0) + env.task.surface.J_phi(arm, q0) * force
    return tau / env.task.torque_limit


def test_fine_motion_collision_terminates_or_counts():
    env = ConstrainedArmEnv("FineMotion")
    env.reset(seed=0)
    push = _push_into_mirror(env, 30.0)
    term = trunc = False
    while not term and not trunc:
        obs, r, term, trunc, info = env.step(push)
    assert info["termination"] == "collision"
    assert info["episode_metrics"]["collision_steps"] >= 1
    assert info["episode_metrics"]["min_clearance"] <= 0.0
    env.close()
    env = ConstrainedArmEnv("FineMotion", terminate_on_collision=False, duration=0.3)
    env.reset(seed=0)
    terms = []
    push = _push_into_mirror(env, 30.0)
    for _ in range(30):
        obs, r, term, trunc, info = env.step(push)
        terms.append(info["reward_terms"]["collision"])
        if term or trunc:
            break
    assert info["termination"] != "collision"
    assert min(terms) < 0.0


def test_fine_motion_clearance_on_hand_placed_states():
    from constrained_envs.model import inverse_kinematics
    from constrained_envs.observation import kinematics, step_info
    from constrained_envs.tasks import make_task

    task = make_task("FineMotion")
    ref = task.reference(0.0)
    for gap in (0.002, 0.0005, -0.0005):
        q = inverse_kinematics(task.arm, np.array([task.config.mirror_x - gap, 0.0]))
        m = Measurement.from_arrays(0.0, q, np.zeros(2), np.zeros(2), 0.0)
        kin = kinematics(task.arm.l1, task.arm.l2, m, ref, task.controller_constraint)
        info = step_info(m, kin, ref, task.surface, np.zeros(2), None, None)
        assert info["clearance"] == pytest.approx(gap, abs=1e-12)
    env = ConstrainedArmEnv("FineMotion", growth_offset=0.0005)  # the env reports the same at its start
    assert env.reset(seed=0)[1]["clearance"] == pytest.approx(0.0005, abs=1e-12)
    env.close()


def test_nan_action_and_bad_arguments():
    env = ConstrainedArmEnv("WallPolish")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    info = env.step(np.array([5.0, -5.0]))[4]  # finite out-of-range: clipped
    np.testing.assert_allclose(np.abs(info["torque"]), env.task.torque_limit)
    env.close()
    env.close()  # twice is safe
    bad = [
        ({"sim_hz": 1000, "control_hz": 300}, "multiple"),
        ({"control_hz": 0}, "control_hz"),
        ({"arm": {"m2": -1.0}}, "m2"),
        ({"arm": {"mass": 1.0}}, "mass"),
        ({"wall_x": 3.0}, "outside the workspace"),
        ({"bogus": 1}, "bogus"),
        ({"duration": -1}, "duration"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"residual_scale": 0.1}, "prior"),
        ({"contact": {"stiffness": -5.0}}, "stiffness"),
        ({"model_error": {"m9": 0.1}}, "m9"),
    ]
    for kwargs, match in bad:
        with pytest.raises(ValueError, match=match):
            ConstrainedArmEnv("WallPolish", **kwargs)
    with pytest.raises(ValueError, match="unknown task"):
        ConstrainedArmEnv("Polish")


def test_step_before_reset_is_an_error():
    env = ConstrainedArmEnv("FreeMotion")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.close()


def test_rgb_render_shows_the_scene():
    env = ConstrainedArmEnv("WallPolish", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    assert img.std() > 1.0
    env.close()


def _rss_mb() -> float:
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS")


def test_many_envs_leak_no_clients_and_no_memory():
    import pybullet

    def cycle(n):
        ids = []
        for _ in range(n):
            env = ConstrainedArmEnv("FreeMotion")
            env.reset(seed=0)
            env.step(np.zeros(2))
            ids.append(env.sim.client_id)
            env.close()
        return ids

    cycle(20)  # warm-up: allocator pools, imports
    rss0 = _rss_mb()
    ids = cycle(200)
    growth = _rss_mb() - rss0
    assert not any(pybullet.isConnected(physicsClientId=i) for i in ids)
    assert growth < 30.0, f"RSS grew by {growth:.1f} MB over 200 envs (one live env is ~17 MB)"


def test_prior_that_cannot_serve_the_task_fails_at_construction():
    with pytest.raises(ValueError, match="constraint"):
        ConstrainedArmEnv("FreeMotion", prior="parra_vega_force")
