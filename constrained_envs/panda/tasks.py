"""The Panda tasks in 3-D: the papers' experiments on a 7-joint arm (SPEC §4 in n joints).

* ``PandaWallPolish`` (seed 001 in 3-D): press on a vertical plane with
  ``f_d(t)`` while tracking a 2-D path on it, starting on the plane behind the
  reference along z.
* ``PandaFineMotion`` (seed 000): glide ``clearance`` (1 mm) in front of a
  plane (a mirror) along a path without touching it; the controllers'
  constraint is the growth plane δ in front of the mirror.
* ``PandaFreeMotion`` (seeds 002, 004): track a joint-space reference from a
  wrong start under viscous joint friction, optionally with a payload on the
  tool unknown to the controllers.

Redundancy: the tool position fixes 3 of the 7 joint coordinates; each task's
``posture`` (rad) is the posture reference that fixes the other 4 (elbow and
hand orientation), in the null space of the tool Jacobian
(:func:`~constrained_envs.panda.reference.path_ik`). Joint references are
computed once per task configuration by inverse kinematics (pink for the
start poses, closed-loop differential IK along the path), never inside the
physics step; the table's rows are every millisecond and
:meth:`PandaTask.reference_table` interpolates between them linearly.
Frames: the robot's base frame (m), gravity along −z.
"""

from __future__ import annotations

import json
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from constrained_envs.panda.config import (
    PandaFineMotionConfig,
    PandaFreeMotionConfig,
    PandaSurfaceConfig,
    PandaTaskConfig,
    PandaWallPolishConfig,
)
from constrained_envs.panda.context import PandaContext
from constrained_envs.panda.reference import path_ik, pose_ik, task_space_rows
from constrained_envs.robots.constraint import TaskPlane
from constrained_envs.robots.description import RobotDescription, load_description
from constrained_envs.robots.pinocchio_robot import PinocchioRobot, scaled_theta
from constrained_envs.tasks.base import START_PENETRATION, ReferenceTable, Task
from constrained_envs.tasks.config import load_config

#: Step (s) of the reference tables.
REFERENCE_DT = 1e-3


class PandaTask:
    """One Panda experiment (module docstring); subclasses set ``name``, ``Config`` and the reference."""

    name: ClassVar[str]
    Config: ClassVar[type[PandaTaskConfig]]
    contact_desired: ClassVar[bool] = False
    terminates_on_collision = True

    def __init__(self, **overrides: Any) -> None:
        self.config = load_config(self.name, self.Config, overrides)
        self.description: RobotDescription = load_description(self.config.robot)
        nominal = PinocchioRobot.from_description(self.description)
        theta = nominal.theta()
        n = nominal.n
        theta[10 * n:] = self.config.friction
        self.robot = nominal.with_theta(theta)
        #: The controllers' relative errors of θ by kind (:func:`scaled_theta`'s keywords): the task's
        #: ``model_error`` scales every body's ten parameters (mass and inertia, centres kept).
        self.model_error = {"mass": self.config.model_error.bodies, "com": 0.0,
                            "inertia": self.config.model_error.bodies, "friction": self.config.model_error.friction}
        self.estimated_robot = self.robot.with_theta(scaled_theta(theta, **self.model_error))
        self.torque_limit = np.array(self.config.torque_limit)
        self.lower = np.array(self.description.limits.position_lower)
        self.upper = np.array(self.description.limits.position_upper)
        self._table, self._start = _reference(type(self), self.config)

    # --- what the env and the controllers read ------------------------------------------
    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def surface(self) -> TaskPlane | None:
        """The real surface the simulator builds (offset 0), or ``None``."""
        return None

    @property
    def controller_constraint(self) -> TaskPlane | None:
        """The constraint a controller is given (the growth plane for fine motion)."""
        return self.surface

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Start joint angles (rad) and velocities (rad/s)."""
        return self._start[0].copy(), self._start[1].copy()

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        """The reference at the times ``t`` (s): the table's rows, linear in between (held after the end)."""
        table = self._table
        k = np.clip(np.asarray(t, dtype=float) / REFERENCE_DT, 0.0, len(table.t) - 1.0)
        lo = np.floor(k).astype(int)
        hi = np.minimum(lo + 1, len(table.t) - 1)
        w = (k - lo)[:, None]

        def at(a: np.ndarray) -> np.ndarray:
            a2 = a if a.ndim == 2 else a[:, None]
            out = a2[lo] * (1.0 - w) + a2[hi] * w
            return out if a.ndim == 2 else out[:, 0]

        return ReferenceTable(np.asarray(t, dtype=float).copy(), *(at(getattr(table, f)) for f in
                                                                  ("q", "dq", "ddq", "x", "dx", "ddx", "f_d")))

    def tool_positions(self, q: np.ndarray) -> np.ndarray:
        """Tool-centre positions (N×3, m) of rows of joint angles."""
        return np.array([self.robot.tool_position(row) for row in q])

    def context(self, dt: float, robot: PinocchioRobot | None = None) -> PandaContext:
        """What a controller is given for one episode at period ``dt`` (s)."""
        return PandaContext(task=self.name, robot=self.estimated_robot if robot is None else robot,
                            constraint=self.controller_constraint, dt=dt, torque_limit=self.torque_limit.copy())

    def termination(self, max_joint_speed: float, collision_steps: int, normal_force: float,
                    tracking_error: float, joint_limit: bool) -> str | None:
        """As the planar tasks' (:meth:`Task.termination`), after ``"joint_limit"``: a joint left the
        robot's position limits during the env step."""
        if joint_limit:
            return "joint_limit"
        return Task.termination(self, max_joint_speed, collision_steps, normal_force, tracking_error)

    # the planar tasks' reward (both variants), surface error and worst step cost, on this task's config
    reward_terms = Task.reward_terms
    surface_error = Task.surface_error
    _dense_worst = Task._dense_worst

    # --- what subclasses define --------------------------------------------------------------
    @classmethod
    def build(cls, config: PandaTaskConfig, robot: PinocchioRobot
              ) -> tuple[ReferenceTable, tuple[np.ndarray, np.ndarray]]:
        """The reference table on the grid of :data:`REFERENCE_DT` and the start state."""
        raise NotImplementedError


