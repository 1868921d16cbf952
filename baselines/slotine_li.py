"""Slotine-Li adaptive controller (seed 004, SPEC §3.2).

Joint space, sliding surface (seed 004 eqs. (7)–(9)):

    dq_r = dq_d − Λ Δq,   ddq_r = ddq_d − Λ Δdq,   s = dq − dq_r = Δdq + Λ Δq
    u    = Y(q, dq, dq_r, ddq_r) θ̂ − K_D s
    dθ̂/dt = −Γ Yᵀ s

``Γ`` is the adaptation gain itself (the paper writes Γ⁻¹, SPEC §3.2).
Without the sliding surface (``sliding: false``, seed 004 eqs. (3), (5)):
``u = Y(q, dq, dq_d, ddq_d) θ̂ − K_D Δdq − K_P Δq``, ``dθ̂/dt = −Γ Yᵀ Δdq``,
which is the same code with ``Λ = 0`` plus the ``K_P`` term.

Cartesian form (``space: cartesian``, seed 004 §3, non-redundant arm away from
singularities, no inverse kinematics): with ``Δx = p(q) − x_d`` and
``Δdx = J_x dq − dx_d`` in the motion plane (m, m/s),

    dq_r  = J_x⁻¹ (dx_d − Λ Δx),   ddq_r = J_x⁻¹ (ddx_d − Λ Δdx − dJ_x dq_r)

with ``dJ_x`` along the measured ``dq``; ``s = dq − dq_r = J_x⁻¹ (Δdx + Λ Δx)``
and the same ``u`` and adaptation law. Λ (1/s) is then a task-space gain,
``K_D`` stays a joint-space gain on ``s``; without the sliding surface the
position term is ``−K_P J_x⁻¹ Δx`` (the joint-space image of Δx).

Optional robust term (seed 004 §2.3.3): ``u −= k sat(s/Φ)`` with ``sat`` the
clip to [−1, 1] (elementwise). Inside the boundary layer adaptation is frozen:
with ``k > 0`` the law is driven by the dead-zoned ``s_Δ = s − Φ sat(s/Φ)``
(zero inside the layer, continuous at its edge; Slotine & Coetsee 1986).

θ̂ starts at ``context.model.theta()`` (the *estimated* model, SPEC §3) and
is integrated with explicit Euler at ``context.dt``; per SPEC §3.2 Euler at
1 ms goes unstable for Γ ≳ 1000 I on PayloadTracking.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import THETA_HAT_KEYS, BaseController, lazy_schema, register
from baselines.common import initial_estimate
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.planar import regressor_entries, regressor_times, tool_kinematics

SPACES = ("joint", "cartesian")


@register
class SlotineLi(BaseController):
    """Slotine-Li adaptive controller, joint or Cartesian form (SPEC §3.2)."""

    name = "slotine_li"
    Gains = lazy_schema("baselines.gains", "SlotineLiGains")
    _sig: tuple[float, ...] = ()

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        m = context.model
        # Λ = 0 turns the sliding form into the no-sliding-surface variant (seed 004 eq. (3)).
        self._lam1, self._lam2 = g.Lambda if g.sliding else (0.0, 0.0)
        self._kd1, self._kd2 = g.K_D
        self._kp1, self._kp2 = g.K_P if not g.sliding else (0.0, 0.0)
        self._gam = g.Gamma
        self._k1, self._k2 = g.k
        self._phi1, self._phi2 = g.Phi
        self._robust = g.k[0] > 0.0 or g.k[1] > 0.0
        self._adapt = g.adapt and any(x > 0.0 for x in g.Gamma)
        self._cart = g.space == "cartesian"
        self._g = float(m.g)
        self._l1, self._l2 = float(m.l1), float(m.l2)
        self._dt = float(context.dt)
        self._th = initial_estimate(self.gains, context)  # θ̂(0): estimated model (SPEC §3) or initial_theta
        self._sig: tuple[float, ...] = ()

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        m, r = measurement, reference
        q1, q2, dq1, dq2 = m.q1, m.q2, m.dq1, m.dq2
        e1, e2 = q1 - r.q1, q2 - r.q2
        de1, de2 = dq1 - r.dq1, dq2 - r.dq2
        lam1, lam2 = self._lam1, self._lam2
        c2, s2 = math.cos(q2), math.sin(q2)

        if not self._cart:
            # seed 004 eq. (7): dq_r = dq_d − Λ Δq, ddq_r = ddq_d − Λ Δdq
            vr1 = r.dq1 - lam1 * e1
            vr2 = r.dq2 - lam2 * e2
            ar1 = r.ddq1 - lam1 * de1
            ar2 = r.ddq2 - lam2 * de2
            ep1, ep2 = e1, e2
            ex = ez = 0.0
        else:
            # seed 004 §3: dq_r = J⁻¹(dx_d − Λ Δx), ddq_r = J⁻¹(ddx_d − Λ Δdx − dJ dq_r), dJ along the measured dq
            x, z, j11, j12, j21, j22, dj11, dj12, dj21, dj22 = tool_kinematics(self._l1, self._l2, q1, q2, dq1, dq2)
            det = self._l1 * self._l2 * s2  # det J_x
            if abs(det) < 1e-9:
                raise ValueError(
                    f"slotine_li (cartesian) at a kinematic singularity: q2 = {q2:.3g} rad"
                )
            ex, ez = x - r.x1, z - r.x2
            dex = j11 * dq1 + j12 * dq2 - r.dx1
            dez = j21 * dq1 + j22 * dq2 - r.dx2
            w1 = r.dx1 - lam1 * ex
            w2 = r.dx2 - lam2 * ez
            vr1 = (j22 * w1 - j12 * w2) / det
            vr2 = (j11 * w2 - j21 * w1) / det
            b1 = r.ddx1 - lam1 * dex - (dj11 * vr1 + dj12 * vr2)
            b2 = r.ddx2 - lam2 * dez - (dj21 * vr1 + dj22 * vr2)
            ar1 = (j22 * b1 - j12 * b2) / det
            ar2 = (j11 * b2 - j21 * b1) / det
            ep1 = (j22 * ex - j12 * ez) / det  # J⁻¹ Δx, used by K_P only
            ep2 = (j11 * ez - j21 * ex) / det

        sv1, sv2 = dq1 - vr1, dq2 - vr2  # s = dq − dq_r
        g = self._g
        gc1, gc12 = g * math.cos(q1), g * math.cos(q1 + q2)
        y = regressor_entries(c2, s2, dq1, dq2, vr1, vr2, ar1, ar2)
        a12, y13, y23 = y
        th = self._th
        y1, y2 = regressor_times(y, gc1, gc12, vr1, vr2, ar1, th)
        # u = Y(q, dq, dq_r, ddq_r) θ̂ − K_D s   (seed 004 eq. (8))
        u1 = y1 - self._kd1 * sv1 - self._kp1 * ep1
        u2 = y2 - self._kd2 * sv2 - self._kp2 * ep2

        sa1, sa2 = sv1, sv2
        if self._robust:
            # −k sat(s/Φ), sat = clip (seed 004 §2.3.3); adaptation on s_Δ = s − Φ sat(s/Φ)
            r1 = min(1.0, max(-1.0, sv1 / self._phi1))
            r2 = min(1.0, max(-1.0, sv2 / self._phi2))
            u1 -= self._k1 * r1
            u2 -= self._k2 * r2
            sa1 -= self._phi1 * r1
            sa2 -= self._phi2 * r2

        if self._adapt:
            # dθ̂/dt = −Γ Yᵀ s, explicit Euler (seed 004 eq. (9))
            dt, G = self._dt, self._gam
            s12_ = sa1 + sa2
            th[0] -= dt * G[0] * ar1 * sa1
            th[1] -= dt * G[1] * a12 * s12_
            th[2] -= dt * G[2] * (y13 * sa1 + y23 * sa2)
            th[3] -= dt * G[3] * gc1 * sa1
            th[4] -= dt * G[4] * gc12 * s12_
            th[5] -= dt * G[5] * vr1 * sa1
            th[6] -= dt * G[6] * vr2 * sa2

        self._sig = (e1, e2, de1, de2, sv1, sv2, ex, ez)
        return np.array((u1, u2))

    def signals(self) -> dict[str, float]:
        """Δq, Δdq (rad, rad/s), s (rad/s), θ̂ after this step's update; Δx, Δz (m) if Cartesian."""
        if not self._sig:
            return {}
        e1, e2, de1, de2, sv1, sv2, ex, ez = self._sig
        out = {"delta_q1": e1, "delta_q2": e2, "delta_dq1": de1, "delta_dq2": de2,
               "s1": sv1, "s2": sv2}
        if self._cart:
            out["delta_x"] = ex
            out["delta_z"] = ez
        out.update(zip(THETA_HAT_KEYS, self._th, strict=True))
        return out

    @property
    def theta_hat(self) -> np.ndarray:
        """Current estimate θ̂ (7,), order of ``THETA_NAMES``."""
        return np.array(self._th)
