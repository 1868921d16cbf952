"""Parra-Vega & Arimoto free-motion adaptive sliding-mode controller (seed 002 §2, SPEC §3.3).

Sliding-mode error coordinates (seed 002 eqs. (3)–(4), joint space, rad/s):

    S   = Δdq + α Δq,   S_d = S(t0) exp(−κ (t − t0)),   S_q = S − S_d
    dq_r  = dq_d − α Δq + S_d − γ ∫ sat(S_q) dt
    ddq_r = ddq_d − α Δdq − κ S_d − γ sat(S_q)
    S_r = dq − dq_r = S_q + γ ∫ sat(S_q) dt

with ``sat(s) = s / (|s| + δ)`` elementwise (SPEC notation; the paper's
``sgn`` smoothed as in its simulations). ``S(t0)`` is taken from the first
``torque`` call after ``reset`` and ``t0`` is that call's time.

Control and estimators (Γ is the gain itself: the paper's Γ⁻¹ = 6 is 6 I):

    u = Y_r θ̂ − K_D S_r                                         (eq. (5) / (14))
    gradient (Theorem 1):  dθ̂/dt = −Γ Y_rᵀ S_r                  (eq. (5))
    enhanced (Theorem 2):  dθ̂/dt = −Γ Y_rᵀ S_r − Γ Y_wᵀ P (K_D S_r + Y_c θ̂)   (eq. (15))

with ``Y_r = Y(q, dq, dq_r, ddq_r)``, ``Y_c θ = H γ sat(S_q) + (B0 + C) S_r``
(i.e. ``Y(q, dq, S_r, γ sat(S_q))`` without the gravity columns) and
``Y_w = Y_r + Y_c = Y(q, dq, dq, ddq_d − α Δdq − κ S_d)`` (SPEC §3.3). The
extra Theorem-2 term is the identity ``K_D S_r + Y_c θ̂ = Y_w Δθ − H dS_q/dt``
of the sliding mode, so it is switched on only while the sliding mode holds:
at the steps where ``max_i |S_q,i| <= δ`` (inside the boundary layer).

Parametrisations:

* ``base``: adapt the seven base parameters θ = (θ1..θ5, b1, b2) of SPEC §1.
* ``physical``: adapt p = (m1, m2, b1, b2) with θ = D p (SPEC §4.4), lengths
  and mass distribution known from ``context.model``. With ``k_i = I_i / m_i``
  the model's inertia-per-mass ratio (m², the squared radius of gyration about
  the centre of mass; ``l_i²/12`` for a uniform rod) D is the 7×4 matrix

      θ1 = (lc1² + k1) m1 + l1² m2        θ2 = (lc2² + k2) m2
      θ3 = l1 lc2 m2                      θ4 = lc1 m1 + l1 m2
      θ5 = lc2 m2                         θ6 = b1,   θ7 = b2

  i.e. ``I_i = k_i m_i`` is assumed to scale with the mass (uniform-ish
  links); ``Y_p = Y D`` and ``dp/dt = −Γ Dᵀ (Y_rᵀ S_r [+ Y_wᵀ P (…)])``.
  ``Γ`` then has 4 entries (kg, kg, N m s, N m s per unit drive).

``initial_estimate``: ``model`` starts at the estimated model
(``context.model.theta()``, or its (m1, m2, b1, b2)); ``zero`` starts every
adapted parameter at 0 (seed 002 §4.1). The integral ∫ sat(S_q) dt and the
estimates are integrated with explicit Euler at ``context.dt``: the value at
the start of the step is used for the torque, then advanced.

With ``γ = 0`` and ``S(t0) = 0`` the law is Slotine-Li with ``Λ = α I``
(SPEC §3.3; tested to round-off). Sampled boundary layer (SPEC §3.3): keep
``dt γ λmax(H⁻¹Ĥ) / δ < 2``; at 1 kHz γ = 10 needs δ ≳ 0.05.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import THETA_HAT_KEYS, BaseController, lazy_schema, register
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.params import ArmParams
from constrained_envs.model.planar import regressor_entries, regressor_times, regressor_transpose_times

ESTIMATORS = ("gradient", "enhanced")
INITIAL_ESTIMATES = ("model", "zero")
PARAMETRIZATIONS = ("base", "physical")
#: Names of the physical parameters p adapted with ``parametrization: physical``.
PHYSICAL_NAMES = ("m1", "m2", "b1", "b2")


def physical_map(model: ArmParams) -> np.ndarray:
    """The 7×4 matrix D with ``θ = D (m1, m2, b1, b2)`` for ``model``'s geometry (module doc)."""
    k1 = model.I1 / model.m1  # inertia per mass (m²), SPEC §4.4 "uniform links"
    k2 = model.I2 / model.m2
    l1, lc1, lc2 = model.l1, model.lc1, model.lc2
    return np.array(
        [
            [lc1 * lc1 + k1, l1 * l1, 0.0, 0.0],
            [0.0, lc2 * lc2 + k2, 0.0, 0.0],
            [0.0, l1 * lc2, 0.0, 0.0],
            [lc1, l1, 0.0, 0.0],
            [0.0, lc2, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@register
class ParraVegaFree(BaseController):
    """Adaptive sliding-mode free-motion controller of seed 002 §2 (SPEC §3.3)."""

    name = "parra_vega_free"
    Gains = lazy_schema("baselines.gains", "ParraVegaFreeGains")
    _sig: tuple[float, ...] = ()

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        m = context.model
        self._a1, self._a2 = g.alpha
        self._kappa = g.kappa
        self._gm1, self._gm2 = g.gamma
        self._kd1, self._kd2 = g.K_D
        self._gam = g.Gamma
        self._delta = g.delta
        self._P1, self._P2 = g.P
        self._enhanced = g.estimator == "enhanced"
        self._adapt = g.adapt and any(x > 0.0 for x in g.Gamma)
        self._physical = g.parametrization == "physical"
        self._g = float(m.g)
        self._dt = float(context.dt)
        zero = g.initial_estimate == "zero"
        if self._physical:
            D = physical_map(m)
            # the entries of D used by θ = D p and by Dᵀ w (module docstring)
            self._d11, self._d12 = float(D[0, 0]), float(D[0, 1])
            self._d22, self._d32 = float(D[1, 1]), float(D[2, 1])
            self._d41, self._d42, self._d52 = float(D[3, 0]), float(D[3, 1]), float(D[4, 1])
            self._p = [0.0] * 4 if zero else [float(m.m1), float(m.m2), float(m.b1), float(m.b2)]
            self._th = [0.0] * 7
            self._theta_from_p()
        else:
            self._p = []
            self._th = [0.0] * 7 if zero else [float(x) for x in m.theta()]
        self._int1 = self._int2 = 0.0  # ∫ sat(S_q) dt
        self._S01 = self._S02 = 0.0  # S(t0)
        self._t0 = 0.0
        self._started = False
        self._sig: tuple[float, ...] = ()

    def _theta_from_p(self) -> None:
        """θ̂ = D p̂ (physical parametrisation)."""
        m1, m2, b1, b2 = self._p
        th = self._th
        th[0] = self._d11 * m1 + self._d12 * m2
        th[1] = self._d22 * m2
        th[2] = self._d32 * m2
        th[3] = self._d41 * m1 + self._d42 * m2
        th[4] = self._d52 * m2
        th[5] = b1
        th[6] = b2

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        m, r = measurement, reference
        t, q1, q2, dq1, dq2 = m.t, m.q1, m.q2, m.dq1, m.dq2
        e1, e2 = q1 - r.q1, q2 - r.q2
        de1, de2 = dq1 - r.dq1, dq2 - r.dq2
        al1, al2 = self._a1, self._a2
        gm1, gm2 = self._gm1, self._gm2
        delta = self._delta

        S1, S2 = de1 + al1 * e1, de2 + al2 * e2  # S = Δdq + α Δq
        if not self._started:
            self._S01, self._S02, self._t0 = S1, S2, t
            self._started = True
        decay = math.exp(-self._kappa * (t - self._t0))
        Sd1, Sd2 = self._S01 * decay, self._S02 * decay  # S_d = S(t0) e^{−κ(t−t0)}
        Sq1, Sq2 = S1 - Sd1, S2 - Sd2
        sat1, sat2 = Sq1 / (abs(Sq1) + delta), Sq2 / (abs(Sq2) + delta)
        i1, i2 = self._int1, self._int2
        # seed 002 eq. (3): dq_r = dq_d − α Δq + S_d − γ ∫ sat(S_q)
        vr1 = r.dq1 - al1 * e1 + Sd1 - gm1 * i1
        vr2 = r.dq2 - al2 * e2 + Sd2 - gm2 * i2
        # d/dt of dq_r (SPEC §3.3)
        ad1 = r.ddq1 - al1 * de1 - self._kappa * Sd1  # = ddq_r + γ sat(S_q)
        ad2 = r.ddq2 - al2 * de2 - self._kappa * Sd2
        gs1, gs2 = gm1 * sat1, gm2 * sat2
        ar1, ar2 = ad1 - gs1, ad2 - gs2
        Sr1, Sr2 = dq1 - vr1, dq2 - vr2  # S_r = dq − dq_r

        c1, c2, s2 = math.cos(q1), math.cos(q2), math.sin(q2)
        gc1, gc12 = self._g * c1, self._g * math.cos(q1 + q2)
        yr = regressor_entries(c2, s2, dq1, dq2, vr1, vr2, ar1, ar2)
        th = self._th
        y1, y2 = regressor_times(yr, gc1, gc12, vr1, vr2, ar1, th)
        u1, u2 = y1 - self._kd1 * Sr1, y2 - self._kd2 * Sr2  # u = Y_r θ̂ − K_D S_r   (seed 002 eq. (5))

        active = False
        if self._adapt:
            w0, w1, w2, w3, w4, w5, w6 = regressor_transpose_times(yr, gc1, gc12, vr1, vr2, ar1, Sr1, Sr2)  # Y_rᵀ S_r
            if self._enhanced and abs(Sq1) <= delta and abs(Sq2) <= delta:
                # Theorem 2, eq. (15): + Y_wᵀ P (K_D S_r + Y_c θ̂)
                active = True
                yc = regressor_entries(c2, s2, dq1, dq2, Sr1, Sr2, gs1, gs2)
                yc1, yc2 = regressor_times(yc, 0.0, 0.0, Sr1, Sr2, gs1, th)
                z1 = self._P1 * (self._kd1 * Sr1 + yc1)
                z2 = self._P2 * (self._kd2 * Sr2 + yc2)
                yw = regressor_entries(c2, s2, dq1, dq2, dq1, dq2, ad1, ad2)  # Y_w
                x0, x1, x2, x3, x4, x5, x6 = regressor_transpose_times(yw, gc1, gc12, dq1, dq2, ad1, z1, z2)
                w0, w1, w2, w3, w4, w5, w6 = w0 + x0, w1 + x1, w2 + x2, w3 + x3, w4 + x4, w5 + x5, w6 + x6
            dt, G = self._dt, self._gam
            if self._physical:
                # dp/dt = −Γ Dᵀ w, then θ̂ = D p̂
                p = self._p
                p[0] -= dt * G[0] * (self._d11 * w0 + self._d41 * w3)
                p[1] -= dt * G[1] * (self._d12 * w0 + self._d22 * w1 + self._d32 * w2
                                     + self._d42 * w3 + self._d52 * w4)
                p[2] -= dt * G[2] * w5
                p[3] -= dt * G[3] * w6
                self._theta_from_p()
            else:
                th[0] -= dt * G[0] * w0
                th[1] -= dt * G[1] * w1
                th[2] -= dt * G[2] * w2
                th[3] -= dt * G[3] * w3
                th[4] -= dt * G[4] * w4
                th[5] -= dt * G[5] * w5
                th[6] -= dt * G[6] * w6

        self._int1 = i1 + self._dt * sat1  # ∫ sat(S_q) dt, explicit Euler
        self._int2 = i2 + self._dt * sat2
        self._sig = (e1, e2, de1, de2, S1, S2, Sd1, Sd2, Sq1, Sq2, Sr1, Sr2, i1, i2,
                     1.0 if active else 0.0)
        return np.array((u1, u2))

    def signals(self) -> dict[str, float]:
        """Errors, sliding variables (rad/s), ∫sat (s), θ̂ (and p̂) after this step's update."""
        if not self._sig:
            return {}
        names = ("delta_q1", "delta_q2", "delta_dq1", "delta_dq2", "S1", "S2", "S_d1", "S_d2",
                 "S_q1", "S_q2", "S_r1", "S_r2", "int_sat1", "int_sat2", "enhanced_active")
        out = dict(zip(names, self._sig, strict=True))
        out.update(zip(THETA_HAT_KEYS, self._th, strict=True))
        if self._physical:
            out.update(zip(("p_" + n for n in PHYSICAL_NAMES), self._p, strict=True))
        return out

    @property
    def theta_hat(self) -> np.ndarray:
        """Current estimate θ̂ (7,), order of ``THETA_NAMES``."""
        return np.array(self._th)
