"""Gymnasium environments of a planar 2-link arm in constrained motion (PyBullet).

Importing the package registers one ID per task::

    import gymnasium as gym
    import constrained_envs  # noqa: F401
    env = gym.make("constrained_envs/WallPolish-v0")

``ENV_IDS`` lists the planar arm's; ``PANDA_ENV_IDS`` the 7-joint Panda's
(:mod:`constrained_envs.panda`, which needs the ``panda`` extra). The env ends an episode itself after the task's
duration (``env.unwrapped.max_steps`` env steps), so the IDs register no
``max_episode_steps`` and registering builds no task.
"""

from __future__ import annotations

import gymnasium as gym

from constrained_envs.tasks import TASK_NAMES

ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in TASK_NAMES)
#: The 7-joint Franka Panda tasks (constrained_envs.panda; need the ``panda`` extra: pinocchio, pink).
PANDA_TASK_NAMES = ("PandaWallPolish", "PandaFineMotion", "PandaFreeMotion")
PANDA_ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in PANDA_TASK_NAMES)


def _register_all() -> None:
    for name, env_id in zip(TASK_NAMES, ENV_IDS):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="constrained_envs.env:ConstrainedArmEnv", kwargs={"task": name})
    for name, env_id in zip(PANDA_TASK_NAMES, PANDA_ENV_IDS):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="constrained_envs.panda.env:PandaEnv", kwargs={"task": name})


_register_all()

__all__ = ["ENV_IDS", "PANDA_ENV_IDS", "PANDA_TASK_NAMES"]
