"""Shared helpers of the scenario tests (``test_scenarios_loading.py``, ``test_scenarios_effects.py``):
a recording controller, an exact-model wall-sliding controller and a one-episode runner."""

from __future__ import annotations

import numpy as np

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model import (
    coriolis_matrix,
    gravity_torque,
    jacobian,
    mass_matrix,
    tool_position,
    tool_velocity,
)
from constrained_envs.model.params import ArmParams


class Recorder:
    """A controller that records what it is given; ``inner`` (or zero) gives the torque."""

    def __init__(self, inner=None):
        self.inner = inner
        self.contexts: list[ControllerContext] = []
        self.measurements: list[Measurement] = []

    def reset(self, context: ControllerContext) -> None:
        self.contexts.append(context)
        self.measurements = []
        if self.inner is not None:
            self.inner.reset(context)

    def torque(self, m: Measurement, r: Reference) -> np.ndarray:
        self.measurements.append(m)
        return self.inner.torque(m, r) if self.inner is not None else np.zeros(2)

    def signals(self) -> dict[str, float]:
        return {}


class WallSlide:
    """Exact-model feed-forward along the WallPolish reference, pressing with ``press``
    N (a number or a function of t), with a tangential PD (the test's controller: it is
    given the true arm)."""

    def __init__(self, arm: ArmParams, press=20.0):
        self.arm = arm
        self.press = press if callable(press) else (lambda t: press)

    def reset(self, context: ControllerContext) -> None:
        self.constraint = context.constraint

    def torque(self, m: Measurement, r: Reference) -> np.ndarray:
        a, q, dq = self.arm, m.q, m.dq
        p, dp = tool_position(a, q), tool_velocity(a, q, dq)
        f_t = np.array([0.0, -(2000.0 * (p[1] - r.x[1]) + 100.0 * (dp[1] - r.dx[1]))])
        return (mass_matrix(a, q) @ r.ddq + coriolis_matrix(a, q, dq) @ r.dq + gravity_torque(a, q)
                + self.constraint.J_phi(a, q) * self.press(r.t) + jacobian(a, q).T @ f_t)

    def signals(self) -> dict[str, float]:
        return {}


def run(task="FreeMotion", scenario=None, steps=None, action=(0.0, 0.0), seed=0, prior=None, **kw):
    """One episode (or ``steps`` env steps); returns (env, observations, infos). The env is closed."""
    env = ConstrainedArmEnv(task, scenario=scenario, record_trace=True, prior=prior,
                            residual_scale=0.0 if prior is not None else None, **kw)
    obs, info = env.reset(seed=seed)
    observations, infos = [obs], [info]
    n = 0
    while steps is None or n < steps:
        obs, _, term, trunc, info = env.step(np.asarray(action))
        observations.append(obs)
        infos.append(info)
        n += 1
        if term or trunc:
            break
    env.close()
    return env, np.array(observations), infos
