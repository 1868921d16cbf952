"""What several baselines share: θ̂(t0), ``sat`` and the reset of the adaptive controllers on a constraint.

The gain schemas and their field types are in :mod:`baselines.gains` (pydantic, imported when a
controller is built).

The plain-float kinematics, regressor and constraint geometry the controllers
compute with are the environment's own (:mod:`constrained_envs.model.planar`).
"""

from __future__ import annotations

from baselines.base import BaseController
from constrained_envs.interfaces import ControllerContext


def initial_estimate(gains: object, context: ControllerContext) -> list[float]:
    """θ̂(t0): ``gains.initial_theta`` when given (e.g. an identification run's estimate,
    seed 000 Remark 3), else the estimated model's ``context.model.theta()``."""
    given = getattr(gains, "initial_theta", None)
    return list(given) if given is not None else [float(x) for x in context.model.theta()]


def sat(s: float, delta: float) -> float:
    """Smooth signum ``s / (|s| + δ)`` (SPEC notation line)."""
    return s / (abs(s) + delta)


class ConstrainedAdaptiveController(BaseController):
    """Shared reset of the adaptive controllers on a constraint (seeds 000 and 001).

    Stores the constraint, its independent joint, the estimated link lengths
    (the geometry's only model parameters), gravity, the physics step and
    θ̂(t0) (:func:`initial_estimate`).
    """

    needs_constraint = True

    def _reset_common(self, context: ControllerContext) -> None:
        self._surface = context.constraint
        self._i = context.constraint.independent_joint
        self._l1, self._l2 = float(context.model.l1), float(context.model.l2)
        self._g = float(context.model.g)
        self._dt = float(context.dt)
        self._th = initial_estimate(self.gains, context)  # θ̂(t0)


__all__ = ["ConstrainedAdaptiveController", "initial_estimate", "sat"]
