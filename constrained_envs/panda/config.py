"""Schema of the Panda tasks' YAML files (``configs/tasks/Panda*.yaml``): every field required, SI units.

Shared with the planar tasks: the reward variants and weights (:mod:`constrained_envs.tasks.reward`)
and the loader (:func:`~constrained_envs.tasks.config.load_config`: file values merged with keyword
overrides, nested mappings key by key, a ``ValueError`` naming the field). Vectors are one entry per
arm joint (7 for the Panda; a scalar stands for all).
"""

from __future__ import annotations

from pydantic import model_validator

from constrained_envs.schema import StrictModel, choice, integer, real, vector
from constrained_envs.tasks.config import MAX_DURATION
from constrained_envs.tasks.reward import REWARD_VARIANTS, ClippedReward, DenseReward

#: Joints of the arm (the Panda's 7).
N_JOINTS = 7


class PandaModelError(StrictModel):
    """The controllers' relative error of θ: every body's ten inertial parameters scaled by
    ``1 + bodies`` (mass scaled, centres of mass kept: a physically consistent arm), the viscous
    friction by ``1 + friction`` (−1: the controller assumes none)."""

    bodies: real(-1.0, 10.0, low_open=True)
    friction: real(-1.0, 10.0)


class PandaContact(StrictModel):
    """Tool–surface contact: Coulomb ``friction`` μ (hard contact)."""

    friction: real(0.0, 10.0)


class PandaTaskConfig(StrictModel):
    """Fields of every Panda task (see the env docstring for their roles)."""

    robot: choice("panda")
    duration: real(0.0, MAX_DURATION, low_open=True, unit="s")
    transient_time: real(0.0, MAX_DURATION, unit="s")
    posture: vector(N_JOINTS, -4.0, 4.0, broadcast=False, unit="rad")
    torque_limit: vector(N_JOINTS, 0.0, 1e4, low_open=True, unit="N m")
    friction: vector(N_JOINTS, 0.0, 100.0, unit="N m s/rad")
    payload_mass: real(0.0, 20.0, unit="kg")
    model_error: PandaModelError
    force_limit: real(0.0, 1e6, low_open=True, unit="N")
    max_tracking_error: real(0.0, 10.0, low_open=True, unit="m")
    max_joint_velocity: real(0.0, 1000.0, low_open=True, unit="rad/s")
    contact: PandaContact
    reward: choice(*REWARD_VARIANTS)
    dense_reward: DenseReward
    clipped_reward: ClippedReward


class PlanePath(StrictModel):
    """A path on the task's plane: ``p_d(t) = c n + (y0 + A sin ωt) u + (z0 + v t) e_z`` with ``n`` the
    plane normal (horizontal), ``u = e_z × n``: lateral ``y0`` (m), ``amplitude`` A (m), ``frequency`` ω
    (rad/s), height ``z0`` (m), vertical ``speed`` v (m/s)."""

    y0: real(-2.0, 2.0, unit="m")
    amplitude: real(0.0, 1.0, unit="m")
    frequency: real(0.0, 100.0, unit="rad/s")
    z0: real(-2.0, 2.0, unit="m")
    speed: real(-1.0, 1.0, unit="m/s")


class PandaSurfaceConfig(PandaTaskConfig):
    """A task on a vertical plane ``normal · p = distance`` (tool centre) with the dependent joint of the
    orthogonal decomposition (index), the path, and the start ``start_offset_z`` (m along e_z from p_d(0))."""

    normal: vector(3, -1.0, 1.0, broadcast=False)
    distance: real(-2.0, 2.0, unit="m")
    dependent_joint: integer(0, N_JOINTS - 1)
    path: PlanePath
    start_offset_z: real(-1.0, 1.0, unit="m")

    @model_validator(mode="after")
    def _vertical_plane(self) -> PandaSurfaceConfig:
        nx, ny, nz = self.normal
        if abs(nz) > 1e-12 or abs(nx * nx + ny * ny - 1.0) > 1e-9:
            raise ValueError(f"normal must be a horizontal unit vector (a vertical plane), got {self.normal}")
        return self


class PandaWallPolishConfig(PandaSurfaceConfig):
    """Press with ``f_d = force_mean + force_amplitude sin(force_frequency t)`` (N) on the plane."""

    force_mean: real(0.0, 1e4, unit="N")
    force_amplitude: real(0.0, 1e4, unit="N")
    force_frequency: real(0.0, 100.0, unit="rad/s")


class PandaFineMotionConfig(PandaSurfaceConfig):
    """Glide ``clearance`` δ (m) in front of the plane (a mirror) without touching it."""

    clearance: real(0.0, 0.1, low_open=True, unit="m")
    terminate_on_collision: choice(True, False)


class PandaFreeMotionConfig(PandaTaskConfig):
    """Track ``q_d = posture + amplitude ⊙ sin(frequency ⊙ t)`` (rad) from ``posture + start_offset``."""

    amplitude: vector(N_JOINTS, 0.0, 3.0, unit="rad")
    frequency: vector(N_JOINTS, 0.0, 100.0, unit="rad/s")
    start_offset: vector(N_JOINTS, -3.0, 3.0, unit="rad")


__all__ = ["N_JOINTS", "PandaFineMotionConfig", "PandaFreeMotionConfig", "PandaSurfaceConfig", "PandaTaskConfig",
           "PandaWallPolishConfig", "PlanePath"]
