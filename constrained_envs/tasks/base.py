"""What every task shares: the :class:`Task` base class, reference tables and checks.

A task is one paper experiment (SPEC §4): the true arm, the controllers'
parameter error, the surface, an analytic reference with two derivatives, a
desired normal force, the start state, the duration and the limits. Its
numbers are its validated configuration (:mod:`constrained_envs.tasks.config`:
``configs/tasks/<TaskName>.yaml`` and keyword overrides); a reference or start
state out of reach is a ``ValueError`` naming the fields that put it there.

Frames and units as in :mod:`constrained_envs.interfaces`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from constrained_envs.interfaces import ControllerContext, Reference
from constrained_envs.model.constraints import Constraint
from constrained_envs.model.kinematics import forward_kinematics_batch, joint_reference_batch, tool_positions
from constrained_envs.model.params import ArmParams
from constrained_envs.tasks.config import TaskConfig, load_config
from constrained_envs.tasks.reward import RewardInputs, clipped_terms, dense_terms, dense_worst

#: Distance (m) the tool starts inside a surface it should press on (SPEC §6:
#: starting at exactly zero distance gives a three-step transient).
START_PENETRATION = 1e-5


@dataclass(frozen=True)
class ReferenceTable:
    """Reference sampled on a time grid (rows = times), for fast per-step lookup."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    ddx: np.ndarray
    f_d: np.ndarray

    def __post_init__(self) -> None:
        for value in vars(self).values():  # shared by every consumer: make it immutable
            value.flags.writeable = False

    def at(self, k: int) -> Reference:
        """The :class:`Reference` at row ``k``."""
        return Reference(float(self.t[k]), *self.q[k].tolist(), *self.dq[k].tolist(), *self.ddq[k].tolist(),
                         *self.x[k].tolist(), *self.dx[k].tolist(), *self.ddx[k].tolist(), float(self.f_d[k]))

    def packed(self) -> np.ndarray:
        """The table as one array whose row ``k`` holds the fields of :class:`Reference` in order
        (``Reference._make(packed[k].tolist())`` equals :meth:`at`); :meth:`from_packed` inverts it."""
        columns = [getattr(self, f.name) for f in fields(self)]
        return np.column_stack([c if c.ndim == 2 else c[:, None] for c in columns])

    @classmethod
    def from_packed(cls, rows: np.ndarray) -> ReferenceTable:
        """The table of :meth:`packed` rows (its fields are views of ``rows``)."""
        return cls(rows[:, 0], *(rows[:, i:i + 2] for i in range(1, 13, 2)), rows[:, 13])


