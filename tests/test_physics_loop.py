"""The one physics-step loop, its sensor model and the data records that cross the env–controller seam."""

from __future__ import annotations

import math

import numpy as np
import pytest

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.interfaces import Measurement, Reference
from constrained_envs.physics_loop import StepStats
from constrained_envs.sensing import DelayLine
from constrained_envs.tasks import RewardInputs, make_task
from constrained_envs.trace import TRACE_COLUMNS, Trace


def _episode(env, action, steps):
    env.reset(seed=0)
    out = []
    for _ in range(steps):
        out.append(env.step(np.asarray(action))[4])
    return out


def test_measurement_and_reference_are_plain_float_records():
    m = Measurement.from_arrays(0.1, np.array([1.0, 2.0]), [3.0, 4.0], (5.0, 6.0), 7.0)
    assert m == (0.1, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0) and all(type(v) is float for v in m)
    np.testing.assert_array_equal(m.q, [1.0, 2.0])
    np.testing.assert_array_equal(m.dq, [3.0, 4.0])
    np.testing.assert_array_equal(m.force, [5.0, 6.0])
    assert Measurement._fields[1:7] == TRACE_COLUMNS[1:7] and len(Measurement._fields) == 8  # a trace row's head
    table = make_task("WallPolish").reference_table(np.array([0.0, 0.5]))
    r = table.at(1)
    assert all(type(v) is float for v in r)
    for name in ("q", "dq", "ddq", "x", "dx", "ddx"):
        np.testing.assert_array_equal(getattr(r, name), getattr(table, name)[1])
    assert (r.t, r.f_d) == (0.5, table.f_d[1])
    assert Reference._make(table.packed()[1].tolist()) == r
    assert Reference.from_arrays(r.t, r.q, r.dq, r.ddq, r.x, r.dx, r.ddx, r.f_d) == r


def test_step_stats_are_the_sums_of_the_step_s_trace_rows():
    env = ConstrainedArmEnv("WallPolish", record_trace=True)
    env.reset(seed=0)
    k0 = env.physics_step
    st = env._loop.run(0.2, -0.1)
    assert isinstance(st, StepStats) and st.steps == env.substeps == env.physics_step - k0 and st.finite
    rows = env._trace.arrays()
    new = slice(k0 + 1, k0 + 1 + st.steps)
    assert st.normal_force == sum(rows["f_n"][new].tolist())
    assert st.force_x == sum(rows["force"][new, 0].tolist()) and st.force_z == sum(rows["force"][new, 1].tolist())
    assert st.contact_normal_force == sum(rows["contact_f_n"][new].tolist())
    assert (st.sensed_force_x, st.sensed_normal_force) == (st.force_x, st.normal_force)  # no sensor: identity
    assert st.max_joint_speed == float(np.abs(rows["dq"][new]).max())
    lim = env.task.torque_limit
    assert st.effort == pytest.approx(env.substeps * ((0.2 * lim[0] / lim[0]) ** 2 + (0.1 * lim[1] / lim[1]) ** 2))
    assert env.measurement == Measurement._make(env._trace.buffer[env.physics_step, :8].tolist())
    env.close()


def test_a_scenario_in_the_loop_that_changes_nothing_runs_the_nominal_trajectory():
    """The nominal world and a no-op scenario acting in the loop (zero disturbance) share one loop."""
    noop = {"disturbance": {"step": {"torque1": 0.0, "torque2": 0.0}}}
    for task, prior in (("WallPolish", "parra_vega_force"), ("FreeMotion", None)):
        runs = []
        for scenario in (None, noop):
            env = ConstrainedArmEnv(task, scenario=scenario, prior=prior, record_trace=True)
            infos = _episode(env, (0.1, -0.1), 15)
            runs.append(infos)
            env.close()
        nominal, noop_run = runs
        assert "sensed" in noop_run[-1] and "sensed" not in nominal[-1]
        for a, b in zip(nominal, noop_run):
            np.testing.assert_array_equal(a["q"], b["q"])
            np.testing.assert_array_equal(a["torque"], b["torque"])
            assert a["reward_terms"] == b["reward_terms"]
            np.testing.assert_array_equal(b["sensed"]["q"], b["q"])


