"""Gymnasium environments of a planar 2-link arm in constrained motion (PyBullet).

Importing the package registers one ID per task::

    import gymnasium as gym
    import constrained_envs  # noqa: F401
    env = gym.make("constrained_envs/WallPolish-v0")

``ENV_IDS`` lists them. The env ends an episode itself after the task's
duration (``env.unwrapped.max_steps`` env steps), so the IDs register no
``max_episode_steps`` and registering builds no task.
"""

from __future__ import annotations

import gymnasium as gym

from constrained_envs.tasks import TASK_NAMES

ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in TASK_NAMES)


def _register_all() -> None:
    for name, env_id in zip(TASK_NAMES, ENV_IDS):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="constrained_envs.env:ConstrainedArmEnv", kwargs={"task": name})


_register_all()

__all__ = ["ENV_IDS"]
