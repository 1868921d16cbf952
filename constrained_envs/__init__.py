"""Gymnasium environments of a planar 2-link arm in constrained motion (PyBullet).

Importing the package registers one ID per task::

    import gymnasium as gym
    import constrained_envs  # noqa: F401
    env = gym.make("constrained_envs/WallPolish-v0")

``ENV_IDS`` lists the planar arm's; ``PANDA_ENV_IDS`` the 7-joint Panda's
(:mod:`constrained_envs.panda`, which needs the ``panda`` extra). The env ends an episode itself after the task's
duration (``env.unwrapped.max_steps`` env steps), so the IDs register no
``max_episode_steps`` and registering builds no task. Importing the package
imports neither gymnasium nor pybullet (:mod:`constrained_envs.registration`
registers the IDs when gymnasium is imported), so ``constrained_envs.model``
and the controllers need numpy alone; pybullet loads when an env or a
simulation is made.
"""

from __future__ import annotations

from constrained_envs.registration import ENV_IDS, PANDA_ENV_IDS, PANDA_TASK_NAMES, register_on_import

register_on_import()

__all__ = ["ENV_IDS", "PANDA_ENV_IDS", "PANDA_TASK_NAMES"]
