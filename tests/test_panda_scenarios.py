"""The planar scenarios on the Panda tasks: each section changes what it should, measured against an
independent oracle (pinocchio's θ and dynamics, the sensor model's formulas), the nominal world changes
nothing, and what cannot apply is a ValueError naming the field."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from constrained_envs.panda.env import PandaEnv  # noqa: E402
from constrained_envs.panda.scenario_fields import ERROR_PAIRS  # noqa: E402
from constrained_envs.robots.pinocchio_robot import scaled_theta  # noqa: E402
from constrained_envs.scenarios.spec import FIELDS  # noqa: E402

SHORT = 0.05  # s: 50 physics steps, 5 env steps


def _episode(task: str, scenario, *, prior: str | None = None, seed: int = 0, steps: int | None = None,
             action_scale: float = 0.0, **kw):
    """(env after the episode, its infos, observations) of zero (or small random) actions."""
    env = PandaEnv(task, prior=prior, scenario=scenario, record_trace=True, duration=kw.pop("duration", SHORT), **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    infos, observations = [info], [obs]
    done, k = False, 0
    while not done and (steps is None or k < steps):
        obs, _, term, trunc, info = env.step(action_scale * rng.uniform(-1, 1, 7))
        infos.append(info)
        observations.append(obs)
        done, k = term or trunc, k + 1
    return env, infos, np.array(observations)


@pytest.mark.parametrize(("task", "prior"), [("PandaWallPolish", "parra_vega_force"), ("PandaFreeMotion", "slotine_li"),
                                             ("PandaFineMotion", None)])
def test_nominal_is_the_env_without_a_scenario_bit_for_bit(task, prior):
    runs = []
    for scenario in (None, "nominal", ["nominal"]):
        env, infos, obs = _episode(task, scenario, prior=prior, action_scale=0.3)
        runs.append((obs, infos[-1]["trace"], infos[-1]["episode_metrics"]["return"]))
        assert infos[-1]["scenario"] == {"name": "nominal", "values": {}}
        env.close()
    for obs, trace, ret in runs[1:]:
        np.testing.assert_array_equal(obs, runs[0][0])
        assert ret == runs[0][2]
        for key, value in trace.items():
            np.testing.assert_array_equal(value, runs[0][1][key], err_msg=key)


@pytest.mark.parametrize("e", [0.10, -0.25])
def test_model_error_scales_the_priors_theta_by_the_stated_factor(e):
    env = PandaEnv("PandaFreeMotion", prior="slotine_li", duration=SHORT,
                   scenario={"model_error": {f: e for f in ("m1", "m2", "I1", "I2")}})
    env.reset(seed=0)
    true, est = env.task.robot.theta(), env.controller_context().robot.theta()
    n = env.task.n
    np.testing.assert_allclose(est[:10 * n], (1 + e) * true[:10 * n], rtol=1e-12, atol=1e-15)
    # the section replaces the task's model error (friction unknown): the friction is now exact
    np.testing.assert_array_equal(est[10 * n:], true[10 * n:])
    assert env.task.estimated_robot.theta()[10 * n:].tolist() == [0.0] * n
    env.close()


def test_model_error_of_the_centres_moves_every_centre_of_mass_and_keeps_masses():
    env = PandaEnv("PandaFreeMotion", duration=SHORT, scenario={"model_error": {"lc1": 0.2, "lc2": 0.2}})
    env.reset(seed=0)
    true, est = env.task.robot.theta(), env.controller_context().robot.theta()
    for i in range(env.task.n):
        t, s = true[10 * i:10 * i + 10], est[10 * i:10 * i + 10]
        assert s[0] == pytest.approx(t[0], rel=1e-12)
        np.testing.assert_allclose(s[1:4], 1.2 * t[1:4], rtol=1e-12, atol=1e-15)  # m c scaled with c
    env.close()


def test_scaled_theta_keeps_each_body_physically_consistent():
    """Oracle: I_origin = I_c + m (|c|² 1 − c cᵀ) from the scaled mass, centre and tensor by hand."""
    env = PandaEnv("PandaFreeMotion", duration=SHORT)
    theta = env.task.robot.theta()
    out = scaled_theta(theta, mass=0.1, com=-0.2, inertia=0.3, friction=0.5)
    for i in range(env.task.n):
        p = theta[10 * i:10 * i + 10]
        m, c = p[0], p[1:4] / p[0]
        Io = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        Ic = Io - m * (c @ c * np.eye(3) - np.outer(c, c))
        m2, c2, Ic2 = 1.1 * m, 0.8 * c, 1.3 * Ic
        Io2 = Ic2 + m2 * (c2 @ c2 * np.eye(3) - np.outer(c2, c2))
        expect = [m2, *(m2 * c2), Io2[0, 0], Io2[0, 1], Io2[1, 1], Io2[0, 2], Io2[1, 2], Io2[2, 2]]
        np.testing.assert_allclose(out[10 * i:10 * i + 10], expect, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(out[10 * env.task.n:], 1.5 * theta[10 * env.task.n:])
    env.close()


def test_payload_raises_the_gravity_torque_the_sim_needs_by_m_g_jacobian():
    """From rest, ``τ = g(q) + Jᵀ (0, 0, m g)`` (pinocchio's g and J of the arm without the payload: the
    oracle) holds the arm with the payload still; ``g(q)`` alone lets it fall."""
    env = PandaEnv("PandaFreeMotion", duration=SHORT, scenario={"payload": {"mass": 1.5}})
    env.reset(seed=0)
    assert env.sim.payload_mass == 1.5
    q = env.task.initial_state()[0] + 0.1
    zero = np.zeros(env.task.n)
    g, J = env.task.robot.gravity(q), env.task.robot.tool_jacobian(q)
    speeds = []
    for tau in (g + J.T @ np.array([0.0, 0.0, 1.5 * env.task.description.gravity]), g):
        env.sim.reset(q, zero)
        speeds.append(np.abs(np.array(env.sim.advance(tau.tolist())[1])).max())
    assert speeds[0] < 1e-7 and speeds[1] > 1e-3
    env.close()


def test_payload_jump_changes_the_mass_at_the_stated_step_and_the_next_reset_restores_it():
    env, infos, _ = _episode("PandaFreeMotion", {"payload": {"mass": 0.5, "jump_mass": 2.0, "jump_time": 0.02}},
                             steps=1)
    assert env.sim.payload_mass == 0.5  # 10 physics steps: before the jump at step 20
    env.step(np.zeros(7))
    env.step(np.zeros(7))
    assert env.sim.payload_mass == 2.0
    env.reset(seed=0)
    assert env.sim.payload_mass == 0.5
    env.close()


def test_sensor_bias_shifts_the_sensed_force_by_the_bias():
    env, infos, _ = _episode("PandaWallPolish", "sensor_bias", prior="parra_vega_force")
    loop = env._loop
    np.testing.assert_allclose(loop.measurement.force - loop.true_measurement.force, [1.0, 0.0, 1.0], atol=1e-12)
    # the normal is +x: f_n = −n·f drops by the x bias
    assert loop.measurement.normal_force - loop.true_measurement.normal_force == pytest.approx(-1.0, abs=1e-12)
    info = infos[-1]
    np.testing.assert_allclose(info["sensed"]["force"] - loop.true_measurement.force, [1.0, 0.0, 1.0], atol=1e-12)
    env.close()


def test_sensor_delay_low_pass_and_quantisation_follow_their_formulas():
    """The last sensed force against the true trace of the same episode (delay 2 steps; resolution 0.1 N;
    a first-order low-pass at 50 Hz from the reset reading)."""
    cases = {"sensor_delay": lambda f: f[-3], "sensor_quantisation": lambda f: np.round(f[-1] / 0.1) * 0.1}
    for name, expect in cases.items():
        env, infos, _ = _episode("PandaWallPolish", name, prior="parra_vega_force")
        np.testing.assert_allclose(env._loop.measurement.force, expect(infos[-1]["trace"]["force"]), atol=1e-12,
                                   err_msg=name)
        env.close()
    env, infos, _ = _episode("PandaWallPolish", "sensor_lowpass", prior="parra_vega_force")
    f, alpha = infos[-1]["trace"]["force"], 1 - np.exp(-2 * np.pi * 50.0 * 1e-3)
    y = f[0].copy()
    for row in f[1:]:
        y = y + alpha * (row - y)
    np.testing.assert_allclose(env._loop.measurement.force, y, rtol=1e-12, atol=1e-12)
    env.close()


def test_encoder_noise_reaches_the_prior_not_the_true_state():
    env, infos, _ = _episode("PandaFreeMotion", "encoder_noise", prior="slotine_li", duration=0.2)
    loop = env._loop
    diff = loop.measurement.q - loop.true_measurement.q
    assert 0 < np.abs(diff).max() < 6e-4  # std 1e-4 rad on every joint
    np.testing.assert_array_equal(infos[-1]["q"], loop.true_measurement.q)
    env.close()


def test_a_joint_disturbance_accelerates_that_joint_by_the_inverse_mass_matrix():
    """One physics step from rest: Δdq = dt M⁻¹(q0) τ_d (pinocchio's M: the oracle), for joint 5."""
    dq = []
    for scenario in ("nominal", {"disturbance": {"step": {"torque5": 2.0}}}):
        env = PandaEnv("PandaFreeMotion", scenario=scenario, duration=SHORT, record_trace=True)
        env.reset(seed=0)
        q0 = env.task.initial_state()[0]
        env.step(np.zeros(7))
        dq.append(env._loop.trace[1, 1 + 7:1 + 14].copy())
        np.testing.assert_array_equal(env._loop.trace[1, env._loop.layout["tau"]], 0.0)  # not in tau
        env.close()
    tau = np.zeros(7)
    tau[4] = 2.0
    expect = 1e-3 * np.linalg.solve(env.task.robot.mass_matrix(q0), tau)
    np.testing.assert_allclose(dq[1] - dq[0], expect, rtol=1e-6, atol=1e-10)


def test_torque_scale_clips_the_applied_torque():
    env, infos, _ = _episode("PandaFreeMotion", {"actuator": {"torque_scale": 0.1}}, action_scale=1.0)
    tau = infos[-1]["trace"]["tau"]
    assert np.all(np.abs(tau) <= 0.1 * env.task.torque_limit + 1e-12)
    assert np.any(np.isclose(np.abs(tau), 0.1 * env.task.torque_limit))
    env.close()


def test_start_offsets_keep_the_tool_on_the_wall():
    env = PandaEnv("PandaWallPolish", duration=SHORT, scenario="varied_start")
    plane, robot = env.task.surface, env.task.robot
    q_nom, _ = env.task.initial_state()
    for seed in range(3):
        _, info = env.reset(seed=seed)
        q, dq = info["q"], info["dq"]
        assert q[0] != q_nom[0]
        assert plane.value_at(robot.tool_position(q)) == pytest.approx(plane.value_at(robot.tool_position(q_nom)),
                                                                        abs=1e-12)
        assert float(plane.J_phi(robot, q) @ dq) == pytest.approx(0.0, abs=1e-12)
    env.close()


def test_contact_friction_is_set_on_the_tool():
    import pybullet

    env = PandaEnv("PandaWallPolish", duration=SHORT, scenario="friction_0.6")
    env.reset(seed=0)
    info = pybullet.getDynamicsInfo(env.sim.body_id, env.sim._tool, physicsClientId=env.sim.client_id)
    assert info[1] == pytest.approx(0.6)
    env.close()


@pytest.mark.parametrize(("scenario", "message"), [
    ("fault_surface_tilt", "surface.tilt cannot apply to PandaWallPolish: the Panda's wall is built once"),
    ("stiffness_3e4", "contact.stiffness cannot apply to PandaWallPolish: the Panda's contact is hard"),
    ({"payload": {"mass": 1.0, "position": 0.2}}, "payload.position cannot apply"),
    ({"model_error": {"m1": 0.1, "m2": 0.2}}, "model_error.m1 = 0.1 and model_error.m2 = 0.2 differ"),
    ({"model_error": {"I1": [0.0, 0.1]}}, "model_error.I1 = (0.0, 0.1) and model_error.I2 = None differ"),
])
def test_what_cannot_apply_is_an_error_naming_it(scenario, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        PandaEnv("PandaWallPolish", duration=SHORT, scenario=scenario)


def test_joint_fields_beyond_the_planar_arm_are_an_error_there():
    from constrained_envs.env import ConstrainedArmEnv

    with pytest.raises(ValueError, match=r"\['disturbance.step.torque3'\] name joints beyond WallPolish's 2"):
        ConstrainedArmEnv("WallPolish", scenario={"disturbance": {"step": {"torque3": 1.0}}})
    with pytest.raises(ValueError, match=r"\['start.dq7', 'start.q3'\] name joints beyond FreeMotion's 2"):
        ConstrainedArmEnv("FreeMotion", scenario={"start": {"q3": 0.1, "dq7": 0.1}})
    assert {f"disturbance.impulse.torque{j}" for j in range(1, 8)} <= set(FIELDS)


def test_every_model_error_pair_is_a_planar_field():
    assert {f"model_error.{f}" for pair in ERROR_PAIRS.values() for f in pair} == \
        {k for k in FIELDS if k.startswith("model_error.")}


def test_a_randomised_scenario_draws_by_the_reset_seed():
    """The study's training distribution (ranges on model error, friction, force noise, start): the same
    seed gives the same draw and episode, another seed another draw."""
    runs = {}
    for seed in (3, 3, 4):
        env, infos, obs = _episode("PandaWallPolish", "randomised", prior="parra_vega_force", seed=seed)
        runs.setdefault(seed, []).append((infos[0]["scenario"]["values"], obs))
        env.close()
    (v1, o1), (v2, o2) = runs[3]
    assert v1 == v2
    np.testing.assert_array_equal(o1, o2)
    v3 = runs[4][0][0]
    assert v3["contact.friction"] != v1["contact.friction"] and v3["model_error.m1"] == v3["model_error.m2"]
