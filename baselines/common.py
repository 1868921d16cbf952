"""What several baselines share: the gain types of their ``Gains`` schemas, θ̂(t0), ``sat`` and
the reset of the adaptive controllers on a constraint.

The plain-float kinematics, regressor and constraint geometry the controllers
compute with are the environment's own (:mod:`constrained_envs.model.planar`).
"""

from __future__ import annotations

from typing import Any

from baselines.base import BaseController
from constrained_envs.interfaces import ControllerContext
from constrained_envs.model.params import THETA_NAMES
from constrained_envs.schema import real, vector

#: Largest gain of any kind accepted: far above every tuned value (computed torque's K_P is 60000).
MAX_GAIN = 1e7


def gain(unit: str = "", zero: bool = False) -> Any:
    """A finite scalar gain in ``(0, MAX_GAIN]`` (``[0, MAX_GAIN]`` with ``zero``)."""
    return real(0.0, MAX_GAIN, low_open=not zero, unit=unit)


def gain_vector(n: int = 2, unit: str = "", zero: bool = False) -> Any:
    """A diagonal gain: ``n`` entries in ``(0, MAX_GAIN]`` (``[0, ...]`` with ``zero``), or one for all."""
    return vector(n, 0.0, MAX_GAIN, low_open=not zero, unit=unit)


def adaptation_gain() -> Any:
    """Γ as 7 diagonal entries (a scalar broadcasts), each ≥ 0.

    A zero entry freezes that base parameter (e.g. the friction b1, b2 of an
    arm without joint friction); ``0`` turns adaptation off.
    """
    return gain_vector(len(THETA_NAMES), zero=True)


#: θ̂(0): ``None`` (start at the estimated model) or 7 finite base parameters (θ1..θ5, b1, b2).
InitialTheta = vector(7, -1e6, 1e6, broadcast=False, nullable=True)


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


__all__ = ["MAX_GAIN", "ConstrainedAdaptiveController", "InitialTheta", "adaptation_gain", "gain", "gain_vector",
           "initial_estimate", "sat"]
