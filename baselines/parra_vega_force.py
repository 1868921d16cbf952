"""Parra-Vega & Arimoto orthogonalised adaptive sliding-mode position-force control.

Seed 001 eqs. (10)–(19), (37), (43), written in the unit-gradient convention of
SPEC §2/§3.4 (φ negative on the robot's side, ``f_n ≥ 0`` the normal force,
``τ_contact = −J_φᵀ f_n``; every force term of the paper changes sign).

Coordinates: joint space (rad, rad/s), the *independent* joint ``i`` of the
context's constraint (``constraint.independent_joint``) carries the position
task, the normal direction ``J_φ`` the force task. ``Q``/``dQ`` (motion
directions), ``J_φ⁺ᵀ = J_φᵀ/‖J_φ‖²`` and its derivative are those of
:mod:`constrained_envs.model.constraints` (computed once per call by
:func:`~constrained_envs.model.planar.constraint_geometry`), evaluated with the controller's estimated arm
(only its lengths matter there). Forces in N, force integrals in
N s, torques in N m.

Errors (SPEC §3.4)::

    S_p  = Δdq_i + α Δq_i,  S_dp = S_p(t0) e^{−κ(t−t0)},  S_qp = S_p − S_dp
    Δλ   = f_n − f_d,  ΔF = ∫Δλ dt,  S_dF = ΔF(t0) e^{−η(t−t0)} (≡ 0: ΔF(t0) = 0),
    S_qF = ΔF − S_dF,  S_vp = S_qp + γ1 ∫sat(S_qp),  S_vF = S_qF + γ2 ∫sat(S_qF)
    v_p  = dq_d,i − α Δq_i + S_dp − γ1 ∫sat(S_qp),   v_F = ΔF − S_dF + γ2 ∫sat(S_qF)
    dq_r = Q v_p − β J_φ⁺ᵀ v_F                                         (eq. 10)
    ddq_r = dQ v_p + Q (ddq_d,i − α Δdq_i − κ S_dp − γ1 sat(S_qp))
            − β [d(J_φ⁺ᵀ)/dt v_F + J_φ⁺ᵀ (Δλ + η S_dF + γ2 sat(S_qF))]
    S    = dq − dq_r = Q S_vp + β J_φ⁺ᵀ S_vF                             (eq. 11)
    u    = Y_r θ̂ − K_d S + J_φᵀ (f_d − η ΔF − γ2 sat(S_qF) − η γ2 ∫sat(S_qF))   (eq. 18)

Estimators (``estimator`` option), with ``Y_r = Y(q, dq, dq_r, ddq_r)``:

* ``"gradient"`` (eq. 19): ``dθ̂/dt = −Γ Y_rᵀ S``.
* ``"robust"`` (eq. 37): ``dθ̂/dt = −Γ Y_rᵀ S + Γ Y_wᵀ Γ_w E``.
* ``"vss"`` (eq. 43): ``dθ̂/dt = −Γ Y_rᵀ S + Γ Y_wᵀ Γ_w sat_w(E)``.

Our reading of eqs. (34)–(37) (the OCR of eq. 34 is lost): on the ideal
sliding mode (``S_qp = dS_qp = S_qF = dS_qF = 0``) the derivative of ``S`` is
known without accelerations or force derivatives,
``dS* = dQ S_vp + γ1 Q sat(S_qp) + β [d(J_φ⁺ᵀ)/dt S_vF + γ2 J_φ⁺ᵀ sat(S_qF)]``,
so ``H dS + (B0 + C) S = Y_c θ`` with ``Y_c = Y(q, dq, S, dS*)`` *without*
the gravity columns (eq. 35). Adding ``Y_c θ`` to the closed loop
``H dS + (B0 + C + K_d) S = −Y_r Δθ − J_φᵀ (dS_vF + η S_vF)`` (Δθ = θ − θ̂)
gives eq. (36) in this convention::

    Y_w Δθ = E := −K_d S − J_φᵀ (Δλ + η ΔF + γ2 sat(S_qF) + η γ2 ∫sat(S_qF)) − Y_c θ̂,
    Y_w = Y_r + Y_c,

(``dS_vF + η S_vF`` equals the bracket, since ``dS_dF = −η S_dF``), so the
extra term ``Γ Y_wᵀ Γ_w E = Γ Y_wᵀ Γ_w Y_w Δθ`` pulls θ̂ toward θ (eq. 41).
``Γ_w`` is the paper's n×n positive definite matrix (diagonal here). For eq.
(43) the paper's ``sgn`` is replaced by the smooth ``sat_w(E) = E/(|E| + δ_w)``
(elementwise, δ_w in N m), and we place ``Γ_w`` in front of it as in the
paper's eq. (44)–(45) (``Ψ = γ γ_w`` with ``Γ = γ I``, ``Γ_w = γ_w I``).

Discretisation: called once per physics step ``dt``. The force integral
``ΔF`` integrates the *measurement*: by default (``integrate_force_first``)
the sample of step k ≥ 1 is added before it is used (right rectangle,
``ΔF(t_k) = Σ_{j=1..k} Δλ_j dt``, so ``ΔF(t0) = 0``), so no sample waits a
step. The internal integrals ``∫sat(S_qp)``, ``∫sat(S_qF)``
and θ̂ advance by explicit Euler after the torque is computed. The torque
depends on the measured ``f_n`` of the same step through ``Δλ`` in ``ddq_r``
(affine) and, by default, through ``dt Δλ`` inside ``ΔF`` (smooth, via
``sat``); the ideal simulation solves this algebraic loop by secant
iteration (see :mod:`constrained_envs.ideal_plant`). ``t0`` is the time of the first
call after :meth:`reset`.

Measured limit (SPEC §3.4): the ``J_φ⁺ᵀ Δλ`` feed-through closes an algebraic
force loop of gain ≈ β m_n Ĥ/H (≈ 38 at β = 5): it converges only when the
force is solved together with the torque; with a force one step old β must be
≤ 0.05, or ≤ 0.2 with ``force_feedthrough=False`` (drops ``Δλ`` from ddq_r).
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import THETA_HAT_KEYS, lazy_schema, register
from baselines.common import ConstrainedAdaptiveController, sat
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.planar import (
    constraint_geometry,
    constraint_pinv,
    regressor_entries,
    regressor_times,
    regressor_transpose_times,
)

ESTIMATORS = ("gradient", "robust", "vss")


@register
class ParraVegaForce(ConstrainedAdaptiveController):
    """Orthogonalised adaptive sliding-mode position-force controller (seed 001, SPEC §3.4).

    Needs a constraint (``ValueError`` at reset otherwise). θ̂ starts at the
    estimated model's ``context.model.theta()``,
    or ``initial_theta`` when given.
    """

    name = "parra_vega_force"
    Gains = lazy_schema("baselines.gains", "ParraVegaForceGains")

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        self._reset_common(context)
        self._kd = g.K_d
        self._gw = g.Gamma_w
        self._int_sat_p = 0.0  # ∫ sat(S_qp) dt (rad/s · s)
        self._int_sat_F = 0.0  # ∫ sat(S_qF) dt (s)
        self._dF = 0.0  # ΔF = ∫ (f_n − f_d) dt (N s)
        self._t0: float | None = None
        self._Sp0 = 0.0
        self._dF0 = 0.0  # ΔF(t0) = 0 by definition of ΔF
        self._last: tuple[float, ...] | None = None

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        g = self.gains
        m, r = measurement, reference
        t, q1, q2, dq1, dq2 = m.t, m.q1, m.q2, m.dq1, m.dq2
        if self._t0 is None:
            self._t0 = t

        # constraint geometry (SPEC §2): J_φ, dJ_φ, Q, dQ, J_φ⁺ᵀ, d(J_φ⁺ᵀ)/dt
        _, J1, J2, dJ1, dJ2, Q1, Q2, dQ1, dQ2 = constraint_geometry(self._surface, self._l1, self._l2,
                                                                    q1, q2, dq1, dq2)
        Jp1, Jp2, dJp1, dJp2 = constraint_pinv(J1, J2, dJ1, dJ2)
        qi, dqi, qdi, dqdi, ddqdi = (q1, dq1, r.q1, r.dq1, r.ddq1) if self._i == 0 else (q2, dq2, r.q2, r.dq2, r.ddq2)
        e, de = qi - qdi, dqi - dqdi  # position errors of the independent joint, seed 001 eq. (14)
        Sp, Sdp, Sqp, sat_p = self._position_surface(t, e, de)
        f_d = r.f_d
        dlam = m.normal_force - f_d
        SdF, SqF, sat_F = self._force_surface(t, dlam)

        # nominal reference, seed 001 eq. (10) and its derivative (SPEC §3.4)
        vp = dqdi - g.alpha * e + Sdp - g.gamma1 * self._int_sat_p
        vF = self._dF - SdF + g.gamma2 * self._int_sat_F
        ap = ddqdi - g.alpha * de - g.kappa * Sdp - g.gamma1 * sat_p
        aF = (dlam if g.force_feedthrough else 0.0) + g.eta * SdF + g.gamma2 * sat_F
        b = g.beta
        vr1 = Q1 * vp - b * Jp1 * vF
        vr2 = Q2 * vp - b * Jp2 * vF
        ar1 = dQ1 * vp + Q1 * ap - b * (dJp1 * vF + Jp1 * aF)
        ar2 = dQ2 * vp + Q2 * ap - b * (dJp2 * vF + Jp2 * aF)
        S1, S2 = dq1 - vr1, dq2 - vr2  # eq. (11)

        # control, seed 001 eq. (18) in the SPEC §3.4 sign convention
        c2, s2 = math.cos(q2), math.sin(q2)
        gc1, gc12 = self._g * math.cos(q1), self._g * math.cos(q1 + q2)
        yr = regressor_entries(c2, s2, dq1, dq2, vr1, vr2, ar1, ar2)
        th = self._th
        yth1, yth2 = regressor_times(yr, gc1, gc12, vr1, vr2, ar1, th)
        w_force = g.eta * self._dF + g.gamma2 * sat_F + g.eta * g.gamma2 * self._int_sat_F
        lam_c = f_d - w_force
        kd1, kd2 = self._kd
        u1 = yth1 - kd1 * S1 + J1 * lam_c
        u2 = yth2 - kd2 * S2 + J2 * lam_c

        Svp = Sqp + g.gamma1 * self._int_sat_p
        SvF = SqF + g.gamma2 * self._int_sat_F
        sliding = (c2, s2, dq1, dq2, Svp, SvF, sat_p, sat_F, dlam + w_force)
        dth, E1, E2 = self._estimator_rate(yr, (gc1, gc12), (vr1, vr2, ar1), (S1, S2), (J1, J2),
                                           (Q1, Q2, dQ1, dQ2, Jp1, Jp2, dJp1, dJp2), sliding)

        # advance the integrators by one physics step (explicit Euler)
        dt = self._dt
        self._th = [a + dt * d for a, d in zip(th, dth)]
        self._int_sat_p += dt * sat_p
        self._int_sat_F += dt * sat_F
        if not g.integrate_force_first:
            self._dF += dt * dlam
        self._last = (Sp, Sqp, Sdp, SqF, Svp, SvF, S1, S2, dlam, lam_c, e, E1, E2, *th)
        return np.array((u1, u2))

    def _position_surface(self, t: float, e: float, de: float) -> tuple[float, float, float, float]:
        """``(S_p, S_dp, S_qp, sat(S_qp))`` of the independent joint (seed 001 eq. 14; S_p(t0) taken at t0)."""
        g = self.gains
        Sp = de + g.alpha * e
        if t == self._t0:
            self._Sp0 = Sp
        Sdp = self._Sp0 * math.exp(-g.kappa * (t - self._t0))
        Sqp = Sp - Sdp
        return Sp, Sdp, Sqp, sat(Sqp, g.delta)

    def _force_surface(self, t: float, dlam: float) -> tuple[float, float, float]:
        """``(S_dF, S_qF, sat(S_qF))`` after adding this step's force sample (seed 001 eq. 15)."""
        g = self.gains
        if g.integrate_force_first and t != self._t0:  # ΔF(t_k) includes this step's sample
            # Right rectangle, ΔF(t_k) = Σ_{j=1..k} Δλ_j dt: ΔF(t0) = 0, so the sample at t0
            # (in PyBullet the force sensor's 0 before the first physics step) is not added.
            self._dF += self._dt * dlam
        SdF = self._dF0 * math.exp(-g.eta * (t - self._t0))
        SqF = self._dF - SdF
        return SdF, SqF, sat(SqF, g.delta)

    def _estimator_rate(self, yr, grav, ref, S, J, geometry, sliding) -> tuple[list[float], float, float]:
        """``dθ̂/dt`` of eqs. (19), (37), (43) and the eq.-(36) residual ``(E1, E2)`` (NaN for ``gradient``)."""
        g = self.gains
        gc1, gc12 = grav
        vr1, vr2, ar1 = ref
        S1, S2 = S
        J1, J2 = J
        Q1, Q2, dQ1, dQ2, Jp1, Jp2, dJp1, dJp2 = geometry
        c2, s2, dq1, dq2, Svp, SvF, sat_p, sat_F, W = sliding
        grad = regressor_transpose_times(yr, gc1, gc12, vr1, vr2, ar1, S1, S2)
        Gam = g.Gamma
        if g.estimator == "gradient":
            return [-G * y for G, y in zip(Gam, grad)], math.nan, math.nan
        # dS on the ideal sliding mode (our reading of eq. 34)
        b = g.beta
        as1 = dQ1 * Svp + g.gamma1 * Q1 * sat_p + b * (dJp1 * SvF + g.gamma2 * Jp1 * sat_F)
        as2 = dQ2 * Svp + g.gamma1 * Q2 * sat_p + b * (dJp2 * SvF + g.gamma2 * Jp2 * sat_F)
        yc = regressor_entries(c2, s2, dq1, dq2, S1, S2, as1, as2)  # eq. (35), no gravity
        yc1, yc2 = regressor_times(yc, 0.0, 0.0, S1, S2, as1, self._th)
        kd1, kd2 = self._kd
        E1 = -kd1 * S1 - J1 * W - yc1  # eq. (36): E = Y_w Δθ, W = dS_vF + η S_vF
        E2 = -kd2 * S2 - J2 * W - yc2
        if g.estimator == "vss":
            w1, w2 = self._gw[0] * sat(E1, g.delta_w), self._gw[1] * sat(E2, g.delta_w)
        else:
            w1, w2 = self._gw[0] * E1, self._gw[1] * E2
        yw = (yr[0] + yc[0], yr[1] + yc[1], yr[2] + yc[2])  # Y_w = Y_r + Y_c
        rob = regressor_transpose_times(yw, gc1, gc12, vr1 + S1, vr2 + S2, ar1 + as1, w1, w2)
        return [G * (x - y) for G, x, y in zip(Gam, rob, grad)], E1, E2

    def signals(self) -> dict[str, float]:
        """Signals of the last call.

        ``S_p, S_dp, S_qp, S_vp`` (rad/s), ``S_qF, S_vF`` (N s), ``S1, S2``
        (rad/s), ``force_error`` Δλ and ``lambda_c`` (the bracket of eq. 18,
        N), ``delta_q_ind`` (rad), ``E1, E2`` (eq. 36, N m) and θ̂ under
        ``theta1_hat`` … ``b2_hat``; all at the call (before the update).
        """
        if self._last is None:
            return {}
        Sp, Sqp, Sdp, SqF, Svp, SvF, S1, S2, dlam, lam_c, e, E1, E2, *th = self._last
        out = {
            "S_p": Sp,
            "S_dp": Sdp,
            "S_qp": Sqp,
            "S_qF": SqF,
            "S_vp": Svp,
            "S_vF": SvF,
            "S1": S1,
            "S2": S2,
            "force_error": dlam,
            "lambda_c": lam_c,
            "E1": E1,  # eq. (36) residual E = Y_w Δθ (N m; NaN for "gradient")
            "E2": E2,
            "delta_q_ind": e,
        }
        out.update(zip(THETA_HAT_KEYS, th, strict=True))
        return out
