"""Parra-Vega & Arimoto orthogonalised position-force control for any number of joints (seed 001, SPEC §3.4).

The law of :mod:`baselines.parra_vega_force` (its docstring states it in full, with the sign
convention and the discretisation) with the n − 1 independent joints ``q_ind`` of the context's
constraint carrying the position task, ``J_φ`` (1×n) the force task, ``Q`` (n×(n−1)) the motion
directions and ``J_φ⁺ᵀ = J_φᵀ/‖J_φ‖²``::

    dq_r  = Q v_p − β J_φ⁺ᵀ v_F,    S = dq − dq_r
    ddq_r = dQ v_p + Q a_p − β [d(J_φ⁺ᵀ)/dt v_F + J_φ⁺ᵀ a_F]
    u     = Y_r θ̂ − K_d S + J_φᵀ (f_d − η ΔF − γ2 sat(S_qF) − η γ2 ∫sat(S_qF))
    dθ̂/dt = −Γ Y_rᵀ S  (gradient)  or  −Γ Y_rᵀ S + Γ Y_wᵀ Γ_w E [sat_w(E)]  (robust, vss)

with the position surfaces S_p, S_qp, S_vp vectors of n − 1 and the force surfaces scalars. The
planar plain-float form is tested equal to this at 1e-12.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import BaseController, lazy_schema, register_ndof
from baselines.ndof.common import (
    constraint_of,
    diagonal,
    initial_theta,
    robot_of,
)
from constrained_envs.robots.constraint import pinv_T_and_dot


class _Surfaces:
    """The integrators and start values of one episode."""

    def __init__(self, n_ind: int) -> None:
        self.int_p = np.zeros(n_ind)  # ∫ sat(S_qp) dt
        self.int_F = 0.0              # ∫ sat(S_qF) dt
        self.dF = 0.0                 # ΔF = ∫ (f_n − f_d) dt
        self.t0: float | None = None
        self.Sp0 = np.zeros(n_ind)


@register_ndof
class ParraVegaForce(BaseController):
    """Orthogonalised adaptive sliding-mode position-force controller, n joints (needs a constraint)."""

    name = "parra_vega_force"
    Gains = lazy_schema("baselines.ndof.gains", "ParraVegaForceGainsN")
    needs_constraint = True

    def _reset(self, context) -> None:
        g = self.gains
        self.robot = robot = robot_of(context)
        self.constraint = constraint_of(context)
        n = robot.n
        self._ind = self.constraint.independent_joints(n)
        self._kd = diagonal(g.K_d, n, "parra_vega_force.K_d")
        self._gw = diagonal(g.Gamma_w, n, "parra_vega_force.Gamma_w")
        self._th = initial_theta(g, robot)
        self._gam = diagonal(g.Gamma, len(self._th), "parra_vega_force.Gamma")
        self._dt = float(context.dt)
        self._dt_gam = self._dt * self._gam  # dt Γ (the gradient step's factor)
        self._no_residual = np.full(n, math.nan)  # E of the gradient estimator (read-only)
        self._no_residual.flags.writeable = False
        self._s = _Surfaces(n - 1)
        self._sig: tuple = ()

    def torque(self, measurement, reference) -> np.ndarray:
        g, r, s, c = self.gains, reference, self._s, self.constraint
        t = measurement.t
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        if s.t0 is None:
            s.t0 = t
        _, J, dJ = c.motion(self.robot, q, dq)  # constraint geometry (SPEC §2)
        Jp, dJp = pinv_T_and_dot(J, dJ)
        ind = self._ind
        e_full, de_full = q - r.q, dq - r.dq
        e, de = e_full[ind], de_full[ind]  # seed 001 eq. (14), the independent joints
        Sp = de + g.alpha * e
        if t == s.t0:
            s.Sp0 = Sp
        Sdp = s.Sp0 * math.exp(-g.kappa * (t - s.t0))
        Sqp = Sp - Sdp
        sat_p = Sqp / (np.abs(Sqp) + g.delta)
        dlam = measurement.normal_force - r.f_d  # seed 001 eq. (15)
        if g.integrate_force_first and t != s.t0:
            s.dF += self._dt * dlam
        SdF = 0.0  # ΔF(t0) = 0: S_dF = ΔF(t0) e^{−η(t−t0)} ≡ 0
        SqF = s.dF - SdF
        sat_F = SqF / (abs(SqF) + g.delta)
        vp = r.dq[ind] - g.alpha * e + Sdp - g.gamma1 * s.int_p  # eq. (10)
        vF = s.dF - SdF + g.gamma2 * s.int_F
        ap = r.ddq[ind] - g.alpha * de - g.kappa * Sdp - g.gamma1 * sat_p
        aF = (dlam if g.force_feedthrough else 0.0) + g.eta * SdF + g.gamma2 * sat_F
        Qvp, dQvp_Qap = c.Q_terms(J, dJ, vp, ap)
        vr = Qvp - (g.beta * vF) * Jp
        ar = dQvp_Qap - g.beta * (vF * dJp + aF * Jp)
        S = dq - vr  # eq. (11)
        Yr = self.robot.regressor(q, dq, vr, ar)
        w_force = g.eta * s.dF + g.gamma2 * sat_F + g.eta * g.gamma2 * s.int_F
        lam_c = r.f_d - w_force
        u = Yr @ self._th - self._kd * S + lam_c * J  # eq. (18)
        Svp, SvF = Sqp + g.gamma1 * s.int_p, SqF + g.gamma2 * s.int_F
        E = self._estimate(q, dq, Yr, S, J, dJ, Jp, dJp, Svp, SvF, sat_p, sat_F, dlam + w_force)
        s.int_p = s.int_p + self._dt * sat_p
        s.int_F += self._dt * sat_F
        if not g.integrate_force_first:
            s.dF += self._dt * dlam
        self._sig = (Sp, Sdp, Sqp, Svp, S, e, E, SqF, SvF, dlam, lam_c)
        return u

    def _estimate(self, q, dq, Yr, S, J, dJ, Jp, dJp, Svp, SvF, sat_p, sat_F, W) -> np.ndarray:
        """Advance θ̂ by one step (eqs. 19, 37, 43); the eq.-(36) residual E (NaN for ``gradient``)."""
        g, th = self.gains, self._th
        grad = Yr.T @ S
        if g.estimator == "gradient":
            self._th = th - self._dt_gam * grad
            return self._no_residual
        # dS on the ideal sliding mode (our reading of eq. 34) and Y_c of eq. (35), without gravity
        c = self.constraint
        a_s = c.dQ_times(J, dJ, Svp) + g.gamma1 * c.Q_times(J, sat_p) + g.beta * (dJp * SvF + g.gamma2 * Jp * sat_F)
        zero = np.zeros_like(q)
        Yc = self.robot.regressor(q, dq, S, a_s) - self.robot.regressor(q, dq, zero, zero)
        E = -self._kd * S - J * W - Yc @ th  # eq. (36): E = Y_w Δθ
        w = self._gw * (E / (np.abs(E) + g.delta_w) if g.estimator == "vss" else E)
        self._th = th + self._dt * self._gam * ((Yr + Yc).T @ w - grad)
        return E

    def signals(self) -> dict[str, float]:
        """Sliding variables (``S_qp1`` …, ``S_qF1``), force error, λ_c, E, and θ̂ after this step."""
        if not self._sig:
            return {}
        names = ("S_p", "S_dp", "S_qp", "S_vp", "S", "delta_q_ind", "E", "S_qF", "S_vF", "force_error", "lambda_c")
        out: dict[str, float] = {}
        for key, values in zip(names, self._sig):
            out.update({f"{key}{i + 1}": float(v) for i, v in enumerate(np.atleast_1d(values))})
        out.update({f"{name}_hat": float(v) for name, v in zip(self.robot.theta_names, self._th)})
        return out


__all__ = ["ParraVegaForce"]