def test_delay_line_returns_the_sample_pushed_steps_calls_earlier():
    line = DelayLine(2)
    assert [line.push(v) for v in (1, 2, 3, 4, 5)] == [1, 1, 1, 2, 3]  # the first sample fills the line
    line.clear(fill=9)
    assert [line.push(v) for v in (1, 2, 3)] == [9, 9, 1]
    assert [DelayLine(0).push(v) for v in (1, 2)] == [1, 2]
    with pytest.raises(ValueError, match="steps must be an integer >= 0"):
        DelayLine(-1)


def test_sensor_delay_of_the_env_is_the_delay_line():
    """The env's delayed force equals the true force ``delay`` physics steps earlier (no other sensor effect)."""
    env = ConstrainedArmEnv("WallPolish", scenario={"sensor": {"force_delay": 3}}, record_trace=True, duration=0.03)
    info = _episode(env, (0.0, 0.0), 3)[-1]
    env.close()
    tr = info["trace"]
    np.testing.assert_array_equal(tr["sensed_force"][3:], tr["force"][:-3])
    np.testing.assert_array_equal(tr["sensed_force"][:4], np.repeat(tr["force"][:1], 4, axis=0))


def test_trace_extend_grows_the_buffer_in_chunks(monkeypatch):
    import constrained_envs.trace as trace

    monkeypatch.setattr(trace, "TRACE_CHUNK_ROWS", 2)
    t = Trace(7)
    t.extend([(float(i),) * len(TRACE_COLUMNS) for i in range(5)])
    t.extend([])
    assert t.length == 5 and len(t.buffer) == 8 - 1 and list(t.arrays()["t"]) == [0.0, 1.0, 2.0, 3.0, 4.0]
    with pytest.raises(IndexError, match="full"):
        t.extend([(0.0,) * len(TRACE_COLUMNS)] * 3)


def test_tasks_own_reward_and_termination_with_the_configured_discount():
    task = make_task("WallPolish", reward="clipped", clipped_reward={"discount": 0.9})
    w = task.config.clipped_reward
    terms = task.reward_terms(RewardInputs(0.02, 0.0, 25.0, 20.0, 0.5, 0, 10, terminated=True))
    assert terms["termination"] == pytest.approx(-(w.position + w.force + w.effort + w.collision) / 0.1)
    assert terms["position"] == pytest.approx(-w.position * min(0.02 / w.position_scale, w.clip) / w.clip)
    assert terms["force"] == pytest.approx(-w.force * min(5.0 / w.force_scale, w.clip) / w.clip)
    assert task.termination(0.0, 0, 0.0, 0.0) is None
    assert task.termination(math.inf, 0, 0.0, 0.0) == "unstable"
    assert task.termination(0.0, 0, task.config.force_limit + 1.0, 0.0) == "force_limit"
    assert task.termination(0.0, 0, 0.0, task.config.max_tracking_error + 0.1) == "workspace"
    fine = make_task("FineMotion", terminate_on_collision=False)
    assert fine.termination(0.0, 3, 0.0, 0.0) is None and make_task("FineMotion").termination(0.0, 3, 0.0, 0.0) \
        == "collision"
    step = RewardInputs(0.0, 0.0, 0.0, 0.0, 0.0, 2, 10, False)
    assert "force" not in fine.reward_terms(step) and "contact" not in fine.reward_terms(step)  # no contact desired
    assert fine.reward_terms(step)["collision"] == pytest.approx(-fine.config.dense_reward.collision * 2 / 10)


def test_advance_returns_what_the_simulation_reads_afterwards():
    env = ConstrainedArmEnv("WallPolish")
    env.reset(seed=0)
    r = env.sim.advance(10.0, -5.0)
    assert r[:6] == env.sim.readings() and r[6] == env.sim.contact_normal_force() > 0.0
    np.testing.assert_array_equal(env.sim.q, r[:2])
    np.testing.assert_array_equal(env.sim.tool_force(), r[4:6])
    env.close()


def test_a_prior_torque_of_another_shape_is_a_value_error():
    class Three:
        def reset(self, context):
            pass

        def torque(self, measurement, reference):
            return np.zeros(3)

        def signals(self):
            return {}

    with pytest.raises(ValueError, match=r"the prior's torque must have shape \(2,\), got shape \(3,\)"):
        ConstrainedArmEnv("FreeMotion", prior=Three()).reset(seed=0)


class _ConstantTorque:
    """A prior that commands the same joint torques (N m) at every physics step."""

    def __init__(self, tau):
        self.tau = np.array(tau, dtype=float)

    def reset(self, context) -> None:
        pass

    def torque(self, m, r) -> np.ndarray:
        return self.tau

    def signals(self) -> dict[str, float]:
        return {}


