"""Hardening of the env (issue 10): no missed collision, no NaN, no hidden blow-up,
the first force sample of parra_vega_force, the trace's memory, action types."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from baselines import make_controller
from constrained_envs.env import OBS_DIM, ConstrainedArmEnv
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.metrics import METRIC_COLUMNS, episode_metrics
from constrained_envs.model import gravity_torque, mass_matrix


def _run(env, action=(0.0, 0.0)):
    """Step ``action`` until the episode ends; returns the last step's (obs, reward, info)
    and every reward."""
    rewards = []
    while True:
        obs, r, term, trunc, info = env.step(np.asarray(action, dtype=float))
        rewards.append(r)
        if term or trunc:
            return obs, rewards, info


def _assert_finite_metrics(m):
    for key in METRIC_COLUMNS + (("return",) if "return" in m else ()):
        assert m[key] is None or math.isfinite(m[key]), f"{key} = {m[key]}"


# --- 1. a touch PyBullet reports is a collision ---------------------------------------
@pytest.mark.parametrize("control_hz", [100, 1000])
def test_contact_the_clearance_misses_is_a_collision(control_hz):
    # Issue 10 item 1: computed torque with huge limits hits the mirror with 485 N at 5 ms
    # while the tool centre's clearance is still +0.0245 mm (contact solved one step ahead).
    env = ConstrainedArmEnv("FineMotion", prior="computed_torque", torque_limit=[1e6, 1e6],
                            control_hz=control_hz, record_trace=True)
    env.reset(seed=0)
    _, _, info = _run(env)
    m = info["episode_metrics"]
    env.close()
    assert m["termination"] == "collision"
    assert m["min_clearance"] > 0.0  # the kinematic check alone never sees it
    assert m["clearance_collision_steps"] == 0.0
    assert m["contact_collision_steps"] >= 1.0
    assert m["collision_steps"] == m["contact_collision_steps"]
    touch = np.flatnonzero(info["trace"]["contact_f_n"] > 0.0)
    assert m["first_collision_time"] == pytest.approx(info["trace"]["t"][touch[0]])
    assert m["first_collision_time"] == pytest.approx(0.005)
    assert info["trace"]["contact_f_n"].max() > 400.0


def test_contact_collisions_count_without_termination():
    env = ConstrainedArmEnv("FineMotion", prior="computed_torque", torque_limit=[1e6, 1e6],
                            terminate_on_collision=False, force_limit=1e6, duration=0.1)
    env.reset(seed=0)
    obs, r, *_, info = env.step(np.zeros(2))
    assert info["termination"] is None
    assert info["reward_terms"]["collision"] < 0.0  # the touch is penalised like a clearance collision
    _, _, info = _run(env)
    m = info["episode_metrics"]
    env.close()
    assert m["collision_steps"] >= m["contact_collision_steps"] >= 1.0
    assert m["collision_steps"] >= m["clearance_collision_steps"]


def test_collision_columns_of_a_trace_without_contact_solver():
    # The ideal simulation has no contact solver: its trace has no contact_f_n.
    env = ConstrainedArmEnv("FineMotion", record_trace=True, duration=0.05)
    env.reset(seed=0)
    _, _, info = _run(env)
    env.close()
    trace = {k: v for k, v in info["trace"].items() if k != "contact_f_n"}
    m = episode_metrics(env.task, trace)
    assert m["contact_collision_steps"] is None
    assert m["collision_steps"] == m["clearance_collision_steps"]
    assert episode_metrics(ConstrainedArmEnv("WallPolish").task, trace)["contact_collision_steps"] == 0.0


# --- 2. a non-finite prior torque ends the episode cleanly -----------------------------
class BrokenPrior:
    """Gravity compensation that returns ``value`` from call ``after`` on."""

    def __init__(self, arm, value, after):
        self.arm, self.value, self.after = arm, value, after

    def reset(self, context: ControllerContext) -> None:
        self.calls = 0

    def torque(self, m: Measurement, r: Reference) -> np.ndarray:
        self.calls += 1
        if self.calls > self.after:
            return np.array([self.value, 0.0])
        return gravity_torque(self.arm, m.q)

    def signals(self) -> dict[str, float]:
        return {}


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("after", [0, 1, 10, 25])  # at reset, inside a step, at an env-step boundary
def test_non_finite_prior_torque_ends_unstable_with_finite_numbers(value, after):
    task_env = ConstrainedArmEnv("FreeMotion")
    arm = task_env.task.arm
    task_env.close()
    env = ConstrainedArmEnv("FreeMotion", prior=BrokenPrior(arm, value, after), residual_scale=0.2,
                            record_trace=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (OBS_DIM + 2,) and np.all(np.isfinite(obs))  # prior slots included
    steps = 0
    while True:
        obs, r, term, trunc, info = env.step(np.array([0.3, -0.3]))
        steps += 1
        assert np.all(np.isfinite(obs)), obs
        assert math.isfinite(r)
        if term or trunc:
            break
    m = info["episode_metrics"]
    env.close()
    assert term and info["termination"] == "unstable" and m["termination"] == "unstable"
    assert steps == after // env.substeps + 1  # ends in the env step that would apply it
    assert info["reward_terms"]["termination"] < 0.0 and math.isfinite(info["reward_terms"]["termination"])
    _assert_finite_metrics(m)
    assert np.all(np.isfinite(info["trace"]["tau"]))  # the torque was never applied
    assert info["trace"]["t"][-1] == pytest.approx(after * env.dt)


@pytest.mark.parametrize("scenario", [None, "sensor_all"])
def test_a_non_finite_physics_state_is_not_recorded(scenario):
    # A diverging PyBullet state (NaN or inf readings) ends the episode "unstable"; the
    # trace, the last observation, the reward and the metrics hold finite values only.
    env = ConstrainedArmEnv("FreeMotion", prior="parra_vega_free", record_trace=True, scenario=scenario)
    env.reset(seed=0)
    advance, calls = env.sim.advance, []

    def diverging(tau1, tau2):
        calls.append(1)
        r = advance(tau1, tau2)
        return (math.nan, *r[1:]) if len(calls) == 25 else r

    env.sim.advance = diverging
    steps = 0
    while True:
        obs, r, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        if term or trunc:
            break
    env.close()
    assert info["termination"] == "unstable" and steps == 3
    assert np.all(obs == 0.0) and math.isfinite(r)
    assert len(info["trace"]["t"]) == 25 and info["trace"]["t"][-1] == pytest.approx(0.024)
    for key, value in info["trace"].items():
        assert np.all(np.isfinite(value)), key
    assert np.all(np.isfinite(info["q"])) and info["time"] == pytest.approx(0.024)
    _assert_finite_metrics(info["episode_metrics"])


# --- 3. PyBullet's joint-speed cap is lifted --------------------------------------------
def test_blow_up_faster_than_100_rad_s_is_detected():
    # PyBullet clamps joint speeds at maxJointVelocity (default 100 rad/s): with
    # max_joint_velocity = 200 a diverging arm was never judged unstable (this one sat at
    # 100.0 rad/s and ended "workspace" after 0.1 s; without the workspace limit it ran
    # to the time limit).
    env = ConstrainedArmEnv("FreeMotion", torque_limit=[1e4, 1e4], max_joint_velocity=200.0, record_trace=True)
    env.reset(seed=0)
    _, _, info = _run(env, (1.0, 1.0))
    env.close()
    assert info["termination"] == "unstable" and info["time"] == pytest.approx(0.01)
    assert np.abs(info["trace"]["dq"]).max() > 200.0


def test_metrics_stay_finite_at_absurd_torques():
    # torque_rms was inf at a torque limit of 1e300: the squares overflow, not the values.
    env = ConstrainedArmEnv("FreeMotion", record_trace=True, duration=0.05)
    env.reset(seed=0)
    _, _, info = _run(env)
    env.close()
    trace = dict(info["trace"])
    n = len(trace["t"])
    trace["tau"] = np.where(np.arange(n)[:, None] % 2, 1e300, -1e300) * np.ones((n, 2))
    trace["q"] = trace["q"] + 1e200  # errors whose squares overflow
    m = episode_metrics(env.task, trace)
    _assert_finite_metrics(m)
    assert m["torque_rms"] == pytest.approx(math.sqrt(2.0) * 1e300, rel=1e-12)
    assert m["chattering"] == pytest.approx(2.0 * math.sqrt(2.0) * 1e300, rel=1e-12)
    assert m["joint_err_rms"] == pytest.approx(math.sqrt(2.0) * 1e200, rel=1e-12)


def test_safe_metrics_equal_the_plain_formulas_on_ordinary_traces():
    env = ConstrainedArmEnv("FreeMotion", record_trace=True, duration=0.2)
    env.reset(seed=0)
    _, _, info = _run(env, (0.2, -0.1))
    env.close()
    tr, m = info["trace"], info["episode_metrics"]
    tau = tr["tau"][1:]
    assert m["torque_rms"] == float(np.sqrt(np.mean(np.linalg.norm(tau, axis=1) ** 2)))
    assert m["chattering"] == float(np.mean(np.linalg.norm(np.diff(tau, axis=0), axis=1)))


# --- 4. parra_vega_force: the reset reading is not a force sample -----------------------
def test_parra_vega_force_first_force_sample_is_not_integrated():
    """With ``integrate_force_first`` ΔF(t_k) = Σ_{j=1..k} Δλ_j dt (right rectangle), so
    ΔF(t0) = 0: the first call must not add ``dt · (0 − f_d)`` for the force sensor's
    reset reading (PyBullet reads 0 before the first physics step). Then ΔF, S_qF and
    ∫sat(S_qF) are all 0 at t0, ``λ_c = f_d`` and the first torque is that of the left
    rectangle (``integrate_force_first=False``), which also has ΔF(t0) = 0.

    The first-step contact force is then the hard-contact constraint force of that
    torque on the true arm at rest, ``f_n = J_φ H⁻¹ (τ − G) / (J_φ H⁻¹ J_φᵀ)``
    (``dq = 0``: no ``C dq``, ``B0 dq`` or ``dJ_φ dq`` terms): 28.8 N measured, where f_d = 20 N
    and the feed-through ``−β J_φ⁺ᵀ Δλ = +β J_φ⁺ᵀ f_d`` of ``ddq_r`` (through Ĥ) adds
    the rest. Integrating the reset reading gave ΔF(t0) = −0.02 N s, sat(S_qF) = −2/3,
    ``λ_c = f_d + 0.04 + 6.7`` N and 38.5 N.
    """
    def first_step(integrate_force_first):
        ctrl = make_controller("parra_vega_force", task="WallPolish", integrate_force_first=integrate_force_first)
        env = ConstrainedArmEnv("WallPolish", prior=ctrl, residual_scale=0.0, control_hz=1000)
        _, info0 = env.reset(seed=0)
        *_, info = env.step(np.zeros(2))
        env.close()
        return env, info0, info

    env, info0, info = first_step(True)
    _, _, info_left = first_step(False)
    tau = info["torque"]
    np.testing.assert_array_equal(tau, info_left["torque"])  # ΔF(t0) = 0 in both orderings
    arm, q = env.task.arm, info0["q"]
    J = env.task.surface.J_phi(arm, q)
    Hinv_J = np.linalg.solve(mass_matrix(arm, q), J)
    expected = float(Hinv_J @ (tau - gravity_torque(arm, q))) / float(J @ Hinv_J)
    assert np.all(info0["dq"] == 0.0) and info0["normal_force"] == 0.0  # at rest, sensor reads 0
    assert info["contact_normal_force"] == pytest.approx(expected, rel=1e-3)
    # λ_c = f_d(t0) with f_d(t0) = force_mean + force_amplitude sin 0 of the task's YAML (read directly), and the
    # feed-through −β J_φ⁺ᵀ Δλ of ddq_r pushes beyond it (measured: 28.8 N)
    wall = yaml.safe_load((Path(__file__).resolve().parents[1] / "configs/tasks/WallPolish.yaml").read_text())
    assert info0["f_d"] == pytest.approx(wall["force_mean"] + wall["force_amplitude"] * math.sin(0.0), abs=1e-12)
    assert wall["force_mean"] < info["contact_normal_force"] < 2 * wall["force_mean"]
    # The signals are those of the call at t1 (for the next step): ΔF(t1) = Δλ_1 dt alone.
    assert info["prior_signals"]["S_qF"] == pytest.approx(env.dt * (info["normal_force"] - info["f_d"]), rel=1e-12)


# --- 9. the trace grows with the episode ------------------------------------------------
def test_long_episode_does_not_preallocate_its_trace_or_reference():
    env = ConstrainedArmEnv("FreeMotion", duration=3600.0)
    n_phys = env.max_steps * env.substeps
    assert n_phys == 3_600_000
    assert env._trace.buffer.nbytes < 20e6  # not 3.6M rows × 11 columns × 8 B = 317 MB
    assert env.reference.nbytes < 20e6  # not 3.6M rows × 15 columns × 8 B = 432 MB
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(2))
    assert env._trace.length == 31
    env.close()


def test_trace_grows_past_its_first_chunk_and_keeps_every_row(monkeypatch):
    import constrained_envs.reference_window as window
    import constrained_envs.trace as trace_module

    def episode(env):
        env.reset(seed=0)
        return _run(env)[2]

    env = ConstrainedArmEnv("FreeMotion", record_trace=True, prior="parra_vega_free", duration=0.3)
    expected = episode(env)
    env.close()
    monkeypatch.setattr(trace_module, "TRACE_CHUNK_ROWS", 7)
    monkeypatch.setattr(window, "REFERENCE_WINDOW_ROWS", 13)
    env = ConstrainedArmEnv("FreeMotion", record_trace=True, prior="parra_vega_free", duration=0.3)
    assert env._trace.buffer.shape[0] == 7 and env.reference.window_rows == 13
    for _ in range(2):  # the grown buffer is reused by the next episode
        info = episode(env)
        assert env._trace.length == len(expected["trace"]["t"]) == 301
        assert info["trace"].keys() == expected["trace"].keys()
        for key, value in expected["trace"].items():
            np.testing.assert_array_equal(info["trace"][key], value)
        assert info["episode_metrics"] == expected["episode_metrics"]
    env.close()


def test_trace_capacity_is_the_episode_length(monkeypatch):
    import constrained_envs.trace as trace_module

    monkeypatch.setattr(trace_module, "TRACE_CHUNK_ROWS", 2)
    trace = trace_module.Trace(5)
    for i in range(5):
        trace.append((float(i),) * len(trace_module.TRACE_COLUMNS))
    assert len(trace.buffer) == 5 and list(trace.arrays()["t"]) == [0.0, 1.0, 2.0, 3.0, 4.0]
    with pytest.raises(IndexError, match="full"):
        trace.append((5.0,) * len(trace_module.TRACE_COLUMNS))


@pytest.mark.parametrize("task", ["WallPolish", "CircleConstraint", "FineMotion", "FreeMotion", "PayloadTracking"])
def test_reference_windows_equal_one_table(task, monkeypatch):
    import constrained_envs.reference_window as window

    env = ConstrainedArmEnv(task)
    full = env.task.reference_table(np.arange(env.max_steps * env.substeps + 1) * env.dt)
    env.close()
    monkeypatch.setattr(window, "REFERENCE_WINDOW_ROWS", 97)
    ref = ConstrainedArmEnv(task).reference
    assert ref.rows == len(full.t)
    for k in (0, 1, 96, 97, 98, 500, 97 * 7, len(full.t) - 1, 3):
        a, b = ref.at(k), full.at(k)
        for field in ("t", "q", "dq", "ddq", "x", "dx", "ddx", "f_d"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    with pytest.raises(IndexError):
        ref.at(len(full.t))


# --- 10. actions are two real numbers ----------------------------------------------------
@pytest.mark.parametrize("action", [
    ["0.5", "1"], "ab", True, np.bool_(True), [True, False], np.array([True, False]), [True, 0.5],
    [0.5 + 0.1j, 0.0], np.array([1j, 0.0]), {"a": 1.0, "b": 2.0}, None, [None, 0.0],
    [[0.1, 0.2]], np.zeros((2, 1)), [0.1, [0.2]], object(),
])
def test_bad_action_types_are_a_value_error_naming_the_action(action):
    env = ConstrainedArmEnv("FreeMotion")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    env.close()


@pytest.mark.parametrize("action", [[0.5, -1.0], (0, 1), np.array([0.5, -1.0], np.float32),
                                    np.array([1, 0], np.int64), [np.float32(0.5), np.int16(1)]])
def test_real_actions_of_shape_2_are_accepted(action):
    env = ConstrainedArmEnv("FreeMotion")
    env.reset(seed=0)
    info = env.step(action)[4]
    np.testing.assert_allclose(info["torque"], np.asarray(action, dtype=float) * env.task.torque_limit)
    env.close()
