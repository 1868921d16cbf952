"""The tasks' reference tables against independent oracles: finite differences of the table itself (each
rate is the derivative of the quantity above it), the forward kinematics of its joint path, and the
task YAML's own numbers (read here with PyYAML, not through the task classes)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from constrained_envs.model.planar import tool_point
from constrained_envs.tasks import TASK_NAMES, make_task

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "tasks"
#: Finite-difference step (s): central differences are accurate to O(h²) ≈ 1e-10 of the rates here.
H = 1e-5
VARIANTS = [(name, {}) for name in TASK_NAMES] + [
    ("PayloadTracking", {"reference": "sum_of_sines"}), ("PayloadTracking", {"reference": "line"}),
    # values other than the YAML's 0 and 1, where a wrong sign or power would cancel
    ("FreeMotion", {"frequency": [2.0, 0.5], "amplitude": [0.7, 1.3], "offset": [0.2, -0.1]}),
    ("PayloadTracking", {"q_start_deg": [10.0, -20.0]}),
    ("FineMotion", {"elbow": -1})]


def _yaml(task: str) -> dict:
    return yaml.safe_load((CONFIGS / f"{task}.yaml").read_text())


def _fd(task, t: np.ndarray, field: str) -> np.ndarray:
    """Central difference in time of ``field`` of the reference table."""
    return (getattr(task.reference_table(t + H), field) - getattr(task.reference_table(t - H), field)) / (2 * H)


@pytest.mark.parametrize("name, overrides", VARIANTS)
def test_every_rate_is_the_derivative_of_its_quantity(name, overrides):
    task = make_task(name, **overrides)
    t = np.linspace(0.05, task.config.duration - 0.05, 22)  # no point on a profile's knot (move end: jerk jumps)
    ref = task.reference_table(t)
    for value, rate in (("q", "dq"), ("dq", "ddq"), ("x", "dx"), ("dx", "ddx")):
        got = getattr(ref, rate)
        scale = 1.0 + np.abs(got).max()
        np.testing.assert_allclose(got, _fd(task, t, value), rtol=0, atol=1e-6 * scale, err_msg=f"{name} {rate}")
    arm = task.arm
    fk = np.array([tool_point(arm.l1, arm.l2, *q) for q in ref.q])
    np.testing.assert_allclose(ref.x, fk, rtol=0, atol=1e-12)  # the joint path is the task path


def test_wall_polish_references_are_the_yaml_ones():
    c = _yaml("WallPolish")
    task = make_task("WallPolish")
    t = np.array([0.0, 0.5, math.pi / 2, 2.0, 5.5])
    ref = task.reference_table(t)
    np.testing.assert_allclose(ref.f_d, c["force_mean"] + c["force_amplitude"] * np.sin(c["force_frequency"] * t),
                               rtol=0, atol=1e-12)  # λ_d = 20 + 5 sin t (seed 001 §6)
    np.testing.assert_allclose(ref.x[:, 0], c["wall_x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.x[:, 1], c["path_start_z"] + c["path_speed"] * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.dx, np.tile([0.0, c["path_speed"]], (len(t), 1)), rtol=0, atol=1e-12)
    assert np.all(ref.q[:, 1] > 0) == (c["elbow"] == 1)
    q0, dq0 = task.initial_state()
    p0 = tool_point(task.arm.l1, task.arm.l2, *q0)
    assert p0[1] == pytest.approx(c["path_start_z"] + c["start_offset_z"], abs=1e-12) and np.all(dq0 == 0)


def test_circle_and_fine_motion_references_are_the_yaml_ones():
    c = _yaml("CircleConstraint")
    task = make_task("CircleConstraint")
    t = np.linspace(0.0, 5.0, 11)
    ref = task.reference_table(t)
    amp, w = math.radians(c["amplitude_deg"]), c["frequency"]
    np.testing.assert_allclose(ref.q[:, 0], math.radians(c["q1_start_deg"]) + amp * (1 - np.cos(w * t)), atol=1e-12)
    np.testing.assert_allclose(ref.q[:, 1], math.radians(c["q2_deg"]), atol=1e-12)
    np.testing.assert_allclose(ref.f_d, c["desired_force"], atol=1e-12)
    l1, l2 = c["arm"]["l1"], c["arm"]["l2"]
    radius = math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * math.cos(math.radians(c["q2_deg"])))
    np.testing.assert_allclose(np.linalg.norm(ref.x, axis=1), radius, atol=1e-12)  # on the circle
    f = _yaml("FineMotion")
    ref = make_task("FineMotion").reference_table(t[:5] / 2.5)
    np.testing.assert_allclose(ref.x[:, 0], f["mirror_x"] - f["growth_offset"], atol=1e-12)  # on the growth surface
    np.testing.assert_allclose(ref.x[:, 1], f["path_start_z"] + f["path_speed"] * t[:5] / 2.5, atol=1e-12)
    np.testing.assert_allclose(ref.f_d, 0.0, atol=0)


def test_free_motion_and_payload_references_are_the_yaml_ones():
    c = _yaml("FreeMotion")
    t = np.linspace(0.0, 10.0, 9)
    ref = make_task("FreeMotion").reference_table(t)
    for j in range(2):
        expected = c["offset"][j] + c["amplitude"][j] * np.sin(c["frequency"][j] * t + c["phase"][j])
        np.testing.assert_allclose(ref.q[:, j], expected, atol=1e-12)  # q_d = (cos t, sin t)
    p = _yaml("PayloadTracking")
    task = make_task("PayloadTracking")
    ref = task.reference_table(np.array([0.0, p["move_time"], p["duration"]]))
    np.testing.assert_allclose(ref.q[0], np.radians(p["q_start_deg"]), atol=1e-12)
    np.testing.assert_allclose(ref.q[1:], np.tile(np.radians(p["q_goal_deg"]), (2, 1)), atol=1e-12)
    np.testing.assert_allclose(ref.dq[1:], 0.0, atol=1e-12)  # at rest at the goal
    line = make_task("PayloadTracking", reference="line").reference_table(np.array([0.0, p["move_time"]]))
    np.testing.assert_allclose(line.x, [p["line_start"], p["line_goal"]], atol=1e-12)


@pytest.mark.parametrize("name", ["FineMotion"])
def test_the_elbow_chooses_the_branch_of_the_start_and_the_path(name):
    for elbow in (1, -1):
        task = make_task(name, elbow=elbow)
        q0, _ = task.initial_state()
        ref = task.reference_table(np.linspace(0.0, task.config.duration, 5))
        assert np.sign(q0[1]) == elbow and np.all(np.sign(ref.q[:, 1]) == elbow)


def test_a_point_to_point_move_goes_from_its_start_to_its_goal():
    task = make_task("PayloadTracking", q_start_deg=[10.0, -20.0])
    ref = task.reference_table(np.array([0.0, task.config.move_time, task.config.duration]))
    np.testing.assert_allclose(ref.q[0], np.radians([10.0, -20.0]), atol=1e-15)
    np.testing.assert_allclose(ref.q[1:], np.tile(np.radians(_yaml("PayloadTracking")["q_goal_deg"]), (2, 1)),
                               atol=1e-12)
    np.testing.assert_allclose(task.initial_state()[0], np.radians([10.0, -20.0]), atol=1e-15)


def test_an_unknown_task_is_refused_with_the_known_ones():
    for bad in ("Nope", 5, None):
        with pytest.raises(ValueError) as info:
            make_task(bad)
        assert str(info.value) == f"unknown task {bad!r}; known: {list(TASK_NAMES)}"


def test_the_other_elbow_of_wall_polish_is_refused_naming_it():
    with pytest.raises(ValueError, match=r"WallPolish: dependent joint q2 is singular on the path .*elbow = -1"):
        make_task("WallPolish", elbow=-1)
