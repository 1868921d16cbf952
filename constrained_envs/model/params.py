"""Physical parameters of the planar two-link arm and its base parameters θ.

All quantities are SI: lengths in m, masses in kg, inertias in kg m² about the
link's centre of mass and the joint axis direction (normal to the motion
plane), viscous joint friction in N m s/rad, gravity in m/s² acting along the
negative second axis of the motion plane (0 for a horizontal plane).

The tool at the tip of link 2 is *folded into link 2* (SPEC §6): ``m2``,
``lc2`` and ``I2`` describe link 2 together with its tool. The simulator
splits them again when it writes the URDF.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

#: Names of the base parameters θ in the order of :func:`ArmParams.theta` (SPEC §1).
THETA_NAMES = ("theta1", "theta2", "theta3", "theta4", "theta5", "b1", "b2")

#: Names of the physical parameters a controller's model error can scale.
ERROR_FIELDS = ("m1", "m2", "lc1", "lc2", "I1", "I2", "b1", "b2")


@dataclass(frozen=True)
class ArmParams:
    """Planar 2-link arm, SI units (see module docstring).

    ``lc1``/``lc2`` are centre-of-mass distances from joints 1 and 2 along
    each link. Every field is required: a task's arm comes from its YAML file
    (``configs/tasks/<task>.yaml``), the one place its values live.
    """

    l1: float
    l2: float
    lc1: float
    lc2: float
    m1: float
    m2: float
    I1: float
    I2: float
    b1: float
    b2: float
    g: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"ArmParams.{f.name} must be a finite number, got {value!r}")
        for name in ("l1", "l2", "m1", "m2"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ArmParams.{name} must be > 0, got {getattr(self, name)}")
        for name in ("I1", "I2", "b1", "b2", "g", "lc1", "lc2"):
            if getattr(self, name) < 0:
                raise ValueError(f"ArmParams.{name} must be >= 0, got {getattr(self, name)}")

    def theta(self) -> np.ndarray:
        """Base parameters θ = (θ1..θ5, b1, b2) of SPEC §1 (7,)."""
        return np.array(
            [
                self.m1 * self.lc1**2 + self.m2 * self.l1**2 + self.I1,
                self.m2 * self.lc2**2 + self.I2,
                self.m2 * self.l1 * self.lc2,
                self.m1 * self.lc1 + self.m2 * self.l1,
                self.m2 * self.lc2,
                self.b1,
                self.b2,
            ]
        )

    def with_error(self, error: dict[str, float]) -> ArmParams:
        """Return a copy whose named parameters are scaled by ``1 + error[name]``.

        ``error`` maps names of :data:`ERROR_FIELDS` to fractions (−0.1 is
        10 % too small). This builds a controller's *estimated* model.
        """
        unknown = set(error) - set(ERROR_FIELDS)
        if unknown:
            raise ValueError(
                f"unknown parameter-error field(s) {sorted(unknown)}; allowed: {list(ERROR_FIELDS)}"
            )
        changes = {}
        for name, fraction in error.items():
            if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) \
                    or not math.isfinite(fraction) or fraction <= -1.0:
                raise ValueError(f"parameter error for {name} must be a finite fraction > -1, got {fraction}")
            changes[name] = getattr(self, name) * (1.0 + fraction)
        return replace(self, **changes)

    @property
    def reach(self) -> tuple[float, float]:
        """Inner and outer radius (m) of the annular workspace of the tool centre."""
        return abs(self.l1 - self.l2), self.l1 + self.l2
