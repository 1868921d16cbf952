"""What every task shares: its configuration, reference tables and checks.

A task is one paper experiment (SPEC §4): the true arm, the controllers'
parameter error, the surface, an analytic reference with two derivatives, a
desired normal force, the start state, the duration and the limits. Its
numbers live in ``configs/tasks/<TaskName>.yaml``; any of them can be
overridden with keyword arguments (nested dicts for ``arm``, ``contact`` and
``model_error`` are merged key by key). Unknown keys are a ``ValueError``.

Frames and units as in :mod:`constrained_envs.interfaces`.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

from constrained_envs.interfaces import ControllerContext, Reference
from constrained_envs.model.constraints import Constraint
from constrained_envs.model.kinematics import forward_kinematics_batch, joint_reference_batch
from constrained_envs.model.params import ArmParams

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "tasks"

#: Distance (m) the tool starts inside a surface it should press on (SPEC §6:
#: starting at exactly zero distance gives a three-step transient).
START_PENETRATION = 1e-5

_MERGED_FIELDS = ("arm", "model_error", "contact", "reward")


@dataclass(frozen=True)
class RewardWeights:
    """Weights and scales of the per-step cost (see the env docstring).

    ``position_scale`` (m) and ``force_scale`` (N) are the errors that cost
    one unit before the weight; each normalised error is clipped at ``clip``.
    """

    position: float = 1.0
    force: float = 1.0
    effort: float = 0.05
    collision: float = 1.0
    position_scale: float = 0.01
    force_scale: float = 2.0
    clip: float = 10.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"reward.{f.name} must be finite and >= 0, got {v!r}")
        for name in ("position_scale", "force_scale", "clip"):
            if getattr(self, name) <= 0:
                raise ValueError(f"reward.{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class TaskConfig:
    """Fields common to every task (task subclasses add their own).

    ``torque_limit`` (N m per joint) scales the action; ``force_limit`` (N) ends
    an episode when the step-averaged normal force exceeds it;
    ``max_tracking_error`` (m) ends it when the tool strays that far from the
    reference ("workspace"); ``max_joint_velocity`` (rad/s) ends it as
    "unstable"; ``transient_time`` (s) splits metrics into whole-episode and
    post-transient parts; ``contact`` holds the contact model (``friction``,
    ``stiffness``, ``damping``: see :class:`constrained_envs.sim.ContactModel`).
    """

    arm: ArmParams = field(default_factory=ArmParams)
    model_error: dict[str, float] = field(default_factory=dict)
    duration: float = 2.0
    torque_limit: tuple[float, float] = (300.0, 150.0)
    force_limit: float = 200.0
    max_tracking_error: float = 0.5
    max_joint_velocity: float = 30.0
    transient_time: float = 1.0
    tool_radius: float = 0.01
    contact: dict[str, Any] = field(default_factory=dict)
    reward: RewardWeights = field(default_factory=RewardWeights)

    def __post_init__(self) -> None:
        positive = ("duration", "force_limit", "max_tracking_error", "max_joint_velocity")
        for name in positive:
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if len(self.torque_limit) != 2 or any(not math.isfinite(v) or v <= 0 for v in self.torque_limit):
            raise ValueError(f"torque_limit must be two numbers > 0 (N m), got {self.torque_limit!r}")
        if not math.isfinite(self.transient_time) or self.transient_time < 0:
            raise ValueError(f"transient_time must be >= 0 (s), got {self.transient_time!r}")
        if not math.isfinite(self.tool_radius) or self.tool_radius <= 0:
            raise ValueError(f"tool_radius must be > 0 (m), got {self.tool_radius!r}")
        self.arm.with_error(self.model_error)  # validates names and fractions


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
    f_d_integral: np.ndarray

    def __post_init__(self) -> None:
        for value in vars(self).values():  # shared by every consumer: make it immutable
            value.flags.writeable = False

    def at(self, k: int) -> Reference:
        """The :class:`Reference` at row ``k``."""
        return Reference(
            float(self.t[k]), self.q[k], self.dq[k], self.ddq[k], self.x[k], self.dx[k],
            self.ddx[k], float(self.f_d[k]), float(self.f_d_integral[k]),
        )


class Task(ABC):
    """One constrained-motion experiment. Subclasses set ``name``, ``Config``
    and implement the reference, the desired force and the start state."""

    name: ClassVar[str]
    Config: ClassVar[type[TaskConfig]]
    #: True when the tool should press on the surface (force tracking).
    contact_desired: ClassVar[bool] = False
    #: True when the reference is checked against the elbow singularity
    #: (every task-space task; joint-space tasks may pass the straight arm).
    check_singularity: ClassVar[bool] = True

    def __init__(self, **overrides: Any) -> None:
        self.config = self.Config(**_load_config(self.name, self.Config, overrides))
        self.arm = self.config.arm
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

    # --- shared -----------------------------------------------------------------------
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

    def check_reference(self) -> None:
        """Raise ``ValueError`` if the reference leaves the workspace or nears a singularity."""
        t = np.linspace(0.0, self.config.duration, 401)
        table = self.reference_table(t)  # joint_reference_batch raises on unreachable points
        s2 = np.abs(np.sin(table.q[:, 1]))
        if self.check_singularity and s2.min() < 0.05:
            k = int(np.argmin(s2))
            raise ValueError(
                f"{self.name}: reference passes near the elbow singularity at t = {t[k]:.2f} s "
                f"(|sin q2| = {s2[k]:.3f}); move the path or the surface"
            )
        constraint = self.controller_constraint
        if constraint is not None:
            J = np.array([constraint.J_phi(self.arm, q) for q in table.q])
            dep = np.abs(J[:, constraint.dependent_joint])
            if dep.min() < 1e-3:
                k = int(np.argmin(dep))
                raise ValueError(
                    f"{self.name}: dependent joint q{constraint.dependent_joint + 1} is singular "
                    f"on the path at t = {t[k]:.2f} s; choose the other dependent joint"
                )

    def task_space_table(
        self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
        f_d: np.ndarray, f_d_integral: np.ndarray,
    ) -> ReferenceTable:
        """Complete a joint-space reference with its task-space image."""
        x, dx, ddx = forward_kinematics_batch(self.arm, q, dq, ddq)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, f_d, f_d_integral)

    def joint_space_table(
        self, t: np.ndarray, x: np.ndarray, dx: np.ndarray, ddx: np.ndarray,
        f_d: np.ndarray, f_d_integral: np.ndarray, elbow: int = 1,
    ) -> ReferenceTable:
        """Complete a task-space reference with its joint-space image (IK)."""
        q, dq, ddq = joint_reference_batch(self.arm, x, dx, ddx, elbow)
        return ReferenceTable(t, q, dq, ddq, x, dx, ddx, f_d, f_d_integral)


def _load_config(name: str, config_cls: type, overrides: dict[str, Any]) -> dict[str, Any]:
    """YAML values of task ``name`` merged with ``overrides``, as constructor kwargs."""
    path = CONFIG_DIR / f"{name}.yaml"
    values = (yaml.safe_load(path.read_text()) or {}) if path.exists() else {}
    allowed = {f.name for f in dataclasses.fields(config_cls)}
    for source, mapping in (("configs/tasks/" + path.name, values), ("keyword arguments", overrides)):
        unknown = set(mapping) - allowed
        if unknown:
            raise ValueError(
                f"unknown {name} task field(s) {sorted(unknown)} in {source}; allowed: {sorted(allowed)}"
            )
    merged = dict(values)
    for key, value in overrides.items():
        if key in _MERGED_FIELDS and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    if isinstance(merged.get("arm"), dict):
        merged["arm"] = _build(ArmParams, merged["arm"], "arm")
    if isinstance(merged.get("reward"), dict):
        merged["reward"] = _build(RewardWeights, merged["reward"], "reward")
    for key in ("torque_limit",):
        if key in merged and merged[key] is not None:
            merged[key] = tuple(float(v) for v in merged[key])
    return merged


def _build(cls: type, values: dict[str, Any], prefix: str) -> Any:
    allowed = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - allowed
    if unknown:
        raise ValueError(f"unknown {prefix} field(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    return cls(**{k: float(v) for k, v in values.items()})


def smooth_step_profile(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fifth-order point-to-point profile s(t) from 0 to 1 in ``T`` s, held after.

    Returns ``(s, ds, dds)``: zero velocity and acceleration at both ends.
    """
    tau = np.clip(t / T, 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
    moving = (t >= 0) & (t <= T)
    return s, np.where(moving, ds, 0.0), np.where(moving, dds, 0.0)
