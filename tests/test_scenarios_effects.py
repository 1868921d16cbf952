"""Scenario perturbations: each one's effect (sensors, contact, surface, payload, disturbances, actuator)
and fairness (model error and true values reach the physics, never the controller or the observation).
Definitions, bad input and seeding are in test_scenarios_loading.py."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest
from scenario_helpers import Recorder, WallSlide, run
from spec_arm import SPEC_ARM

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.model import PlaneConstraint, mass_matrix, tool_position, tool_velocity
from constrained_envs.observation import FORCE_SCALE, OBS_SLICES
from constrained_envs.sim import ArmSimulation

#: A short PayloadTracking episode that does not end on the tracking error.
PAYLOAD_SHORT = dict(duration=0.3, move_time=0.1, max_tracking_error=10.0)


# ------------------------------------------------------------------------- sensors
def test_force_noise_has_its_std_and_changes_nothing_else():
    """FreeMotion: no contact, the true force is 0; the sensed force is pure noise."""
    _, obs0, infos0 = run("FreeMotion", None, duration=2.0)
    _, obs1, infos1 = run("FreeMotion", "sensor_noise", duration=2.0)
    tr0, tr1 = infos0[-1]["trace"], infos1[-1]["trace"]
    for key in ("q", "dq", "force", "tau"):  # the physics and the true trace are unchanged
        np.testing.assert_array_equal(tr0[key], tr1[key])
    noise = tr1["sensed_force"]
    assert np.all(tr1["force"] == 0.0)
    assert noise.std(axis=0) == pytest.approx([0.5, 0.5], rel=0.05)  # 2001 samples: ±3 %
    assert np.abs(noise.mean(axis=0)).max() < 0.05
    np.testing.assert_array_equal(tr1["sensed_q"], tr1["q"])
    # the observation's force is the env-step mean of the sensed force
    mean = noise[1:11].mean(axis=0)
    np.testing.assert_allclose(obs1[1, OBS_SLICES["force"]], mean / FORCE_SCALE, rtol=1e-5, atol=1e-7)
    np.testing.assert_array_equal(obs0[:, OBS_SLICES["cos_sin_q"]], obs1[:, OBS_SLICES["cos_sin_q"]])


def test_encoder_noise_bias_quantisation():
    _, _, infos = run("FreeMotion", "encoder_noise", duration=2.0)
    tr = infos[-1]["trace"]
    err = tr["sensed_q"] - tr["q"]
    assert err.std(axis=0) == pytest.approx([1e-4, 1e-4], rel=0.05)
    np.testing.assert_array_equal(tr["sensed_dq"], tr["dq"])  # dq is not perturbed by encoder noise

    press = dict(path_speed=0.0, start_offset_z=0.0, duration=0.3)
    env = ConstrainedArmEnv("WallPolish")
    slide = WallSlide(env.task.arm)
    env.close()
    _, _, infos = run("WallPolish", "sensor_bias", prior=slide, **press)
    tr = infos[-1]["trace"]
    np.testing.assert_allclose(tr["sensed_force"] - tr["force"], 1.0, atol=1e-12)
    _, _, infos = run("WallPolish", "sensor_quantisation", prior=slide, **press)
    tr = infos[-1]["trace"]
    q = tr["sensed_force"] / 0.1
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)
    assert np.abs(tr["sensed_force"] - tr["force"]).max() <= 0.05 + 1e-12
    assert tr["force"][50:, 0].mean() == pytest.approx(-20.0, rel=0.01)


def test_low_pass_and_delay_of_the_force():
    env = ConstrainedArmEnv("WallPolish")
    slide = WallSlide(env.task.arm, press=lambda t: 20.0 + 10.0 * math.sin(60.0 * t))  # ~10 Hz
    env.close()
    kw = dict(prior=slide, start_offset_z=0.0, duration=0.3)
    _, _, infos = run("WallPolish", "sensor_lowpass", **kw)
    tr = infos[-1]["trace"]
    alpha = 1.0 - math.exp(-2 * math.pi * 50.0 * 1e-3)
    y = np.zeros_like(tr["force"])
    y[0] = tr["force"][0]
    for k in range(1, len(y)):
        y[k] = y[k - 1] + alpha * (tr["force"][k] - y[k - 1])
    np.testing.assert_allclose(tr["sensed_force"], y, atol=1e-9)
    # the delay shifts the sensed force by exactly its number of physics steps
    d = 7
    _, _, infos = run("WallPolish", {"sensor": {"force_delay": d}}, **kw)
    tr = infos[-1]["trace"]
    f, s = tr["force"], tr["sensed_force"]
    assert infos[-1]["termination"] is None and len(f) == 301
    assert np.all(np.diff(f[1:, 0]) != 0.0) and np.ptp(f[:, 0]) > 15.0  # it changes at every step
    for lag in range(10):  # the sensed signal matches the true one at this lag only
        assert (np.abs(s[lag:] - f[: len(f) - lag]).max() == 0.0) == (lag == d)
    np.testing.assert_array_equal(s[d:], f[:-d])
    np.testing.assert_array_equal(s[:d], np.repeat(f[:1], d, axis=0))
    # the prior was handed the delayed force
    env2, _, infos2 = run("WallPolish", {"sensor": {"force_delay": d}}, prior=Recorder(slide), duration=0.05)
    rec = env2.prior
    got = np.array([m.force for m in rec.measurements])
    tr2 = infos2[-1]["trace"]
    np.testing.assert_array_equal(got[: len(tr2["sensed_force"])], tr2["sensed_force"][: len(got)])


# ------------------------------------------------------------------------- contact
def test_friction_gives_mu_times_normal_force_while_sliding():
    env = ConstrainedArmEnv("WallPolish")
    slide = WallSlide(env.task.arm)
    env.close()
    _, _, infos = run("WallPolish", "friction_0.3", prior=slide, start_offset_z=0.0, duration=0.8)
    tr = infos[-1]["trace"]
    dx = np.array([tool_velocity(SPEC_ARM, q, w) for q, w in zip(tr["q"], tr["dq"])])
    sliding = slice(100, None)
    assert np.all(dx[sliding, 1] > 0.2)  # it really slides up
    f_n, f_t = tr["f_n"][sliding], -tr["force"][sliding, 1]  # friction opposes the motion (down)
    ratio = f_t / f_n
    assert ratio.mean() == pytest.approx(0.3, rel=0.02)
    assert np.all(np.abs(ratio - 0.3) < 0.015)
    _, _, infos = run("WallPolish", None, prior=slide, start_offset_z=0.0, duration=0.3)
    assert np.abs(infos[-1]["trace"]["force"][100:, 1]).max() < 0.05  # nominal μ = 0


def test_compliant_contact_deflects_by_force_over_stiffness():
    env = ConstrainedArmEnv("WallPolish")
    press = WallSlide(env.task.arm)
    env.close()
    _, _, infos = run("WallPolish", "stiffness_3e4", prior=press, path_speed=0.0, start_offset_z=0.0,
                      duration=0.5)
    tr = infos[-1]["trace"]
    x = tool_position(SPEC_ARM, tr["q"][-1])[0]
    assert tr["f_n"][-100:].mean() == pytest.approx(20.0, rel=0.01)
    assert x - 1.2 == pytest.approx(20.0 / 3e4, rel=0.05)  # penetration = f / k
    values = infos[0]["scenario"]["values"]
    assert values["contact.stiffness"] == 3e4 and values["contact.damping"] > 0


# ------------------------------------------------------------------------- surface
def test_surface_offset_and_tilt_are_real_but_not_told():
    rec = Recorder()
    env, _, infos = run("WallPolish", {"surface": {"offset": 0.01}}, prior=rec, duration=0.05)
    assert rec.contexts[0].constraint == env.task.surface  # the nominal wall
    assert infos[0]["clearance"] == pytest.approx(0.01 - 1e-5, abs=1e-9)  # true wall 1 cm farther
    assert np.all(infos[-1]["trace"]["f_n"] == 0.0)  # out of contact: the tool never reaches it
    # FineMotion: the true mirror 2 mm closer than the controller thinks -> immediate collision
    _, _, infos = run("FineMotion", {"surface": {"offset": -0.002}}, duration=0.05)
    assert infos[-1]["termination"] == "collision"
    assert infos[-1]["episode_metrics"]["min_clearance"] == pytest.approx(-0.001, abs=1e-4)
    _, _, infos = run("FineMotion", None, duration=0.02)
    assert infos[-1]["termination"] is None
    # tilt: the physical box turns about the point nearest the start
    env = ConstrainedArmEnv("WallPolish", scenario={"surface": {"tilt": 0.1}})
    env.reset(seed=0)
    true = env.sim.surface  # the simulation holds the true (tilted) surface
    assert true.normal == pytest.approx((math.cos(0.1), math.sin(0.1)))
    _, orn = pybullet.getBasePositionAndOrientation(env.sim.surface_id, physicsClientId=env.sim.client_id)
    assert orn == pytest.approx((0.0, -math.sin(0.05), 0.0, math.cos(0.05)))
    p0 = tool_position(env.task.arm, env.task.initial_state()[0])
    assert true.surface_value(p0) == pytest.approx(1e-5 * math.cos(0.1), abs=1e-12)  # the start is still on it
    env.close()


# ------------------------------------------------------------------------- payload
def _probe_mass_matrix(sim: ArmSimulation, q) -> np.ndarray:
    """The simulated mass matrix from one physics step from rest under unit torques."""
    acc = []
    for tau in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)):
        sim.reset(q, np.zeros(2))
        sim.step(tau)
        acc.append(np.array(sim.dq) / sim.dt)
    return np.linalg.inv(np.stack([acc[1] - acc[0], acc[2] - acc[0]], axis=1))


def test_payload_adds_exactly_a_point_mass():
    arm, d, q = SPEC_ARM, 0.8, np.array([0.3, 1.1])
    with ArmSimulation(arm, None) as plain, ArmSimulation(arm, None, payload_position=d) as sim:
        H0 = _probe_mass_matrix(plain, q)
        np.testing.assert_allclose(H0, mass_matrix(arm, q), atol=1e-9)
        np.testing.assert_allclose(_probe_mass_matrix(sim, q), H0, atol=1e-12)  # massless payload link
        for m in (0.5, 2.0):
            sim.set_payload_mass(m)
            c2 = math.cos(q[1])
            dH = m * np.array([[1 + d * d + 2 * d * c2, d * d + d * c2], [d * d + d * c2, d * d]])
            np.testing.assert_allclose(_probe_mass_matrix(sim, q) - H0, dH, atol=1e-9)


def test_payload_jump_appears_at_its_time():
    kw = {**PAYLOAD_SHORT, "duration": 0.4}
    static = {"payload": {"mass": 0.5}}
    _, _, a = run("PayloadTracking", static, action=(0.3, -0.2), **kw)
    _, _, b = run("PayloadTracking", "payload_jump", action=(0.3, -0.2), **kw)
    qa, qb = a[-1]["trace"]["dq"], b[-1]["trace"]["dq"]
    k = 200  # jump at half of 0.4 s: before physics step 200, so row 201 is the first to differ
    np.testing.assert_array_equal(qa[: k + 1], qb[: k + 1])
    assert np.abs(qa[k + 1] - qb[k + 1]).max() > 1e-6
    assert b[0]["scenario"]["values"]["payload.jump_time"] == pytest.approx(0.2)
    _, _, c = run("PayloadTracking", None, action=(0.3, -0.2), **kw)
    assert np.abs(c[-1]["trace"]["dq"][1] - qa[1]).max() > 1e-6  # the 0.5 kg acts from the start


# ------------------------------------------------------------------- disturbances
def test_disturbances_act_like_applied_torques_and_are_not_control_effort():
    limit = np.array([150.0, 80.0])  # PayloadTracking: no gravity
    tau = np.array([5.0, -3.0])
    _, _, a = run("PayloadTracking", {"disturbance": {"step": {"torque1": 5.0, "torque2": -3.0}}}, **PAYLOAD_SHORT)
    _, _, b = run("PayloadTracking", None, action=tau / limit, **PAYLOAD_SHORT)
    ta, tb = a[-1]["trace"], b[-1]["trace"]
    np.testing.assert_allclose(ta["q"], tb["q"], atol=1e-12)
    assert np.all(ta["tau"] == 0.0) and a[-1]["episode_metrics"]["torque_rms"] == 0.0
    np.testing.assert_array_equal(ta["tau_disturbance"][1:], np.tile(tau, (300, 1)))
    # impulse: 20 N m for 10 ms at 0.1 s, nothing before
    _, _, c = run("PayloadTracking", {"disturbance": {"impulse": {"torque1": 20.0, "time": 0.1}}}, **PAYLOAD_SHORT)
    d = c[-1]["trace"]["tau_disturbance"][:, 0]
    assert np.flatnonzero(d).tolist() == list(range(101, 111)) and np.all(d[101:111] == 20.0)
    _, _, z = run("PayloadTracking", None, **PAYLOAD_SHORT)
    np.testing.assert_array_equal(c[-1]["trace"]["q"][:101], z[-1]["trace"]["q"][:101])
    # sinusoid: 3 sin(2π 2 t)
    _, _, s = run("PayloadTracking", "disturbance_sinusoid", **PAYLOAD_SHORT)
    t = np.arange(300) * 1e-3
    np.testing.assert_allclose(s[-1]["trace"]["tau_disturbance"][1:, 1], 3.0 * np.sin(2 * np.pi * 2.0 * t),
                               atol=1e-12)


def test_torque_scale_clips_at_the_weaker_limit():
    _, obs, infos = run("PayloadTracking", {"actuator": {"torque_scale": 0.5}}, action=(1.0, -1.0),
                        duration=0.05, move_time=0.05, max_tracking_error=10.0)
    tr = infos[-1]["trace"]
    np.testing.assert_array_equal(tr["tau"][1:], np.tile([75.0, -40.0], (50, 1)))
    assert infos[-1]["episode_metrics"]["torque_saturation_frac"] == 1.0


# ---------------------------------------------------------- model error and fairness
def test_model_error_replaces_or_extends_the_task_error_for_the_controller_only():
    rec = Recorder()
    env, _, _ = run("FreeMotion", "model_error_50", prior=rec, duration=0.02)
    true = env.task.arm
    assert env.sim.params == true
    assert rec.contexts[-1].model == true.with_error({"m1": 0.5, "m2": 0.5, "I1": 0.5, "I2": 0.5})
    assert rec.contexts[-1].model.b1 == true.b1  # the task's b error is replaced
    rec = Recorder()
    run("FreeMotion", {"model_error": {"base": "task", "m1": -0.1}}, prior=rec, duration=0.02)
    assert rec.contexts[-1].model == true.with_error({"m1": -0.1, "m2": 0.25, "I1": 0.25, "I2": 0.25,
                                                     "b1": 0.25, "b2": 0.25})
    rec = Recorder()
    env, _, _ = run("FreeMotion", None, prior=rec, duration=0.02)
    assert rec.contexts[-1].model == env.task.estimated_arm == true.with_error(env.task.config.model_error)


def test_no_true_value_reaches_the_controller_or_the_observation():
    scn = {"include": ["sensor_all", "friction_0.3", "model_error_25"], "payload": {"mass": 1.0},
           "surface": {"offset": 0.002}, "sensor": {"velocity_noise": 0.01}}
    env = ConstrainedArmEnv("WallPolish")
    slide = WallSlide(env.task.arm)
    env.close()
    rec = Recorder(slide)
    env, obs, infos = run("WallPolish", scn, prior=rec, start_offset_z=0.0, duration=0.1)
    assert infos[-1]["termination"] is None
    tr = infos[-1]["trace"]
    got = rec.measurements
    # every measurement the prior got is the sensed row (not the true one)
    for m in got[1:50]:
        k = int(round(m.t / env.dt))
        np.testing.assert_array_equal(m.q, tr["sensed_q"][k])
        np.testing.assert_array_equal(m.dq, tr["sensed_dq"][k])
        np.testing.assert_array_equal(m.force, tr["sensed_force"][k])
        assert not np.array_equal(m.q, tr["q"][k]) and not np.array_equal(m.force, tr["force"][k])
    ctx = rec.contexts[0]
    assert ctx.model == env.task.arm.with_error({"m1": 0.25, "m2": 0.25, "I1": 0.25, "I2": 0.25})
    assert ctx.constraint == env.task.surface and ctx.constraint.distance == 1.2  # not the moved wall
    assert set(vars(ctx) if hasattr(ctx, "__dict__") else ctx.__slots__) == {
        "task", "model", "constraint", "dt", "torque_limit", "t0"}
    np.testing.assert_array_equal(ctx.torque_limit, env.task.torque_limit)
    # the env's own measurement (used by baseline policies) is the sensed one too
    assert env.measurement.t == tr["t"][-1] and env.physics_step == len(tr["t"]) - 1
    np.testing.assert_array_equal(env.measurement.force, tr["sensed_force"][-1])
    # the observation is built from the sensed readings
    q = tr["sensed_q"][10]
    np.testing.assert_allclose(obs[1, OBS_SLICES["cos_sin_q"]],
                               [math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])], atol=1e-7)
    np.testing.assert_allclose(obs[1, OBS_SLICES["force"]], tr["sensed_force"][1:11].mean(axis=0) / FORCE_SCALE,
                               rtol=1e-5, atol=1e-6)
    # ... while info, trace and metrics are true
    np.testing.assert_array_equal(infos[-1]["q"], tr["q"][-1])
    np.testing.assert_array_equal(infos[-1]["sensed"]["q"], tr["sensed_q"][-1])
    assert isinstance(env.task.surface, PlaneConstraint)


def test_sphere_offset_rebuilds_the_circle_and_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    env = ConstrainedArmEnv("CircleConstraint", scenario={"surface": {"offset": [0.001, 0.003]}})
    _, info = env.reset(seed=2)
    offset = info["scenario"]["values"]["surface.offset"]
    assert 0.001 <= offset <= 0.003
    assert info["clearance"] == pytest.approx(offset - 1e-5, abs=1e-9)
    assert env.sim.surface.radius == pytest.approx(env.task.surface.radius - offset)
    assert env.controller_context().constraint == env.task.surface
    env.close()
    env = ConstrainedArmEnv("WallPolish", scenario="stress")
    check_env(env, skip_render_check=True)
    env.close()
