"""Bad model input is a clear error naming the field and the value, at the boundaries of what is allowed;
the inverse kinematics, single and batched, on random arms (hypothesis) and at its workspace limits."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from spec_arm import SPEC_ARM

from constrained_envs.model import CircleConstraint, PlaneConstraint, inverse_kinematics, tool_position
from constrained_envs.model.kinematics import joint_reference_batch
from constrained_envs.model.planar import constraint_geometry


@pytest.mark.parametrize("field, value, message", [
    ("m1", math.nan, "ArmParams.m1 must be a finite number, got nan"),
    ("I2", math.inf, "ArmParams.I2 must be a finite number, got inf"),
    ("l1", True, "ArmParams.l1 must be a finite number, got True"),
    ("g", "9.81", "ArmParams.g must be a finite number, got '9.81'"),
    ("l2", 0.0, "ArmParams.l2 must be > 0, got 0.0"),
    ("m2", -1.0, "ArmParams.m2 must be > 0, got -1.0"),
    ("b1", -0.5, "ArmParams.b1 must be >= 0, got -0.5"),
    ("lc2", -0.1, "ArmParams.lc2 must be >= 0, got -0.1"),
])
def test_arm_parameters_are_checked(field, value, message):
    with pytest.raises(ValueError) as info:
        replace(SPEC_ARM, **{field: value})
    assert str(info.value) == message
    replace(SPEC_ARM, b1=0.0, I1=0.0, g=0.0)  # zero is allowed where >= 0 is asked


def test_model_error_fractions_are_checked():
    assert SPEC_ARM.with_error({"m2": -0.5}).m2 == pytest.approx(0.5 * SPEC_ARM.m2)
    assert SPEC_ARM.with_error({"m2": -0.999}).m2 > 0
    for bad, shown in ((-1.0, "-1.0"), (-1.5, "-1.5"), (math.nan, "nan"), (math.inf, "inf"), (True, "True")):
        with pytest.raises(ValueError) as info:
            SPEC_ARM.with_error({"m2": bad})
        assert str(info.value) == f"parameter error for m2 must be a finite fraction > -1, got {shown}"
    with pytest.raises(ValueError, match=r"unknown parameter-error field\(s\) \['l1'\]; allowed: \['m1'"):
        SPEC_ARM.with_error({"l1": 0.1})


def test_constraints_are_checked():
    with pytest.raises(ValueError, match="dependent_joint must be 0 or 1, got 2"):
        PlaneConstraint(dependent_joint=2, offset=0.0, normal=(1.0, 0.0), distance=1.0)
    for bad in (math.nan, -0.001):
        with pytest.raises(ValueError) as info:
            PlaneConstraint(dependent_joint=1, offset=bad, normal=(1.0, 0.0), distance=1.0)
        assert str(info.value) == f"offset (growth distance δ) must be finite and >= 0, got {bad}"
    with pytest.raises(ValueError, match=r"PlaneConstraint.normal must be a unit vector, got \(1.0, 0.1\)"):
        PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.1), distance=1.0)
    with pytest.raises(ValueError, match="must be a unit vector"):
        PlaneConstraint(dependent_joint=1, offset=0.0, normal=(math.nan, 0.0), distance=1.0)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError) as info:
            CircleConstraint(dependent_joint=1, offset=0.0, radius=bad)
        assert str(info.value) == f"CircleConstraint.radius must be > 0, got {bad}"


def test_a_singular_dependent_joint_is_named():
    wall = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.0), distance=1.2)
    q = np.array([0.0, 0.0])  # stretched along x: J_phi = (0, 0) against the wall's normal x
    with pytest.raises(ValueError) as info:
        wall.Q(SPEC_ARM, q)
    assert str(info.value) == ("dependent joint q2 is singular here (J_phi[1] = 0); choose the other dependent "
                               "joint")
    with pytest.raises(ValueError, match="dependent joint q2 is singular"):
        constraint_geometry(wall, SPEC_ARM.l1, SPEC_ARM.l2, 0.0, 0.0, 0.0, 0.0)


ARMS = st.builds(lambda l1, l2: replace(SPEC_ARM, l1=l1, l2=l2, lc1=l1 / 2, lc2=l2 / 2),
                 st.floats(0.3, 2.0), st.floats(0.3, 2.0))


@settings(max_examples=100, deadline=None, derandomize=True)
@given(ARMS, st.floats(-3.0, 3.0), st.floats(0.05, 3.0), st.sampled_from([1, -1]))
def test_inverse_kinematics_inverts_the_forward_kinematics_on_any_arm(arm, q1, q2_abs, elbow):
    q = np.array([q1, elbow * q2_abs])
    p = tool_position(arm, q)
    back = inverse_kinematics(arm, p, elbow)
    np.testing.assert_allclose(tool_position(arm, back), p, atol=1e-9)
    assert np.sign(back[1]) == elbow and abs(abs(back[1]) - q2_abs) < 1e-6
    assert abs(math.remainder(back[0] - q1, 2 * math.pi)) < 1e-6
    if q2_abs < math.pi - 0.01:  # away from the folded singularity
        qb, dqb, ddqb = joint_reference_batch(arm, p[None], np.zeros((1, 2)), np.zeros((1, 2)), elbow)
        np.testing.assert_allclose(qb[0], back, atol=1e-9)


def test_points_outside_the_annulus_are_refused_with_their_radius():
    arm = replace(SPEC_ARM, l1=1.2, l2=0.5)  # reach [0.7, 1.7] m
    for p, radius in ((np.array([1.71, 0.0]), "1.7100"), (np.array([0.0, 0.69]), "0.6900")):
        with pytest.raises(ValueError) as info:
            inverse_kinematics(arm, p)
        assert str(info.value) == (f"point {p} at radius {radius} m is outside the workspace [0.7000, 1.7000] m")
        with pytest.raises(ValueError, match=f"at radius {radius} m is outside the workspace"):
            joint_reference_batch(arm, np.stack([np.array([1.0, 0.5]), p]), np.zeros((2, 2)), np.zeros((2, 2)), 1)
    with pytest.raises(ValueError, match="elbow must be"):
        inverse_kinematics(arm, np.array([1.0, 0.5]), elbow=0)
    # inside, near either edge: reachable
    inverse_kinematics(arm, np.array([1.69, 0.0]))
    inverse_kinematics(arm, np.array([0.0, 0.71]))


def test_a_singular_batch_point_is_named():
    arm = replace(SPEC_ARM, l1=1.2, l2=0.5)
    almost = tool_position(arm, np.array([0.3, 5e-4]))  # sin q2 = 5e-4 < 1e-3
    fine = tool_position(arm, np.array([0.3, 0.5]))
    with pytest.raises(ValueError, match=r"is at a kinematic singularity \(sin q2 = 0.0005\)"):
        joint_reference_batch(arm, np.stack([fine, almost]), np.zeros((2, 2)), np.zeros((2, 2)), 1)
    ok = tool_position(arm, np.array([0.3, 2e-3]))  # sin q2 = 2e-3: allowed
    joint_reference_batch(arm, np.stack([fine, ok]), np.zeros((2, 2)), np.zeros((2, 2)), 1)
