"""Arms behind one seam (:class:`RobotModel`): the planar 2-link arm and URDF arms (the Franka Panda).

:mod:`~constrained_envs.robots.base` (the protocol) and
:mod:`~constrained_envs.robots.planar` import numpy only;
:mod:`~constrained_envs.robots.pinocchio_robot` and
:mod:`~constrained_envs.robots.panda` need pinocchio (the ``panda`` extra)
and are imported only by the Panda's code, never by this package's import.
"""

from constrained_envs.robots.base import RobotModel, inverse_dynamics
from constrained_envs.robots.planar import PlanarRobot

__all__ = ["PlanarRobot", "RobotModel", "inverse_dynamics"]