class Task(ABC):
    """One constrained-motion experiment. Subclasses set ``name``, ``Config``
    (a :class:`TaskConfig` subclass), the fields that set the reference and the
    start state, and implement the reference, the desired force and the start state."""

    name: ClassVar[str]
    Config: ClassVar[type[TaskConfig]]
    #: Fields (``arm.l1`` for nested ones) that set the reference, named when it leaves the workspace.
    reference_fields: ClassVar[tuple[str, ...]]
    #: Fields that set the start state, named when it is out of reach.
    start_fields: ClassVar[tuple[str, ...]]
    #: True when the tool should press on the surface (force tracking).
    contact_desired: ClassVar[bool] = False
    #: True when the reference is checked against the elbow singularity
    #: (every task-space task; joint-space tasks may pass the straight arm).
    check_singularity: ClassVar[bool] = True

    def __init__(self, **overrides: Any) -> None:
        self.config = load_config(self.name, self.Config, overrides)
        self.arm: ArmParams = self.config.arm
        self.estimated_arm = self.arm.with_error(self.config.model_error)
        self.torque_limit = np.asarray(self.config.torque_limit, dtype=float)
        self.check_reference()

    # --- what subclasses define -----------------------------------------------------
    @property
    @abstractmethod
    def surface(self) -> Constraint | None:
        """The real surface the simulator builds (offset 0), or ``None``."""

    @property
    def controller_constraint(self) -> Constraint | None:
        """The constraint a controller is given (the growth surface for fine motion)."""
        return self.surface

    @abstractmethod
    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        """Reference at the times ``t`` (s), vectorised."""

    @abstractmethod
    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Start joint angles (rad) and velocities (rad/s)."""

    @property
    def terminates_on_collision(self) -> bool:
        """True when touching a surface the tool must not touch ends the episode."""
        return True

    # --- reward and termination (the env docstring's "Rewards" and "Episode End") ----
    def termination(self, max_joint_speed: float, collision_steps: int, normal_force: float,
                    tracking_error: float) -> str | None:
        """Reason to end the episode after an env step, or ``None``: ``"unstable"`` above
        ``max_joint_velocity`` (rad/s), ``"collision"`` after a collision step (when
        :attr:`terminates_on_collision`), ``"force_limit"`` when the step-mean normal
        force (N) exceeds ``force_limit``, ``"workspace"`` when the tool is farther than
        ``max_tracking_error`` (m) from the reference."""
        cfg = self.config
        if max_joint_speed > cfg.max_joint_velocity:
            return "unstable"
        if collision_steps and self.terminates_on_collision:
            return "collision"
        if normal_force > cfg.force_limit:
            return "force_limit"
        if tracking_error > cfg.max_tracking_error:
            return "workspace"
        return None

    def surface_error(self, phi: float | None) -> float | None:
        """The dense reward's surface error d (m) at the true surface value ``phi`` (m, unit gradient,
        negative on the robot's side; ``None`` without a surface): for a task that presses, the gap
        ``max(0, −φ)`` (0 in contact); ``None`` for a task without a surface term (FineMotion
        overrides it: its tool should glide in front of the surface)."""
        if phi is None or not self.contact_desired:
            return None
        return max(0.0, -phi)

    def reward_terms(self, step: RewardInputs) -> dict[str, float]:
        """The reward terms (they sum to the reward) of one env step, in the variant the task's
        ``reward`` names (:mod:`constrained_envs.tasks.reward`, the env docstring's "Rewards")."""
        cfg = self.config
        if cfg.reward == "clipped":
            return clipped_terms(cfg.clipped_reward, step, contact_desired=self.contact_desired)
        return dense_terms(cfg.dense_reward, step, contact_desired=self.contact_desired, worst=self._dense_worst)

    @cached_property
    def _dense_worst(self) -> float:
        cfg = self.config
        has_surface = self.surface_error(0.0) is not None
        return dense_worst(cfg.dense_reward, max_distance=cfg.max_tracking_error, force_limit=cfg.force_limit,
                           has_surface=has_surface, contact_desired=self.contact_desired)

    # --- shared -----------------------------------------------------------------------
    def tool_positions(self, q: np.ndarray) -> np.ndarray:
        """Tool-centre positions (N×2, m) of rows of joint angles (N×2) of the task's arm."""
        return tool_positions(self.arm, q)

    def reference(self, t: float) -> Reference:
        """Reference at one time ``t`` (s)."""
        return self.reference_table(np.array([float(t)])).at(0)

    def context(self, dt: float, model: ArmParams | None = None) -> ControllerContext:
        """What a controller is given for one episode at physics step ``dt`` (s).

        ``model`` replaces the task's :attr:`estimated_arm` (a scenario's model error).
        """
        return ControllerContext(
            task=self.name,
            model=self.estimated_arm if model is None else model,
            constraint=self.controller_constraint,
            dt=dt,
            torque_limit=self.torque_limit.copy(),
        )

    def fields_text(self, names: tuple[str, ...]) -> str:
        """``"wall_x = 1.2, arm.l2 = 0.8, ..."``: the current values of the named fields."""
        def value(path: str) -> Any:
            obj: Any = self.config
            for part in path.split("."):
                obj = getattr(obj, part)
            return obj

        return ", ".join(f"{n} = {value(n)!r}" for n in names)

    def checked_reference_table(self, t: np.ndarray) -> ReferenceTable:
        """:meth:`reference_table`; ``ValueError`` naming :attr:`reference_fields` when the
        reference leaves the workspace, meets a kinematic singularity or is not finite."""
        try:
            table = self.reference_table(t)
        except ValueError as exc:
            raise ValueError(f"{self.name}: the reference leaves the workspace ({exc}); it is set by "
                             f"{self.fields_text(self.reference_fields)}") from None
        if not all(np.isfinite(a).all() for a in (table.q, table.dq, table.ddq, table.x, table.dx, table.ddx)):
            raise ValueError(f"{self.name}: the reference is not finite; it is set by "
                             f"{self.fields_text(self.reference_fields)}")
        return table

    def check_reference(self) -> None:
        """Raise ``ValueError`` if the reference leaves the workspace or nears a singularity,
        or the start state is out of reach (naming the fields that set them)."""
        t = np.linspace(0.0, self.config.duration, 401)
        table = self.checked_reference_table(t)
        s2 = np.abs(np.sin(table.q[:, 1]))
        if self.check_singularity and s2.min() < 0.05:
            k = int(np.argmin(s2))
            raise ValueError(
                f"{self.name}: reference passes near the elbow singularity at t = {t[k]:.2f} s "
                f"(|sin q2| = {s2[k]:.3f}); move the path or the surface: it is set by "
                f"{self.fields_text(self.reference_fields)}"
            )
        constraint = self.controller_constraint
        if constraint is not None:
            J = np.array([constraint.J_phi(self.arm, q) for q in table.q])
            dep = np.abs(J[:, constraint.dependent_joint])
            if dep.min() < 1e-3:
                k = int(np.argmin(dep))
                raise ValueError(
                    f"{self.name}: dependent joint q{constraint.dependent_joint + 1} is singular "
                    f"on the path at t = {t[k]:.2f} s; choose the other dependent_joint "
                    f"(the path is set by {self.fields_text(self.reference_fields)})"
                )
        try:
            q0, dq0 = self.initial_state()
        except ValueError as exc:
            raise ValueError(f"{self.name}: the start state is out of reach ({exc}); it is set by "
                             f"{self.fields_text(self.start_fields)}") from None
        if not (np.isfinite(q0).all() and np.isfinite(dq0).all()):
            raise ValueError(f"{self.name}: the start state is not finite; it is set by "
                             f"{self.fields_text(self.start_fields)}")

    def task_space_table(
        self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
        f_d: np.ndarray,
    ) -> ReferenceTable:
        """Complete a joint-space reference with its task-space image."""
        x, dx, ddx = forward_kinematics_batch(self.arm, q, dq, ddq)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, f_d)

    def joint_space_table(
        self, t: np.ndarray, x: np.ndarray, dx: np.ndarray, ddx: np.ndarray,
        f_d: np.ndarray, elbow: int,
    ) -> ReferenceTable:
        """Complete a task-space reference with its joint-space image (IK)."""
        q, dq, ddq = joint_reference_batch(self.arm, x, dx, ddx, elbow)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, f_d)


def smooth_step_profile(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fifth-order point-to-point profile s(t) from 0 to 1 in ``T`` s, held after.

    Returns ``(s, ds, dds)``: zero velocity and acceleration at both ends.
    """
    tau = np.clip(t / T, 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2  # both 0 at tau = 0 and 1: still outside [0, T]
    return s, ds, dds
