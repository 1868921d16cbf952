"""Shared definitions of the simulation tests (``test_sim_physics.py``, ``test_sim_interface.py``):
the test arms and the wall and circle surfaces. The ``sims`` fixture is in ``conftest.py``."""

from __future__ import annotations

import math

from spec_arm import SPEC_ARM, spec_arm

from constrained_envs.model import CircleConstraint, PlaneConstraint

WALL_POLISH = SPEC_ARM
POINT_MASS = spec_arm(l1=1, l2=0.8, lc1=1, lc2=0.8, m1=0.5, m2=0.5, I1=0, I2=0)
PAYLOAD = spec_arm(l1=1, l2=1, lc1=0.5, lc2=1.0, m1=0.9, m2=3.0, I1=0.075, I2=0.4, g=0)
FREE_MOTION = spec_arm(
    l1=1, l2=0.8, lc1=0.5, lc2=0.4, m1=4, m2=2, I1=4 / 12, I2=2 * 0.64 / 12, b1=2, b2=2
)

X_W = 1.2
WALL = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 0.0), distance=X_W)
R_CIRCLE = math.sqrt(1 + 0.64 + 1.6 * math.cos(math.radians(80)))
CIRCLE = CircleConstraint(dependent_joint=1, offset=0.0, radius=R_CIRCLE)
