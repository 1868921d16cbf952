"""The task's reference and start checks, each case against a closed form: where a path nears a singularity
(the time and |sin q2| of the worst grid point, from the law of cosines), and the error of a start or a
reference that is not finite (every non-finite entry is caught, and the message names the fields)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from constrained_envs.tasks import make_task

WALL_START = "wall_x = 1.2, path_start_z = -0.35, start_offset_z = -0.2, elbow = 1, arm.l1 = 1.0, arm.l2 = 0.8"
WALL_PATH = ("wall_x = 1.2, path_start_z = -0.35, path_speed = 0.25, duration = 6.0, elbow = 1, arm.l1 = 1.0, "
             "arm.l2 = 0.8")


def test_the_singularity_is_reported_where_the_path_comes_closest_not_at_its_start():
    # the tool rises along x = 1.799 from z = -0.01 to +0.05: its radius, hence the elbow's straightness,
    # is largest at the end, t = 6 s, where the law of cosines gives |sin q2|
    with pytest.raises(ValueError) as info:
        make_task("WallPolish", wall_x=1.799, path_start_z=-0.01, path_speed=0.01, start_offset_z=0.0)
    r2 = 1.799 ** 2 + 0.05 ** 2
    s2 = math.sqrt(1.0 - ((r2 - 1.0 - 0.64) / (2 * 1.0 * 0.8)) ** 2)
    assert str(info.value).startswith(
        f"WallPolish: reference passes near the elbow singularity at t = 6.00 s (|sin q2| = {s2:.3f}); ")


def test_a_singular_dependent_joint_is_reported_where_link_two_is_horizontal():
    # on the wall x = wall_x, dφ/dq2 = −l2 sin(q1 + q2): zero where link 2 lies horizontal; with elbow −1
    # the path crosses that pose, and the error names the grid time closest to it
    task = make_task("WallPolish", elbow=1)
    config = task.config.model_dump()
    t = np.linspace(0.0, config["duration"], 401)
    with pytest.raises(ValueError) as info:
        make_task("WallPolish", elbow=-1)
    z = config["path_start_z"] + config["path_speed"] * t
    x = np.full_like(z, config["wall_x"])
    l1, l2 = 1.0, 0.8
    c2 = (x ** 2 + z ** 2 - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
    q2 = -np.arccos(np.clip(c2, -1.0, 1.0))                      # elbow −1
    q1 = np.arctan2(z, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    k = int(np.argmin(np.abs(np.sin(q1 + q2))))
    assert k > 0 and str(info.value).startswith(
        f"WallPolish: dependent joint q2 is singular on the path at t = {t[k]:.2f} s; choose the other")


@pytest.mark.parametrize("bad", ["q0", "dq0"])
def test_a_start_with_one_non_finite_entry_is_refused_naming_the_start_fields(monkeypatch, bad):
    task = make_task("WallPolish")
    q0, dq0 = task.initial_state()
    if bad == "q0":
        q0 = np.array([q0[0], np.nan])
    else:
        dq0 = np.array([0.0, np.inf])
    monkeypatch.setattr(task, "initial_state", lambda: (q0, dq0))
    with pytest.raises(ValueError) as info:
        task.check_reference()
    assert str(info.value) == f"WallPolish: the start state is not finite; it is set by {WALL_START}"


def test_a_reference_that_is_not_finite_is_refused_naming_the_path_fields(monkeypatch):
    task = make_task("WallPolish")
    table = task.reference_table
    def with_a_nan(t):
        ref = table(t)
        ddq = ref.ddq.copy()
        ddq[len(t) // 2, 1] = np.nan
        return dataclasses.replace(ref, ddq=ddq)
    monkeypatch.setattr(task, "reference_table", with_a_nan)
    with pytest.raises(ValueError) as info:
        task.checked_reference_table(np.linspace(0.0, 6.0, 11))
    assert str(info.value) == f"WallPolish: the reference is not finite; it is set by {WALL_PATH}"
