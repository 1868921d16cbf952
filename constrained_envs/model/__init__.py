"""Model of the planar 2-link arm: parameters, kinematics, dynamics, regressor and
constraint geometry (SPEC §1–§2), numpy and plain floats only (imports no simulator).

:mod:`~constrained_envs.model.planar` holds the plain-float hot-path functions
(kinematics, regressor, fused constraint geometry) that the env's loop and
every controller share; the numpy functions exported here serve batch and
one-off use and are built from, or checked against, them."""

from constrained_envs.model.constraints import (
    CircleConstraint,
    Constraint,
    PlaneConstraint,
    pinv_T,
    pinv_T_dot,
)
from constrained_envs.model.dynamics import (
    coriolis_matrix,
    forward_dynamics,
    friction_matrix,
    gravity_torque,
    inverse_dynamics,
    mass_matrix,
    regressor,
    rk4_step,
)
from constrained_envs.model.kinematics import (
    inverse_kinematics,
    jacobian,
    jacobian_dot,
    joint_reference,
    tool_position,
    tool_velocity,
)
from constrained_envs.model.params import ERROR_FIELDS, THETA_NAMES, ArmParams

__all__ = [
    "ERROR_FIELDS",
    "THETA_NAMES",
    "ArmParams",
    "CircleConstraint",
    "Constraint",
    "PlaneConstraint",
    "coriolis_matrix",
    "forward_dynamics",
    "friction_matrix",
    "gravity_torque",
    "inverse_dynamics",
    "inverse_kinematics",
    "jacobian",
    "jacobian_dot",
    "joint_reference",
    "mass_matrix",
    "pinv_T",
    "pinv_T_dot",
    "regressor",
    "rk4_step",
    "tool_position",
    "tool_velocity",
]
