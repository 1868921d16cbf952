"""The arm of SPEC §4.1 for tests, read from its one place: ``configs/tasks/WallPolish.yaml``."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from constrained_envs.model.params import ArmParams
from constrained_envs.tasks import make_task

#: The WallPolish task's true arm (SPEC §4.1: l = (1, 0.8) m, m = (10, 7) kg, no joint friction, g = 9.81).
SPEC_ARM: ArmParams = make_task("WallPolish").arm


def spec_arm(**changes: Any) -> ArmParams:
    """:data:`SPEC_ARM` with some parameters changed (validated like every ArmParams)."""
    return replace(SPEC_ARM, **changes)
