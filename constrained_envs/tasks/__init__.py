"""The five constrained-motion tasks (SPEC §4), one module each."""

from __future__ import annotations

from typing import Any

from constrained_envs.registration import TASK_NAMES
from constrained_envs.tasks.base import ReferenceTable, Task
from constrained_envs.tasks.circle_constraint import CircleConstraintTask
from constrained_envs.tasks.config import TaskConfig
from constrained_envs.tasks.fine_motion import FineMotionTask
from constrained_envs.tasks.free_motion import FreeMotionTask
from constrained_envs.tasks.payload_tracking import PayloadTrackingTask
from constrained_envs.tasks.reward import REWARD_VARIANTS, ClippedReward, DenseReward, RewardInputs
from constrained_envs.tasks.wall_polish import WallPolishTask

TASKS: dict[str, type[Task]] = {
    cls.name: cls
    for cls in (WallPolishTask, CircleConstraintTask, FineMotionTask, FreeMotionTask, PayloadTrackingTask)
}
if tuple(TASKS) != TASK_NAMES:  # the IDs are registered from constrained_envs.registration's list
    raise RuntimeError(f"constrained_envs.registration.TASK_NAMES {TASK_NAMES} != the task classes {tuple(TASKS)}")


def make_task(name: str, **overrides: Any) -> Task:
    """Task ``name`` with its YAML values and keyword overrides (validated: ``ValueError`` naming the field)."""
    if not isinstance(name, str) or name not in TASKS:
        raise ValueError(f"unknown task {name!r}; known: {list(TASK_NAMES)}")
    return TASKS[name](**overrides)


__all__ = [
    "TASKS",
    "TASK_NAMES",
    "CircleConstraintTask",
    "FineMotionTask",
    "FreeMotionTask",
    "PayloadTrackingTask",
    "ReferenceTable",
    "REWARD_VARIANTS",
    "ClippedReward",
    "DenseReward",
    "RewardInputs",
    "Task",
    "TaskConfig",
    "WallPolishTask",
    "make_task",
]
