"""Gymnasium environments of a planar 2-link arm in constrained motion (PyBullet).

Importing the package registers one ID per task::

    import gymnasium as gym
    import constrained_envs  # noqa: F401
    env = gym.make("constrained_envs/WallPolish-v0")

``ENV_IDS`` lists them; ``max_episode_steps`` is each task's default duration
at the default ``control_hz`` of 100 Hz.
"""

from __future__ import annotations

import gymnasium as gym

from constrained_envs.env_options import DEFAULT_CONTROL_HZ
from constrained_envs.tasks import TASK_NAMES, make_task

ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in TASK_NAMES)


def _register_all() -> None:
    for name, env_id in zip(TASK_NAMES, ENV_IDS):
        if env_id in gym.registry:
            continue
        steps = int(round(make_task(name).config.duration * DEFAULT_CONTROL_HZ))
        gym.register(
            id=env_id,
            entry_point="constrained_envs.env:ConstrainedArmEnv",
            max_episode_steps=steps,
            kwargs={"task": name},
        )


_register_all()

__all__ = ["ENV_IDS"]
