"""Shared setups of the constrained-motion baseline tests (SPEC §3.4–§3.6).

Imported by ``tests/test_baselines_constrained_ideal_sim.py`` (rollouts) and
``tests/test_baselines_constrained_contracts.py`` (reset / gain contracts).
Setups are hard-coded here (SPEC §4.1–§4.3):

* WallPolish: true arm ``SPEC_ARM`` (tests/spec_arm.py), controller's arm +25 % masses and
  inertias, wall x = 1.2 (q2 dependent), ``x_d = (1.2, −0.35 + 0.25 t)``,
  elbow q2 > 0, ``f_d = 20 + 5 sin t``, start on the wall at z = −0.55, dq = 0.
* CircleConstraint: point masses 0.5 kg at the link ends, circle of radius
  ``|p(q2 = 80°)|``, ``q1_d = −90° + 52.5°(1 − cos 1.26 t)``, ``f_d = 2rλ``, λ = 10.
* FineMotion: WallPolish arm, mirror x = 1.2, growth offset δ = 1 mm,
  −10 % masses and inertias, path ``z_d = 0.16 t`` on the growth surface,
  start ΔZ = −0.1 m (path start z = 0 reproduces SPEC §3.5's 9.4 / 1.9 /
  0.45 mm; see the note at ``FINE_Z0``).
"""

from __future__ import annotations

import math

import numpy as np
from spec_arm import SPEC_ARM, spec_arm

from constrained_envs.interfaces import ControllerContext, Reference
from constrained_envs.model import (
    CircleConstraint,
    PlaneConstraint,
    inverse_kinematics,
    jacobian,
    jacobian_dot,
    joint_reference,
    tool_position,
)

DT = 1e-3
ERR25 = {"m1": 0.25, "m2": 0.25, "I1": 0.25, "I2": 0.25}
ERR10 = {"m1": -0.1, "m2": -0.1, "I1": -0.1, "I2": -0.1}
LIMITS = np.array([1e4, 1e4])
WALL = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.0), distance=1.2)
#: FineMotion path start (m). SPEC §4.3 does not give it; z = 0 reproduces the
#: SPEC §3.5 PyBullet numbers (9.4 / 1.9 / 0.45 mm) in the ideal simulation.
FINE_Z0 = 0.0
FINE_DELTA = 1e-3


# ---------------------------------------------------------------------------
# setups
# ---------------------------------------------------------------------------


def wall_setup(error: dict | None = ERR25):
    arm = SPEC_ARM
    est = arm.with_error(error) if error else arm
    ctx = ControllerContext("WallPolish", est, WALL, DT, LIMITS)

    def ref(t: float) -> Reference:
        x, dx, ddx = np.array([1.2, -0.35 + 0.25 * t]), np.array([0.0, 0.25]), np.zeros(2)
        q, dq, ddq = joint_reference(arm, x, dx, ddx, elbow=1)
        return Reference.from_arrays(t, q, dq, ddq, x, dx, ddx, 20.0 + 5.0 * math.sin(t))

    q0 = inverse_kinematics(arm, np.array([1.2, -0.55]), elbow=1)
    return arm, ctx, ref, q0, np.zeros(2)


def circle_setup():
    arm = spec_arm(l1=1.0, l2=0.8, lc1=1.0, lc2=0.8, m1=0.5, m2=0.5, I1=0.0, I2=0.0, g=9.81)
    r = math.sqrt(1.0 + 0.64 + 1.6 * math.cos(math.radians(80.0)))
    circle = CircleConstraint(dependent_joint=1, offset=0.0, radius=r)
    ctx = ControllerContext("CircleConstraint", arm, circle, DT, LIMITS)
    f_d, amp, w = 2.0 * r * 10.0, math.radians(52.5), 1.26

    def ref(t: float) -> Reference:
        q = np.array([-math.pi / 2 + amp * (1.0 - math.cos(w * t)), math.radians(80.0)])
        dq = np.array([amp * w * math.sin(w * t), 0.0])
        ddq = np.array([amp * w * w * math.cos(w * t), 0.0])
        J = jacobian(arm, q)
        x = tool_position(arm, q)
        return Reference.from_arrays(t, q, dq, ddq, x, J @ dq, J @ ddq + jacobian_dot(arm, q, dq) @ dq, f_d)

    return arm, circle, ctx, ref, np.array([-math.pi / 2, math.radians(80.0)]), np.zeros(2)


def fine_setup(error: dict | None = ERR10):
    arm = SPEC_ARM
    est = arm.with_error(error) if error else arm
    growth = PlaneConstraint(dependent_joint=1, offset=FINE_DELTA, normal=(1.0, 0.0),
                             distance=1.2)
    ctx = ControllerContext("FineMotion", est, growth, DT, LIMITS)
    xw = 1.2 - FINE_DELTA

    def ref(t: float) -> Reference:
        x, dx, ddx = np.array([xw, FINE_Z0 + 0.16 * t]), np.array([0.0, 0.16]), np.zeros(2)
        q, dq, ddq = joint_reference(arm, x, dx, ddx, elbow=1)
        return Reference.from_arrays(t, q, dq, ddq, x, dx, ddx, 0.0)

    q0 = inverse_kinematics(arm, np.array([xw, FINE_Z0 - 0.1]), elbow=1)
    return arm, ctx, ref, q0, np.zeros(2)