_REFERENCES: dict[tuple[str, str], tuple[ReferenceTable, tuple[np.ndarray, np.ndarray]]] = {}


def _reference(cls: type[PandaTask], config: PandaTaskConfig) -> tuple[ReferenceTable, tuple[np.ndarray, np.ndarray]]:
    """The table and start state of a configuration, computed once per process (the IK takes ~0.1–0.4 s)."""
    key = (cls.name, json.dumps(config.model_dump(), sort_keys=True, default=list))
    if key not in _REFERENCES:
        robot = PinocchioRobot.from_description(load_description(config.robot))
        table, (q0, dq0) = cls.build(config, robot)
        for a in (q0, dq0):
            a.flags.writeable = False
        if len(_REFERENCES) >= 32:
            _REFERENCES.pop(next(iter(_REFERENCES)))
        _REFERENCES[key] = table, (q0, dq0)
    return _REFERENCES[key]


class _SurfaceTask(PandaTask):
    """A task on a vertical plane (:class:`PandaSurfaceConfig`); the reference lies :meth:`offset_of` m in
    front of it (0: on it)."""

    @cached_property
    def surface(self) -> TaskPlane:
        """The real plane (built once: a task's configuration is fixed)."""
        c = self.config
        return TaskPlane(tuple(c.normal), c.distance, 0.0, c.dependent_joint)

    @classmethod
    def plane_path(cls, config: PandaSurfaceConfig, t: np.ndarray, offset: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``p_d, dp_d`` (N×3) of the path on the plane ``offset`` m in front of it, and the unit e_z."""
        n = np.array(config.normal)
        u = np.cross((0.0, 0.0, 1.0), n)
        ez = np.array([0.0, 0.0, 1.0])
        path = config.path
        s, c = np.sin(path.frequency * t), np.cos(path.frequency * t)
        p = ((config.distance - offset) * n)[None, :] + (path.y0 + path.amplitude * s)[:, None] * u \
            + (path.z0 + path.speed * t)[:, None] * ez
        dp = (path.amplitude * path.frequency * c)[:, None] * u + np.full((len(t), 1), path.speed) * ez
        return p, dp, ez

    @classmethod
    def force_profile(cls, config: PandaSurfaceConfig, t: np.ndarray) -> np.ndarray:
        """The desired normal force ``f_d(t)`` (N): none on a surface the tool must not touch."""
        return np.zeros_like(t)

    @classmethod
    def build(cls, config, robot):
        t = np.arange(int(round(config.duration / REFERENCE_DT)) + 1) * REFERENCE_DT
        offset = cls.offset_of(config)
        p, dp, ez = cls.plane_path(config, t, offset)
        posture = np.array(config.posture)
        q_path0 = pose_ik(robot, p[0], posture)
        q, dq, ddq = path_ik(robot, REFERENCE_DT, p, dp, q_path0, posture)
        x, dx, ddx = task_space_rows(robot, q, dq, ddq)
        f_d = cls.force_profile(config, t)
        n = np.array(config.normal)
        inside = START_PENETRATION if cls.contact_desired else 0.0
        q0 = pose_ik(robot, p[0] + config.start_offset_z * ez + inside * n, q_path0)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, f_d), (q0, np.zeros(robot.n))

    @classmethod
    def offset_of(cls, config) -> float:
        """Distance (m) of the reference plane in front of the real one."""
        return 0.0


class PandaWallPolish(_SurfaceTask):
    """Press with ``f_d(t)`` on a vertical plane while tracking a path on it (seed 001 in 3-D)."""

    name = "PandaWallPolish"
    Config = PandaWallPolishConfig
    contact_desired = True

    @classmethod
    def force_profile(cls, config, t):
        return config.force_mean + config.force_amplitude * np.sin(config.force_frequency * t)


class PandaFineMotion(_SurfaceTask):
    """Glide ``clearance`` in front of a mirror along a path without touching it (seed 000 in 3-D)."""

    name = "PandaFineMotion"
    Config = PandaFineMotionConfig

    @cached_property
    def controller_constraint(self) -> TaskPlane:
        """The growth plane δ in front of the mirror (built once)."""
        c = self.config
        return TaskPlane(tuple(c.normal), c.distance, c.clearance, c.dependent_joint)

    @property
    def terminates_on_collision(self) -> bool:
        return self.config.terminate_on_collision

    def surface_error(self, phi: float | None) -> float | None:
        """``|φ + δ|`` (m): how far the tool centre is off the growth plane, on either side."""
        return None if phi is None else abs(phi + self.config.clearance)

    @classmethod
    def offset_of(cls, config) -> float:
        return config.clearance


class PandaFreeMotion(PandaTask):
    """Track a joint-space reference from a wrong start under joint friction (seeds 002, 004 in 7 joints)."""

    name = "PandaFreeMotion"
    Config = PandaFreeMotionConfig

    @classmethod
    def build(cls, config, robot):
        t = np.arange(int(round(config.duration / REFERENCE_DT)) + 1) * REFERENCE_DT
        A, w = np.array(config.amplitude), np.array(config.frequency)
        posture = np.array(config.posture)
        arg = t[:, None] * w[None, :]
        q = posture + A * np.sin(arg)
        dq = A * w * np.cos(arg)
        ddq = -A * w * w * np.sin(arg)
        x, dx, ddx = task_space_rows(robot, q, dq, ddq)
        zero = np.zeros_like(t)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, zero), (posture + np.array(config.start_offset),
                                                                       np.zeros(robot.n))


PANDA_TASKS: dict[str, type[PandaTask]] = {c.name: c for c in (PandaWallPolish, PandaFineMotion, PandaFreeMotion)}
PANDA_TASK_NAMES = tuple(PANDA_TASKS)


def make_panda_task(name: str, **overrides: Any) -> PandaTask:
    """The Panda task ``name`` with keyword overrides of its YAML fields."""
    try:
        cls = PANDA_TASKS[name]
    except KeyError:
        raise ValueError(f"unknown Panda task {name!r}; known: {list(PANDA_TASK_NAMES)}") from None
    return cls(**overrides)


__all__ = ["PANDA_TASKS", "PANDA_TASK_NAMES", "REFERENCE_DT", "PandaFineMotion", "PandaFreeMotion", "PandaTask",
           "PandaWallPolish", "make_panda_task"]
