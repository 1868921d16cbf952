"""Arms behind one seam (:class:`RobotModel`): the planar 2-link arm and URDF arms (the Franka Panda).

:mod:`~constrained_envs.robots.base` (the protocol), :mod:`~constrained_envs.robots.planar`,
:mod:`~constrained_envs.robots.constraint` (a task-space plane in joint space) and
:mod:`~constrained_envs.robots.description` (a robot YAML and the URDF it writes) import numpy,
yaml and pydantic only; :mod:`~constrained_envs.robots.pinocchio_robot` needs pinocchio (the
``panda`` extra) and is imported only by the Panda's code, never by this package's import.
"""

from constrained_envs.robots.base import RobotModel, inverse_dynamics
from constrained_envs.robots.planar import PlanarRobot

__all__ = ["PlanarRobot", "RobotModel", "inverse_dynamics"]