@pytest.mark.parametrize("tau, saturated", [((1e4, 0.0), True), ((0.0, -1e4), True), ((1e4, 1e4), True),
                                             ((1.0, -1.0), False)])
def test_a_command_clipped_on_either_joint_is_saturated(tau, saturated):
    env = ConstrainedArmEnv("FreeMotion", prior=_ConstantTorque(tau), residual_scale=0.0, record_trace=True,
                            duration=0.02)
    env.reset(seed=0)
    done = False
    while not done:  # the trace comes with the episode's last info
        *_, terminated, truncated, info = env.step(np.zeros(2))
        done = terminated or truncated
    env.close()
    tr, lim = info["trace"], env.task.torque_limit
    assert len(tr["t"]) == 21 and np.all(tr["saturated"][1:] == saturated)
    np.testing.assert_array_equal(tr["tau"][1:], np.tile(np.clip(tau, -lim, lim), (20, 1)))


@pytest.mark.parametrize("action, saturated", [((1.0, 0.0), True), ((0.0, -1.0), True), ((0.4, -0.4), False)])
def test_an_action_beyond_a_scaled_down_actuator_is_saturated(action, saturated):
    # actuator.torque_scale 0.5: the limit halves, the action still spans the nominal limit
    env = ConstrainedArmEnv("FreeMotion", scenario={"actuator": {"torque_scale": 0.5}}, record_trace=True,
                            duration=0.02)
    env.reset(seed=0)
    done = False
    while not done:
        *_, terminated, truncated, info = env.step(np.array(action))
        done = terminated or truncated
    env.close()
    tr, lim = info["trace"], env.task.torque_limit
    assert np.all(tr["saturated"][1:] == saturated)
    np.testing.assert_allclose(tr["tau"][1], np.clip(np.array(action) * lim, -0.5 * lim, 0.5 * lim), rtol=1e-12)


def _episode_trace(env, action=(0.0, 0.0)):
    env.reset(seed=0)
    done = False
    while not done:
        *_, terminated, truncated, info = env.step(np.array(action))
        done = terminated or truncated
    return info["trace"]


def test_the_normal_force_on_a_circle_is_taken_at_the_tool_position():
    env = ConstrainedArmEnv("CircleConstraint", prior="su_stepanenko", residual_scale=0.0, record_trace=True,
                            duration=0.05)
    tr = _episode_trace(env)
    env.close()
    q, F = tr["q"][1:], tr["force"][1:]
    arm = env.task.arm
    p = np.column_stack([arm.l1 * np.cos(q[:, 0]) + arm.l2 * np.cos(q.sum(1)),
                         arm.l1 * np.sin(q[:, 0]) + arm.l2 * np.sin(q.sum(1))])
    expected = np.einsum("ij,ij->i", p, F) / np.linalg.norm(p, axis=1)  # φ = r − |p|: f_n = −∇φ·F = p·F/|p|
    assert np.abs(expected).max() > 1.0  # it presses
    np.testing.assert_allclose(tr["f_n"][1:], expected, rtol=1e-12, atol=1e-12)


def test_row_zero_is_the_reset_and_steps_count_per_env_step():
    env = ConstrainedArmEnv("FreeMotion", record_trace=True, duration=0.03)
    env.reset(seed=0)
    for _ in range(2):
        st = env._loop.run(0.3, -0.2)
        assert st.steps == env.substeps  # also on the second env step (counted from where it started)
    env.close()
    rows = env._trace.arrays()
    assert not rows["saturated"][0] and np.all(rows["tau"][0] == 0.0) and rows["t"][0] == 0.0


class _Plain:
    def __init__(self, tau):
        self.tau = np.array(tau, dtype=float)

    def reset(self, context):
        pass

    def torque(self, m, r):
        return self.tau

    def signals(self):
        return {}


def test_the_residual_adds_to_the_prior_and_the_effort_is_of_the_applied_torque():
    env = ConstrainedArmEnv("FreeMotion", prior=_Plain((5.0, -3.0)), residual_scale=0.1, record_trace=True,
                            duration=0.03)
    env.reset(seed=0)
    lim = env.task.torque_limit
    st = env._loop.run(0.5, -0.25)
    tau = np.array([5.0 + 0.1 * lim[0] * 0.5, -3.0 - 0.1 * lim[1] * 0.25])
    np.testing.assert_allclose(env._trace.arrays()["tau"][1:env.substeps + 1], np.tile(tau, (env.substeps, 1)),
                               rtol=1e-15)
    assert st.effort == pytest.approx(env.substeps * float(np.sum((tau / lim) ** 2)), rel=1e-12)
    env.close()


