"""The task configuration schema: the fields of every task, their ranges and the YAML loader.

Each task's numbers live in ``configs/tasks/<TaskName>.yaml`` (package data,
read with :mod:`constrained_envs.config_files`), which must set every field of
the task's schema (:class:`TaskConfig` and the task's subclass): no field has a
default in code. :func:`load_config` merges keyword overrides into the file's
values (nested dicts for ``arm``, ``contact``, ``model_error``, ``dense_reward`` and
``clipped_reward`` key by key) and validates the result; an unknown key, a missing value, a
non-finite or out-of-range number, a boolean or string where a number goes or
a list of the wrong length is a ``ValueError`` naming the field path
(``WallPolish.path_speed must be ...``). SI units throughout.
"""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Annotated, Any

from pydantic import AfterValidator, PlainSerializer, model_validator

from constrained_envs.config_files import packaged_path, read_mapping
from constrained_envs.model.params import ArmParams
from constrained_envs.schema import StrictModel, choice, pair, real, validate
from constrained_envs.sim.contact import MAX_FRICTION
from constrained_envs.tasks.reward import REWARD_VARIANTS, ClippedReward, DenseReward

#: Longest task duration (s, one hour): the trace grows to duration × sim_hz rows (in chunks).
MAX_DURATION = 3600.0

_MERGED_FIELDS = ("arm", "model_error", "contact", "dense_reward", "clipped_reward")


class ArmConfig(StrictModel):
    """The ``arm`` mapping of a task: :class:`~constrained_envs.model.params.ArmParams` with ranges (SI)."""

    l1: real(0.05, 10.0, unit="m")
    l2: real(0.05, 10.0, unit="m")
    lc1: real(0.0, 10.0, unit="m")
    lc2: real(0.0, 10.0, unit="m")
    m1: real(0.01, 1000.0, unit="kg")
    m2: real(0.01, 1000.0, unit="kg")
    I1: real(0.0, 100.0, unit="kg m^2")
    I2: real(0.0, 100.0, unit="kg m^2")
    b1: real(0.0, 100.0, unit="N m s/rad")
    b2: real(0.0, 100.0, unit="N m s/rad")
    g: real(0.0, 100.0, unit="m/s^2")

    @model_validator(mode="after")
    def _link2_has_inertia(self) -> ArmConfig:
        if self.lc2 == 0.0 and self.I2 == 0.0:
            raise ValueError("lc2 and I2 are both 0: link 2 would have no inertia about joint 2 (singular H)")
        return self


class ModelErrorConfig(StrictModel):
    """The ``model_error`` mapping: the controllers' relative error of each named parameter
    (estimate = true · (1 + e)); a parameter not named (or ``null``, which removes the
    file's value in an override) has no error."""

    m1: real(-1.0, 10.0, low_open=True, nullable=True) = None
    m2: real(-1.0, 10.0, low_open=True, nullable=True) = None
    lc1: real(-1.0, 10.0, low_open=True, nullable=True) = None
    lc2: real(-1.0, 10.0, low_open=True, nullable=True) = None
    I1: real(-1.0, 10.0, low_open=True, nullable=True) = None
    I2: real(-1.0, 10.0, low_open=True, nullable=True) = None
    b1: real(-1.0, 10.0, low_open=True, nullable=True) = None
    b2: real(-1.0, 10.0, low_open=True, nullable=True) = None


class ContactConfig(StrictModel):
    """The ``contact`` mapping (:class:`constrained_envs.sim.ContactModel`): ``friction`` μ,
    ``stiffness`` (N/m; ``null`` = hard contact), ``damping`` (N s/m; ``null`` = critical),
    ``effective_mass`` (kg; ``null`` = the arm's, along the normal at the start)."""

    friction: real(0.0, MAX_FRICTION)
    stiffness: real(0.0, 1e9, low_open=True, unit="N/m", nullable=True)
    damping: real(0.0, 1e7, unit="N s/m", nullable=True)
    effective_mass: real(0.0, 1e4, low_open=True, unit="kg", nullable=True)

    @model_validator(mode="after")
    def _damping_needs_stiffness(self) -> ContactConfig:
        if self.damping is not None and self.stiffness is None:
            raise ValueError("damping needs a stiffness (hard contact, stiffness null, has no damping)")
        return self


def _plain(value: Any) -> Any:
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value


#: Validated as the sub-model, held at run time as the object the simulation uses.
ArmField = Annotated[ArmConfig, AfterValidator(lambda a: ArmParams(**a.model_dump())), PlainSerializer(_plain)]
ModelErrorField = Annotated[ModelErrorConfig, AfterValidator(lambda m: m.model_dump(exclude_none=True)),
                            PlainSerializer(_plain)]
ContactField = Annotated[ContactConfig, AfterValidator(lambda c: c.model_dump()), PlainSerializer(_plain)]


class TaskConfig(StrictModel):
    """Fields common to every task (task subclasses add their own); every one is required.

    ``arm`` is held as :class:`ArmParams`, ``model_error`` and ``contact`` as
    dicts. ``torque_limit`` (N m per joint) scales the action; ``force_limit`` (N) ends
    an episode when the step-averaged normal force exceeds it;
    ``max_tracking_error`` (m) ends it when the tool strays that far from the
    reference ("workspace"); ``max_joint_velocity`` (rad/s) ends it as
    "unstable"; ``transient_time`` (s) splits metrics into whole-episode and
    post-transient parts; ``tool_radius`` (m) is the tool sphere's;
    ``contact`` holds the contact model (:class:`ContactConfig`); ``reward``
    names the reward variant the env computes (``dense`` or ``clipped``:
    :mod:`constrained_envs.tasks.reward`), ``dense_reward`` and
    ``clipped_reward`` hold the weights of each.
    """

    arm: ArmField
    model_error: ModelErrorField
    duration: real(0.0, MAX_DURATION, low_open=True, unit="s")
    torque_limit: pair(0.0, 1e7, low_open=True, unit="N m")
    force_limit: real(0.0, 1e7, low_open=True, unit="N")
    max_tracking_error: real(0.0, 10.0, low_open=True, unit="m")
    max_joint_velocity: real(0.0, 1000.0, low_open=True, unit="rad/s")
    transient_time: real(0.0, MAX_DURATION, unit="s")
    tool_radius: real(0.0, 0.1, low_open=True, unit="m")
    contact: ContactField
    reward: choice(*REWARD_VARIANTS)
    dense_reward: DenseReward
    clipped_reward: ClippedReward


@cache
def _packaged_values(name: str, config_cls: type[TaskConfig]) -> dict[str, Any]:
    """The values of ``configs/tasks/<name>.yaml``, validated alone (the file must be complete)."""
    label = f"configs/tasks/{name}.yaml"
    values = read_mapping(packaged_path("tasks", name), label)
    validate(config_cls, values, f"{name} ({label})")
    return values


def load_config(name: str, config_cls: type[TaskConfig], overrides: dict[str, Any]) -> TaskConfig:
    """Task ``name``'s validated configuration: its YAML values merged with ``overrides``.

    A nested mapping of :data:`_MERGED_FIELDS` given as a dict is merged key by
    key into the file's (``arm={"m2": 8.0}`` changes m2 only); anything else
    replaces the file's value. ``ValueError`` naming the field otherwise."""
    merged = dict(_packaged_values(name, config_cls))
    for key, value in overrides.items():
        if key in _MERGED_FIELDS and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return validate(config_cls, merged, name)
