"""What the n-joint controllers share: diagonal gains of any length, the robot and constraint of a context.

A controller of :mod:`baselines.ndof` is written once against the robot seam
(:class:`~constrained_envs.robots.RobotModel`) and a joint-space view of the
task's constraint (:class:`JointConstraint`), for any n. It reads the
measurement's ``t, q, dq, normal_force`` and the reference's ``q, dq, ddq, x,
dx, ddx, f_d`` as arrays, so the planar arm's
:class:`~constrained_envs.interfaces.Measurement` (its ``q`` properties) and the
Panda's :class:`~constrained_envs.panda.context.JointMeasurement` both serve.

:func:`robot_of` gives the context's estimated arm (a Panda context carries
``robot``; a planar one its ``ArmParams`` ``model``, wrapped as
:class:`~constrained_envs.robots.PlanarRobot`); :func:`constraint_of` its
constraint (a :class:`~constrained_envs.robots.constraint.TaskPlane` as it is,
a planar :class:`~constrained_envs.model.constraints.Constraint` through
:class:`PlanarConstraint`). Gains (schemas in :mod:`baselines.ndof.gains`): a diagonal
gain is one number (for every entry) or a list of n (or p for an adaptation gain);
:func:`diagonal` expands it at reset and names the gain when its length does not fit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from constrained_envs.model.constraints import Constraint
from constrained_envs.robots.base import RobotModel
from constrained_envs.robots.constraint import TaskPlane
from constrained_envs.robots.planar import PlanarRobot


def diagonal(values: tuple[float, ...], size: int, what: str) -> np.ndarray:
    """``values`` as an array of ``size`` (one value broadcast); ``ValueError`` naming ``what`` otherwise."""
    if len(values) == 1:
        return np.full(size, values[0])
    if len(values) != size:
        raise ValueError(f"{what} needs 1 or {size} entries for this arm, got {len(values)}")
    return np.array(values)


def robot_of(context: Any) -> RobotModel:
    """The context's estimated arm behind the robot seam."""
    robot = getattr(context, "robot", None)
    return robot if robot is not None else PlanarRobot.from_params(context.model)


def initial_theta(gains: Any, robot: RobotModel) -> np.ndarray:
    """θ̂(t0): ``gains.initial_theta`` when given (length p), else the estimated arm's θ."""
    given = getattr(gains, "initial_theta", None)
    theta = robot.theta()
    if given is None:
        return theta
    if len(given) != len(theta):
        raise ValueError(f"initial_theta needs {len(theta)} entries for this arm, got {len(given)}")
    return np.array(given, dtype=float)


class PlanarConstraint:
    """A planar :class:`~constrained_envs.model.constraints.Constraint` with the joint-space interface of
    :class:`~constrained_envs.robots.constraint.TaskPlane` (``motion``, ``geometry``, ``dJ_phi``, ``Q``, ``dQ``)."""

    def __init__(self, constraint: Constraint) -> None:
        self.constraint = constraint
        self.dependent_joint = constraint.dependent_joint
        self.offset = constraint.offset

    def geometry(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, float]:
        c = self.constraint
        p = robot.tool_position(q)
        J = robot.tool_jacobian(q)
        dp = J @ dq
        n = c.gradient(p)
        J_phi = n @ J
        return c.surface_value(p) + c.offset, J_phi, float((c.hessian(p) @ dp) @ dp + n @ robot.tool_jdot_dq(q, dq))

    def motion(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """``(φ', J_φ, dJ_φ/dt)`` from one kinematic pass (as :meth:`TaskPlane.motion`)."""
        c = self.constraint
        p, J, dJ = robot.tool_motion(q, dq)
        n = c.gradient(p)
        return c.surface_value(p) + c.offset, n @ J, (c.hessian(p) @ (J @ dq)) @ J + n @ dJ

    def dJ_phi(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        c = self.constraint
        p = robot.tool_position(q)
        J = robot.tool_jacobian(q)
        return (c.hessian(p) @ (J @ dq)) @ J + c.gradient(p) @ robot.tool_jacobian_dot(q, dq)

    Q = TaskPlane.Q
    dQ = TaskPlane.dQ
    Q_times = TaskPlane.Q_times
    dQ_times = TaskPlane.dQ_times
    Q_terms = TaskPlane.Q_terms
    independent_joints = TaskPlane.independent_joints


def constraint_of(context: Any) -> TaskPlane | PlanarConstraint | None:
    """The context's constraint with the joint-space interface (``None`` without one)."""
    c = context.constraint
    if c is None or isinstance(c, TaskPlane):
        return c
    return PlanarConstraint(c)


__all__ = ["PlanarConstraint", "constraint_of", "diagonal", "initial_theta", "robot_of"]