def test_the_sensed_sums_are_the_sensed_rows():
    env = ConstrainedArmEnv("WallPolish", scenario={"sensor": {"force_noise": 0.5, "force_bias_x": 0.3}},
                            record_trace=True, duration=0.05)
    env.reset(seed=0)
    k0 = env.physics_step
    st = env._loop.run(0.1, 0.0)
    rec = env._loop.sensor.record
    from constrained_envs.trace import SENSED_VIEWS

    views = rec.views(SENSED_VIEWS, k0 + 1, k0 + 1 + st.steps)
    assert st.sensed_normal_force == pytest.approx(float(np.sum(views["sensed_f_n"])), rel=1e-12)
    assert st.sensed_force_x == pytest.approx(float(np.sum(views["sensed_force"][:, 0])), rel=1e-12)
    assert st.sensed_force_z == pytest.approx(float(np.sum(views["sensed_force"][:, 1])), rel=1e-12)
    assert st.sensed_force_x != pytest.approx(st.force_x)  # the bias and noise act
    env.close()


def test_a_surface_not_to_touch_must_be_a_plane():
    from types import SimpleNamespace

    from constrained_envs.model.constraints import CircleConstraint
    from constrained_envs.physics_loop import PhysicsLoop

    loop = PhysicsLoop(None, None, None, dt=1e-3, substeps=10, torque_limit=np.ones(2), l1=1.0, l2=0.8, prior=None,
                       action_scale=1.0, collision_surface=True, nominal_surface=None, sensed=None)
    episode = SimpleNamespace(surface=CircleConstraint(dependent_joint=1, offset=0.0, radius=1.3))
    with pytest.raises(ValueError) as info:
        loop.start(episode)
    assert str(info.value) == "a surface the tool must not touch must be a plane, got CircleConstraint"


class _ScriptedSim:
    """A simulation that replays given readings ``(q1, q2, dq1, dq2, fx, fz, contact_f_n)``, one per step."""

    def __init__(self, rows):
        self.rows = list(rows)
        self._last = self.rows.pop(0)  # the reset reading

    def readings(self):
        return self._last[:6]

    def contact_normal_force(self):
        return self._last[6]

    def advance(self, tau1, tau2):
        self._last = self.rows.pop(0)
        return self._last


def test_any_contact_force_or_a_tool_centre_at_or_through_the_surface_is_a_collision_step():
    from types import SimpleNamespace

    from constrained_envs.model.constraints import PlaneConstraint
    from constrained_envs.model.planar import tool_point
    from constrained_envs.physics_loop import PhysicsLoop

    l1, l2 = 1.0, 0.8
    q_clear, q_deep = (0.3, 1.2), (0.0, 0.3)
    x_clear = tool_point(l1, l2, *q_clear)[0]
    x_deep = tool_point(l1, l2, *q_deep)[0]
    wall = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.0), distance=x_clear + 0.01)
    assert x_deep - wall.distance > 0.3  # the second state is 0.3-1 m through the wall (φ in (0.3, 1))
    rows = [(*q_clear, 0.0, 0.0, 0.0, 0.0, 0.0),   # the reset reading
            (*q_clear, 0.0, 0.0, 0.0, 0.0, 0.0),   # clear, no contact
            (*q_clear, 0.0, 0.0, 0.0, 0.0, 0.5),   # PyBullet reports a 0.5 N touch: a collision
            (*q_deep, 0.0, 0.0, 0.0, 0.0, 0.0)]    # the tool centre through the surface, no contact: a collision
    sim = _ScriptedSim(rows)
    loop = PhysicsLoop(sim, Trace(8), None, dt=1e-3, substeps=3, torque_limit=np.array([10.0, 10.0]), l1=l1,
                       l2=l2, prior=None, action_scale=1.0, collision_surface=True, nominal_surface=wall, sensed=None)
    plan = SimpleNamespace(disturbance=None, jump_step=-1, jump_mass=0.0)
    loop.start(SimpleNamespace(surface=wall, plan=plan, in_loop=False, torque_limit=(10.0, 10.0)))
    st = loop.run(0.0, 0.0)
    assert st.steps == 3 and st.collision_steps == 2 and st.contact_normal_force == 0.5
