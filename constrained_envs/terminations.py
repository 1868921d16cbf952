"""The reasons an episode ends early, in one list: the env reports them, the statistics score them.

``info["termination"]`` of :class:`~constrained_envs.env.ConstrainedArmEnv`
is one of :data:`TERMINATIONS` when an episode ends before its time limit
(``None`` while it runs or when it is truncated): ``collision`` (the tool hit
a surface it must not touch), ``force_limit`` (the env-step-averaged normal
force above the task's limit), ``unstable`` (a joint faster than the task's
``max_joint_velocity``, or a non-finite state), ``workspace`` (the tool
farther than ``max_tracking_error`` from its reference). Anything that
counts early terminations imports this tuple instead of copying it.
"""

from __future__ import annotations

TERMINATIONS = ("collision", "force_limit", "unstable", "workspace")

__all__ = ["TERMINATIONS"]
