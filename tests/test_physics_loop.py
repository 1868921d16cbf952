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
    assert (r.t, r.f_d, r.f_d_integral) == (0.5, table.f_d[1], table.f_d_integral[1])
    assert Reference._make(table.packed()[1].tolist()) == r
    assert Reference.from_arrays(r.t, r.q, r.dq, r.ddq, r.x, r.dx, r.ddx, r.f_d, r.f_d_integral) == r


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
