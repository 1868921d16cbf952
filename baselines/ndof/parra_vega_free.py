"""Parra-Vega & Arimoto free-motion adaptive sliding mode for any number of joints (seed 002 §2, SPEC §3.3).

The law of :mod:`baselines.parra_vega_free` (whose docstring states it in full) with vectors of n::

    S = Δdq + α Δq,  S_d = S(t0) e^{−κ(t−t0)},  S_q = S − S_d,  sat(s) = s/(|s| + δ)
    dq_r = dq_d − α Δq + S_d − γ ∫sat(S_q),   ddq_r = ddq_d − α Δdq − κ S_d − γ sat(S_q)
    S_r = dq − dq_r,   u = Y_r θ̂ − K_D S_r,   dθ̂/dt = −Γ Y_rᵀ S_r  [− Γ Y_wᵀ P (K_D S_r + Y_c θ̂)]

``Y_c θ̂ = Y(q, dq, S_r, γ sat(S_q)) θ̂`` without its gravity part ``Y(q, dq, 0, 0) θ̂``;
``Y_w = Y(q, dq, dq, ddq_d − α Δdq − κ S_d)``; the Theorem-2 term acts while every
``|S_q,i| ≤ δ``. ``physical``: θ = D p with p the bodies' masses and the viscous
frictions, D from the estimated arm (:func:`physical_map`); ``dp/dt = −Γ Dᵀ (…)``.
The planar plain-float form is tested equal to this at 1e-12.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import BaseController, lazy_schema, register_ndof
from baselines.ndof.common import diagonal, robot_of
from baselines.parra_vega_free import physical_map as planar_map
from constrained_envs.robots.base import RobotModel


def physical_map(context, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """``(D, p_model)``: θ = D p for the physical parameters p of the context's arm, and p of the estimate.

    Planar arm: p = (m1, m2, b1, b2) and D of :func:`baselines.parra_vega_free.physical_map`. An arm of
    bodies (the pinocchio θ: 10 per body, then n frictions): p = (each body's mass, each friction), D
    holding each body's θ per unit mass (its centre of mass and radii of gyration kept) and I for the
    frictions."""
    model = getattr(context, "model", None)
    if model is not None:
        return planar_map(model), np.array([model.m1, model.m2, model.b1, model.b2], dtype=float)
    theta, n = robot.theta(), robot.n
    D = np.zeros((len(theta), 2 * n))
    for i in range(n):
        body = theta[10 * i:10 * i + 10]
        D[10 * i:10 * i + 10, i] = body / body[0]
    D[10 * n:, n:] = np.eye(n)
    return D, np.concatenate([theta[0:10 * n:10], theta[10 * n:]])


@register_ndof
class ParraVegaFree(BaseController):
    """Adaptive sliding-mode free-motion controller of seed 002, n joints."""

    name = "parra_vega_free"
    Gains = lazy_schema("baselines.ndof.gains", "ParraVegaFreeGainsN")

    def _reset(self, context) -> None:
        g = self.gains
        self.robot = robot = robot_of(context)
        n = robot.n
        self._alpha = diagonal(g.alpha, n, "parra_vega_free.alpha")
        self._gm = diagonal(g.gamma, n, "parra_vega_free.gamma")
        self._kd = diagonal(g.K_D, n, "parra_vega_free.K_D")
        self._P = diagonal(g.P, n, "parra_vega_free.P")
        zero = g.initial_estimate == "zero"
        self._physical = g.parametrization == "physical"
        if self._physical:
            self._D, p = physical_map(context, robot)
            self._p = np.zeros_like(p) if zero else p
            self._th = self._D @ self._p
        else:
            self._th = np.zeros(len(robot.theta())) if zero else robot.theta()
        adapted = len(self._p) if self._physical else len(self._th)
        self._gam = diagonal(g.Gamma, adapted, "parra_vega_free.Gamma")
        self._adapt = g.adapt and bool(np.any(self._gam > 0))
        self._enhanced = g.estimator == "enhanced"
        self._dt = float(context.dt)
        self._int = np.zeros(n)
        self._S0: np.ndarray | None = None
        self._t0 = 0.0
        self._sig: dict[str, np.ndarray] = {}

    def torque(self, measurement, reference) -> np.ndarray:
        g, r = self.gains, reference
        t = measurement.t
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        e, de = q - r.q, dq - r.dq
        S = de + self._alpha * e
        if self._S0 is None:
            self._S0, self._t0 = S, t
        Sd = self._S0 * math.exp(-g.kappa * (t - self._t0))
        Sq = S - Sd
        sat = Sq / (np.abs(Sq) + g.delta)
        vr = r.dq - self._alpha * e + Sd - self._gm * self._int  # seed 002 eq. (3)
        ad = r.ddq - self._alpha * de - g.kappa * Sd
        gs = self._gm * sat
        ar = ad - gs
        Sr = dq - vr
        robot, th = self.robot, self._th
        Yr = robot.regressor(q, dq, vr, ar)
        u = Yr @ th - self._kd * Sr  # seed 002 eq. (5)
        active = False
        if self._adapt:
            w = Yr.T @ Sr
            if self._enhanced and bool(np.all(np.abs(Sq) <= g.delta)):  # Theorem 2, eq. (15)
                active = True
                yc = robot.regressor(q, dq, Sr, gs) @ th - robot.regressor(q, dq, np.zeros_like(q),
                                                                          np.zeros_like(q)) @ th
                w = w + robot.regressor(q, dq, dq, ad).T @ (self._P * (self._kd * Sr + yc))
            if self._physical:
                self._p = self._p - self._dt * self._gam * (self._D.T @ w)
                self._th = self._D @ self._p
            else:
                self._th = th - self._dt * self._gam * w
        self._int = self._int + self._dt * sat  # ∫ sat(S_q) dt, explicit Euler
        self._sig = {"delta_q": e, "delta_dq": de, "S": S, "S_d": Sd, "S_q": Sq, "S_r": Sr,
                     "enhanced_active": np.array([1.0 if active else 0.0])}
        return u

    def signals(self) -> dict[str, float]:
        """Errors and sliding variables per joint (``S_q1`` …), ``enhanced_active1``, θ̂ after this step."""
        out: dict[str, float] = {}
        for key, values in self._sig.items():
            out.update({f"{key}{i + 1}": float(v) for i, v in enumerate(values)})
        if out:
            out.update({f"{name}_hat": float(v) for name, v in zip(self.robot.theta_names, self._th)})
        return out

    @property
    def theta_hat(self) -> np.ndarray:
        return self._th.copy()


__all__ = ["ParraVegaFree", "physical_map"]
