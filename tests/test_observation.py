"""The observation layout and the info dict, value by value, against the env docstring's table.

The expected values are written from the table of the Observation Space
(scales 5 rad/s, 0.1 m, 0.5 m/s, 50 N, 10 N s, 0.01 m; phase sin, cos of
2π t/T and t/T), with inputs chosen so that no two entries coincide (a
swapped pair, a wrong scale or sign shows).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.interfaces import Measurement, Reference
from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.model.planar import tool_motion
from constrained_envs.observation import (
    OBS_DIM,
    OBS_SLICES,
    PRIOR_SLICE,
    Kinematics,
    kinematics,
    observation,
    step_info,
)

L1, L2 = 1.0, 0.8
M = Measurement(0.25, 0.3, 1.1, 0.7, -0.4, -3.0, 4.0, 3.5)  # t, q1, q2, dq1, dq2, fx, fz, f_n
REF = Reference(0.25, 0.2, 1.0, 0.5, -0.3, 0.1, -0.2, 1.1, -0.4, 0.05, 0.2, 0.01, -0.02, 21.0)
WALL = PlaneConstraint(dependent_joint=1, offset=0.002, normal=(1.0, 0.0), distance=1.2)


def test_kinematics_is_the_tool_motion_against_the_reference():
    kin = kinematics(L1, L2, M, REF, WALL)
    x, z, dx, dz = tool_motion(L1, L2, M.q1, M.q2, M.dq1, M.dq2)
    assert kin[:4] == (x, z, dx, dz)
    assert kin.ex == x - REF.x1 and kin.ez == z - REF.x2 and kin.dex == dx - REF.dx1 and kin.dez == dz - REF.dx2
    assert kin.phi == pytest.approx(x - 1.2 + 0.002, abs=1e-15)  # φ' = x − distance + δ for the wall x = 1.2
    assert kin.tracking_error == pytest.approx(math.hypot(x - REF.x1, z - REF.x2), rel=1e-15)
    assert kinematics(L1, L2, M, REF, None).phi is None


def test_every_observation_entry_is_the_documented_one():
    kin = Kinematics(1.5, -0.5, 0.2, -0.3, 0.03, -0.04, 0.15, -0.25, 0.004)
    t, duration = 0.6, 6.0  # phase angle 2π/10: sin 0.588, cos 0.809
    obs = observation(M, kin, (-2.0, 7.5), 23.0, 20.0, 1.7, t, duration, None)
    assert obs.dtype == np.float32 and obs.shape == (OBS_DIM,)
    expected = {
        "cos_sin_q": [math.cos(0.3), math.sin(0.3), math.cos(1.1), math.sin(1.1)],
        "dq": [0.7 / 5, -0.4 / 5],
        "task_error": [0.03 / 0.1, -0.04 / 0.1],
        "task_error_rate": [0.15 / 0.5, -0.25 / 0.5],
        "force": [-2.0 / 50, 7.5 / 50],
        "desired_force": [20.0 / 50],
        "force_error": [(23.0 - 20.0) / 50],
        "force_error_integral": [1.7 / 10],
        "constraint_value": [0.004 / 0.01],
        "phase": [math.sin(2 * math.pi * 0.1), math.cos(2 * math.pi * 0.1), 0.1],
    }
    assert set(expected) == set(OBS_SLICES)
    for name, values in expected.items():
        np.testing.assert_allclose(obs[OBS_SLICES[name]], np.float32(values), rtol=1e-6, atol=1e-7, err_msg=name)
    no_surface = observation(M, kin._replace(phi=None), (-2.0, 7.5), 23.0, 20.0, 1.7, t, duration, None)
    assert no_surface[OBS_SLICES["constraint_value"]][0] == 0.0


def test_the_prior_torque_follows_and_a_non_finite_one_is_zero():
    kin = Kinematics(1.5, -0.5, 0.2, -0.3, 0.03, -0.04, 0.15, -0.25, None)
    obs = observation(M, kin, (0.0, 0.0), 0.0, 0.0, 0.0, 1.0, 2.0, (0.25, -0.75))
    assert obs.shape == (OBS_DIM + 2,)
    np.testing.assert_array_equal(obs[PRIOR_SLICE], np.float32([0.25, -0.75]))
    for bad in ((math.nan, 0.5), (0.5, math.inf)):
        np.testing.assert_array_equal(observation(M, kin, (0.0, 0.0), 0.0, 0.0, 0.0, 1.0, 2.0, bad)[PRIOR_SLICE],
                                      [0.0, 0.0])


def test_step_info_is_the_true_state_and_the_reference():
    kin = kinematics(L1, L2, M, REF, WALL)
    sensed = M._replace(q1=0.31, fx=-2.5, normal_force=3.0)
    info = step_info(M, kin, REF, WALL, np.array([5.0, -6.0]), {"S": 1.0}, sensed)
    pairs = {"q": (0.3, 1.1), "dq": (0.7, -0.4), "tool_position": kin[0:2], "tool_velocity": kin[2:4],
             "force": (-3.0, 4.0), "q_d": (0.2, 1.0), "dq_d": (0.5, -0.3), "ddq_d": (0.1, -0.2),
             "x_d": (1.1, -0.4), "dx_d": (0.05, 0.2), "ddx_d": (0.01, -0.02)}
    for key, value in pairs.items():
        np.testing.assert_array_equal(info[key], value, err_msg=key)
    assert (info["time"], info["normal_force"], info["f_d"], info["phi"]) == (0.25, 3.5, 21.0, kin.phi)
    assert info["clearance"] == pytest.approx(1.2 - kin.x, abs=1e-15) and info["termination"] is None
    np.testing.assert_array_equal(info["torque"], [5.0, -6.0])
    assert info["prior_signals"] == {"S": 1.0}
    s = info["sensed"]
    assert (s["q"][0], s["force"][0], s["normal_force"]) == (0.31, -2.5, 3.0)
    np.testing.assert_array_equal(s["dq"], (0.7, -0.4))
    bare = step_info(M, kinematics(L1, L2, M, REF, None), REF, None, np.zeros(2), None, None)
    assert bare["clearance"] is None and "prior_signals" not in bare and "sensed" not in bare


def test_the_env_observation_is_built_from_the_sensed_state_and_the_phase_runs_over_the_episode():
    env = ConstrainedArmEnv("FreeMotion", duration=0.5)
    obs, info = env.reset(seed=0)
    q = info["q"]
    np.testing.assert_allclose(obs[OBS_SLICES["cos_sin_q"]], np.float32([math.cos(q[0]), math.sin(q[0]),
                                                                         math.cos(q[1]), math.sin(q[1])]), atol=1e-7)
    np.testing.assert_allclose(obs[OBS_SLICES["phase"]], [0.0, 1.0, 0.0], atol=1e-7)  # t = 0
    for _ in range(25):
        obs, *_, info = env.step(np.zeros(2))
    env.close()
    np.testing.assert_allclose(obs[OBS_SLICES["phase"]], [0.0, -1.0, 0.5], atol=1e-6)  # t = T/2: angle π
