"""What the env hands out after each step: the observation vector and the ``info`` dict.

The layout is documented in the class docstring of
:class:`~constrained_envs.env.ConstrainedArmEnv` (Observation Space); the
observation is built from the *sensed* measurement and the controllers'
(nominal) constraint, ``info`` from the true state. Units SI, motion-plane frame.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from constrained_envs.interfaces import Measurement, Reference
from constrained_envs.model.constraints import Constraint
from constrained_envs.model.planar import tool_motion

#: Observation slices (see the env's class docstring), without and with a prior.
OBS_SLICES = {
    "cos_sin_q": slice(0, 4),
    "dq": slice(4, 6),
    "task_error": slice(6, 8),
    "task_error_rate": slice(8, 10),
    "force": slice(10, 12),
    "desired_force": slice(12, 13),
    "force_error": slice(13, 14),
    "force_error_integral": slice(14, 15),
    "constraint_value": slice(15, 16),
    "phase": slice(16, 19),
}
OBS_DIM = 19
PRIOR_SLICE = slice(19, 21)

#: Observation scales: joint velocity (rad/s), position error (m), error rate
#: (m/s), force (N), force integral (N s), constraint value (m).
VELOCITY_SCALE, POSITION_SCALE, RATE_SCALE = 5.0, 0.1, 0.5
FORCE_SCALE, FORCE_INTEGRAL_SCALE, PHI_SCALE = 50.0, 10.0, 0.01


class Kinematics(NamedTuple):
    """Tool position ``x, z`` (m) and velocity ``dx, dz`` (m/s), the tracking errors
    ``e = p − x_d`` (m) and ``de = dp − dx_d`` (m/s), and the constraint value φ' (m, ``None``
    without a constraint) of one measurement."""

    x: float
    z: float
    dx: float
    dz: float
    ex: float
    ez: float
    dex: float
    dez: float
    phi: float | None

    @property
    def tracking_error(self) -> float:
        """``|x − x_d|`` (m)."""
        return math.hypot(self.ex, self.ez)


def kinematics(l1: float, l2: float, m: Measurement, ref: Reference, constraint: Constraint | None) -> Kinematics:
    """:class:`Kinematics` of measurement ``m`` against reference ``ref`` (links ``l1, l2`` in m)."""
    x, z, dx, dz = tool_motion(l1, l2, m.q1, m.q2, m.dq1, m.dq2)
    phi = constraint.value_at(x, z) + constraint.offset if constraint is not None else None
    return Kinematics(x, z, dx, dz, x - ref.x1, z - ref.x2, dx - ref.dx1, dz - ref.dx2, phi)


def observation(m: Measurement, kin: Kinematics, force: tuple[float, float], f_n: float, f_d: float,
                force_error_integral: float, t: float, duration: float,
                prior: tuple[float, float] | None) -> np.ndarray:
    """The observation vector: measurement ``m`` (angles and velocities), its ``kin``, the sensed
    step-mean tool force and normal force (N), the desired force ``f_d`` (N), ``∫(f_n − f_d) dt``
    (N s), the time ``t`` of the episode of ``duration`` (s) and the prior's torque as fractions
    of the limit (``None`` without a prior; 0 when it is not finite: the next step ends ``unstable``)."""
    q1, q2 = m.q1, m.q2
    phi = kin.phi if kin.phi is not None else 0.0
    angle = 2 * math.pi * t / duration
    values = [
        math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2),
        m.dq1 / VELOCITY_SCALE, m.dq2 / VELOCITY_SCALE,
        kin.ex / POSITION_SCALE, kin.ez / POSITION_SCALE, kin.dex / RATE_SCALE, kin.dez / RATE_SCALE,
        force[0] / FORCE_SCALE, force[1] / FORCE_SCALE,
        f_d / FORCE_SCALE, (f_n - f_d) / FORCE_SCALE,
        force_error_integral / FORCE_INTEGRAL_SCALE, phi / PHI_SCALE,
        math.sin(angle), math.cos(angle), t / duration,
    ]
    if prior is not None:
        p0, p1 = prior
        if not (math.isfinite(p0) and math.isfinite(p1)):
            p0 = p1 = 0.0
        values += [p0, p1]
    return np.fromiter(values, np.float32, len(values))


def step_info(true: Measurement, kin: Kinematics, ref: Reference, surface: Constraint | None,
              torque: np.ndarray, prior_signals: dict[str, float] | None, sensed: Measurement | None
              ) -> dict[str, Any]:
    """The privileged state of ``info`` (SI units, motion-plane frame): the true measurement
    ``true`` and its ``kin``, the reference ``ref``, the clearance to the true ``surface`` (m,
    ``None`` without one), the applied ``torque`` (N m), the prior's signals (with a prior) and,
    with a sensor model, the ``sensed`` readings."""
    r = ref
    pairs = np.fromiter((true.q1, true.q2, true.dq1, true.dq2, kin.x, kin.z, kin.dx, kin.dz, true.fx, true.fz,
                         r.q1, r.q2, r.dq1, r.dq2, r.ddq1, r.ddq2, r.x1, r.x2, r.dx1, r.dx2, r.ddx1, r.ddx2),
                        float, 22).reshape(11, 2)  # one array, handed out as its rows
    q, dq, p, dp, force, q_d, dq_d, ddq_d, x_d, dx_d, ddx_d = pairs
    info = {
        "time": true.t, "q": q, "dq": dq, "tool_position": p, "tool_velocity": dp,
        "force": force, "normal_force": true.normal_force,
        "q_d": q_d, "dq_d": dq_d, "ddq_d": ddq_d, "x_d": x_d, "dx_d": dx_d, "ddx_d": ddx_d,
        "f_d": r.f_d,
        "phi": kin.phi,
        "clearance": -surface.value_at(kin.x, kin.z) if surface is not None else None,
        "torque": torque,
        "termination": None,
    }
    if prior_signals is not None:
        info["prior_signals"] = prior_signals
    if sensed is not None:
        info["sensed"] = {"q": sensed.q, "dq": sensed.dq, "force": sensed.force, "normal_force": sensed.normal_force}
    return info


__all__ = ["FORCE_INTEGRAL_SCALE", "FORCE_SCALE", "OBS_DIM", "OBS_SLICES", "PHI_SCALE", "POSITION_SCALE",
           "PRIOR_SLICE", "RATE_SCALE", "VELOCITY_SCALE", "Kinematics", "kinematics", "observation", "step_info"]
