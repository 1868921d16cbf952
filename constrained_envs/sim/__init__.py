"""PyBullet simulation of the planar arm: the only package that imports pybullet.

:class:`ArmSimulation` loads a URDF generated from the model's
:class:`~constrained_envs.model.params.ArmParams` (:func:`arm_urdf`), so that
simulator and numpy model agree by construction, and adds the task's physical
surface (a static box for a :class:`PlaneConstraint`, a static sphere for a
:class:`CircleConstraint`).

Only :mod:`~constrained_envs.sim.arm_sim` imports pybullet, and this package
imports it when :class:`ArmSimulation` is first asked for (the contact model
and the URDF need no simulator).
"""

from __future__ import annotations

from typing import Any

from constrained_envs.sim.contact import ContactModel
from constrained_envs.sim.urdf import Link2Split, arm_urdf, split_link2


def __getattr__(name: str) -> Any:
    if name == "ArmSimulation":
        from constrained_envs.sim.arm_sim import ArmSimulation

        return ArmSimulation
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ArmSimulation", "ContactModel", "Link2Split", "arm_urdf", "split_link2"]
