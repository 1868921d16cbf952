"""Early terminations at their boundaries (the task's limits from its YAML), and one list of them."""

from __future__ import annotations

import pytest

from constrained_envs import env as env_module
from constrained_envs.tasks import make_task
from constrained_envs.terminations import TERMINATIONS


def test_one_list_of_early_terminations():
    """The env ends episodes with the one list; the study scores every one of them (and anything but the
    time limit, e.g. the Panda's joint_limit) as a failure, so it keeps no copy of the list."""
    from agents.experiments.study.scoring import SURVIVED, is_failure

    assert env_module.TERMINATIONS is TERMINATIONS
    assert TERMINATIONS == ("collision", "force_limit", "unstable", "workspace")
    assert all(is_failure(t) for t in (*TERMINATIONS, "joint_limit")) and not is_failure(SURVIVED)


@pytest.mark.parametrize("task_name", ["WallPolish", "FineMotion"])
def test_each_limit_is_inclusive_and_the_first_reason_wins(task_name):
    task = make_task(task_name)
    c = task.config
    ok = dict(max_joint_speed=c.max_joint_velocity, collision_steps=0, normal_force=c.force_limit,
              tracking_error=c.max_tracking_error)
    assert task.termination(**ok) is None  # exactly on every limit: still running
    eps = 1e-9
    cases = {"unstable": {"max_joint_speed": c.max_joint_velocity + eps},
             "force_limit": {"normal_force": c.force_limit + eps},
             "workspace": {"tracking_error": c.max_tracking_error + eps}}
    for reason, change in cases.items():
        assert task.termination(**{**ok, **change}) == reason
    collided = task.termination(**{**ok, "collision_steps": 1})
    assert collided == ("collision" if task.terminates_on_collision else None)
    everything = {**ok, "max_joint_speed": 1e9, "collision_steps": 1, "normal_force": 1e9, "tracking_error": 1e9}
    assert task.termination(**everything) == "unstable"  # order: unstable, collision, force, workspace
    assert task.termination(**{**everything, "max_joint_speed": 0.0}) == (
        "collision" if task.terminates_on_collision else "force_limit")
    assert task.termination(**{**everything, "max_joint_speed": 0.0, "collision_steps": 0}) == "force_limit"
    assert {r for r in cases} | ({"collision"} if task.terminates_on_collision else set()) <= set(TERMINATIONS)
