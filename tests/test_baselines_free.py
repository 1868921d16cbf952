"""Free-motion baselines in closed loop with the numpy arm model (SPEC §3.1–§3.3, §4.4).

Controllers: ``pd``, ``pd_ff``, ``computed_torque`` (baselines.classic),
``slotine_li`` (baselines.slotine_li), ``parra_vega_free``
(baselines.parra_vega_free). The plant is the numpy model of SPEC §1
integrated with RK4 at dt = 1 ms (a plain-float copy of
``constrained_envs.model.dynamics.rk4_step``, checked against it below), the
controller is called once per step with zero-order hold.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError
from spec_arm import SPEC_ARM, spec_arm

# Importing these modules registers their controllers (the package __init__ also
# imports the constrained-motion controllers written in parallel).
import baselines.classic  # noqa: F401
import baselines.slotine_li  # noqa: F401
from baselines.base import THETA_HAT_KEYS, BaseController, load_gains, make_controller
from baselines.parra_vega_free import physical_map
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model import (
    ArmParams,
    jacobian,
    jacobian_dot,
    regressor,
    rk4_step,
    tool_position,
)

ROOT = Path(__file__).resolve().parents[1]
DT = 1e-3
DEG = 180.0 / math.pi

# --- arms -------------------------------------------------------------------
#: FreeMotion arm (SPEC §4.4, seed 002): lengths of §4.1, uniform links, b = (2, 2), vertical plane.
FREE_ARM = spec_arm(
    l1=1.0, l2=0.8, lc1=0.5, lc2=0.4, m1=4.0, m2=2.0,
    I1=4.0 * 1.0**2 / 12.0, I2=2.0 * 0.8**2 / 12.0, b1=2.0, b2=2.0, g=9.81,
)
#: PayloadTracking arm (SPEC §4.4, seed 004): true and estimated, horizontal plane.
PAYLOAD_TRUE = spec_arm(l1=1.0, l2=1.0, lc1=0.5, lc2=1.0, m1=0.9, m2=3.0, I1=0.075, I2=0.4, g=0.0)
PAYLOAD_EST = spec_arm(l1=1.0, l2=1.0, lc1=0.5, lc2=0.895, m1=0.9, m2=1.9, I1=0.075, I2=0.378,
                        g=0.0)


# --- plant --------------------------------------------------------------------
def make_plant(p: ArmParams) -> Callable[[list[float], float, float], list[float]]:
    """Plain-float RK4 step ``x = [q1, q2, dq1, dq2] -> x(t + DT)`` of SPEC §1 at constant torque."""
    th = p.theta()
    t1, t2, t3, t4, t5, b1, b2 = (float(v) for v in th)
    g = p.g

    def f(q1: float, q2: float, w1: float, w2: float, u1: float, u2: float):
        c2, s2 = math.cos(q2), math.sin(q2)
        h11 = t1 + t2 + 2.0 * t3 * c2
        h12 = t2 + t3 * c2
        h = t3 * s2
        gc12 = g * t5 * math.cos(q1 + q2)
        r1 = u1 - (-h * w2 * w1 - h * (w1 + w2) * w2 + g * t4 * math.cos(q1) + gc12 + b1 * w1)
        r2 = u2 - (h * w1 * w1 + gc12 + b2 * w2)
        det = h11 * t2 - h12 * h12
        return (t2 * r1 - h12 * r2) / det, (h11 * r2 - h12 * r1) / det

    def step(x: list[float], u1: float, u2: float) -> list[float]:
        q1, q2, w1, w2 = x
        a1, a2 = f(q1, q2, w1, w2, u1, u2)
        k2q1, k2q2 = w1 + 0.5 * DT * a1, w2 + 0.5 * DT * a2
        b1_, b2_ = f(q1 + 0.5 * DT * w1, q2 + 0.5 * DT * w2, k2q1, k2q2, u1, u2)
        k3q1, k3q2 = w1 + 0.5 * DT * b1_, w2 + 0.5 * DT * b2_
        c1_, c2_ = f(q1 + 0.5 * DT * k2q1, q2 + 0.5 * DT * k2q2, k3q1, k3q2, u1, u2)
        k4q1, k4q2 = w1 + DT * c1_, w2 + DT * c2_
        d1_, d2_ = f(q1 + DT * k3q1, q2 + DT * k3q2, k4q1, k4q2, u1, u2)
        return [
            q1 + DT / 6.0 * (w1 + 2.0 * k2q1 + 2.0 * k3q1 + k4q1),
            q2 + DT / 6.0 * (w2 + 2.0 * k2q2 + 2.0 * k3q2 + k4q2),
            w1 + DT / 6.0 * (a1 + 2.0 * b1_ + 2.0 * c1_ + d1_),
            w2 + DT / 6.0 * (a2 + 2.0 * b2_ + 2.0 * c2_ + d2_),
        ]

    return step


# --- references -----------------------------------------------------------------
JointTraj = Callable[[float], tuple[tuple[float, float], tuple[float, float], tuple[float, float]]]


def sinusoid(t: float):
    """q_d = (cos t, sin t) (seed 002 §4.1)."""
    c, s = math.cos(t), math.sin(t)
    return (c, s), (-s, c), (-c, -s)


PAYLOAD_GOAL = (math.radians(60.0), math.radians(90.0))


def quintic(q0=(0.0, 0.0), qf=PAYLOAD_GOAL, T=1.0) -> JointTraj:
    """Fifth-order point-to-point motion q0 -> qf in T s, then hold (SPEC §4.4)."""
    dqf = (qf[0] - q0[0], qf[1] - q0[1])

    def traj(t: float):
        tau = min(max(t / T, 0.0), 1.0)
        inside = 0.0 < t < T
        sh = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        dsh = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T if inside else 0.0
        ddsh = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2 if inside else 0.0
        return (
            (q0[0] + dqf[0] * sh, q0[1] + dqf[1] * sh),
            (dqf[0] * dsh, dqf[1] * dsh),
            (dqf[0] * ddsh, dqf[1] * ddsh),
        )

    return traj


def reference(model: ArmParams, traj: JointTraj, t: float) -> Reference:
    """Joint reference with its task-space image x = p(q_d), dx = J dq_d, ddx = J ddq_d + dJ dq_d."""
    q, dq, ddq = (np.array(v) for v in traj(t))
    J = jacobian(model, q)
    return Reference.from_arrays(
        t=t, q=q, dq=dq, ddq=ddq, x=tool_position(model, q), dx=J @ dq,
        ddx=J @ ddq + jacobian_dot(model, q, dq) @ dq, f_d=0.0, f_d_integral=0.0,
    )


def context(model: ArmParams, task: str = "FreeMotion") -> ControllerContext:
    return ControllerContext(
        task=task, model=model, constraint=None, dt=DT, torque_limit=np.array([1e6, 1e6])
    )


def simulate(
    ctrl: BaseController,
    true: ArmParams,
    model: ArmParams,
    traj: JointTraj,
    T: float,
    q0: tuple[float, float] | None = None,
    dq0: tuple[float, float] | None = None,
    keep: tuple[str, ...] = (),
    task: str = "FreeMotion",
) -> dict[str, np.ndarray]:
    """Closed loop for T s: returns t, q, dq, e (= q − q_d), u and the requested signals."""
    step = make_plant(true)
    qd0, dqd0, _ = traj(0.0)
    x = [*(q0 if q0 is not None else qd0), *(dq0 if dq0 is not None else dqd0)]
    ctrl.reset(context(model, task))
    n = int(round(T / DT))
    out = {k: np.empty(n) for k in keep}
    ts, qs, es, us = np.empty(n), np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    dqs = np.empty((n, 2))
    zero2 = np.zeros(2)
    for k in range(n):
        t = k * DT
        ref = reference(model, traj, t)
        meas = Measurement.from_arrays(t=t, q=np.array(x[:2]), dq=np.array(x[2:]), force=zero2,
                           normal_force=0.0)
        u = ctrl.torque(meas, ref)
        ts[k], qs[k], dqs[k], us[k] = t, x[:2], x[2:], u
        es[k] = qs[k] - ref.q
        if keep:
            sig = ctrl.signals()
            for name in keep:
                out[name][k] = sig[name]
        x = step(x, float(u[0]), float(u[1]))
        if not all(math.isfinite(v) and abs(v) < 1e6 for v in x):
            raise AssertionError(f"{ctrl.name}: state diverged at t = {t:.3f} s")
    out.update(t=ts, q=qs, dq=dqs, e=es, u=us)
    return out


def make(name: str, **gains) -> BaseController:
    """Controller ``name`` with the ``default`` gains of its YAML file, then ``gains``."""
    return make_controller(name, **gains)


def amax_deg(e: np.ndarray) -> float:
    return float(np.abs(e).max() * DEG)


def elbow_up(t: float):
    """Smooth joint reference away from q2 = 0 (the Cartesian form needs a regular J_x)."""
    c, s = math.cos(t), math.sin(t)
    return (c, 1.2 + 0.5 * s), (-s, 0.5 * c), (-c, -0.5 * s)


#: ±25 % model error on every mass, inertia and friction (SPEC §4.1 style).
ERR25 = dict(m1=0.25, m2=-0.25, I1=0.25, I2=-0.25, b1=0.25, b2=-0.25)


# --- building blocks --------------------------------------------------------------
def test_float_helpers_match_model() -> None:
    """The plain-float plant and regressor equal the model's rk4_step and regressor()."""
    from constrained_envs.model.planar import regressor_entries, regressor_times

    rng = np.random.default_rng(0)
    step = make_plant(FREE_ARM)
    th = FREE_ARM.theta()
    for _ in range(20):
        q, dq, v, a, u = (rng.normal(size=2) for _ in range(5))
        x = step([*q, *dq], *u)
        q1, dq1 = rk4_step(FREE_ARM, q, dq, u, DT)
        assert np.allclose(x, [*q1, *dq1], rtol=0, atol=1e-13)
        g = FREE_ARM.g
        y = regressor_entries(math.cos(q[1]), math.sin(q[1]), dq[0], dq[1], v[0], v[1], a[0], a[1])
        ours = regressor_times(y, g * math.cos(q[0]), g * math.cos(q[0] + q[1]), v[0], v[1], a[0], th)
        assert np.allclose(ours, regressor(q, dq, v, a, g) @ th, rtol=1e-14, atol=1e-12)


def test_physical_map_reproduces_theta() -> None:
    """θ = D (m1, m2, b1, b2) for the model's lengths and inertia-per-mass ratios."""
    for arm in (FREE_ARM, PAYLOAD_TRUE, SPEC_ARM, FREE_ARM.with_error(ERR25)):
        D = physical_map(arm)
        assert D.shape == (7, 4)
        assert np.allclose(D @ [arm.m1, arm.m2, arm.b1, arm.b2], arm.theta(), rtol=1e-14)


# --- exact parameters: tracking bounds ------------------------------------------------
# Measured max |Δq| over 5 s on the FreeMotion arm (vertical, b = 2) with the exact
# model, starting on q_d = (cos t, sin t): pd 0.43°, pd_ff 7.6e-4°, computed_torque
# 2.8e-3°, slotine_li 3.1e-4° (no sliding 5.8e-4°), parra_vega_free 5.3e-5° (base)
# / 7.6e-5° (physical); Cartesian slotine_li on q_d = (cos t, 1.2 + 0.5 sin t)
# 2.7e-4° (no sliding 5.0e-4°). The residual is the zero-order hold at 1 ms.
EXACT_CASES = [
    ("pd", dict(K_P=800.0, K_D=160.0, gravity_compensation=True), sinusoid, 0.6),
    ("pd_ff", dict(K_P=800.0, K_D=160.0), sinusoid, 2e-3),
    ("computed_torque", dict(K_P=400.0, K_V=40.0), sinusoid, 5e-3),
    ("slotine_li", dict(Lambda=10.0, K_D=100.0, Gamma=5.0), sinusoid, 1e-3),
    ("slotine_li", dict(K_D=100.0, K_P=800.0, Gamma=5.0, sliding=False), sinusoid, 1.5e-3),
    ("slotine_li", dict(Lambda=10.0, K_D=100.0, Gamma=5.0, space="cartesian"), elbow_up, 1e-3),
    ("slotine_li", dict(Lambda=10.0, K_D=100.0, Gamma=5.0, space="cartesian", sliding=False),
     elbow_up, 1.5e-3),
    ("slotine_li", dict(Lambda=10.0, K_D=100.0, Gamma=5.0, k=5.0, Phi=0.05), sinusoid, 1e-3),
    ("parra_vega_free", dict(parametrization="base"), sinusoid, 2e-4),
    ("parra_vega_free", dict(parametrization="physical"), sinusoid, 2e-4),
    ("parra_vega_free", dict(parametrization="physical", estimator="enhanced"), sinusoid, 2e-4),
]


@pytest.mark.parametrize("name,gains,traj,bound_deg", EXACT_CASES)
def test_exact_model_tracks(name: str, gains: dict, traj: JointTraj, bound_deg: float) -> None:
    r = simulate(make(name, **gains), FREE_ARM, FREE_ARM, traj, 5.0)
    assert amax_deg(r["e"]) < bound_deg
    if gains.get("space") == "cartesian":
        # task-space error (m) stays at the same ZOH level
        # measured 5.4e-6 m (sliding) and 1.2e-5 m (no sliding)
        p = np.array([tool_position(FREE_ARM, q) for q in r["q"][::10]])
        pd_ = np.array([tool_position(FREE_ARM, np.array(traj(t)[0])) for t in r["t"][::10]])
        assert np.abs(p - pd_).max() < 3e-5


# --- wrong parameters: Slotine-Li ----------------------------------------------------------
def _lyapunov_slotine(r: dict, true: ArmParams, theta0: np.ndarray, gamma: float) -> np.ndarray:
    """V = ½ sᵀ H s + ½ Δθᵀ Γ⁻¹ Δθ at the start of every step (signals hold θ̂ after the update)."""
    from constrained_envs.model import mass_matrix

    s = np.stack([r["s1"], r["s2"]], axis=1)
    th = np.stack([r[n] for n in THETA_HAT_KEYS], axis=1)
    dth = np.vstack([theta0, th[:-1]]) - true.theta()
    kin = np.array([s[k] @ mass_matrix(true, r["q"][k]) @ s[k] for k in range(len(s))])
    return 0.5 * kin + 0.5 * (dth**2).sum(axis=1) / gamma


def test_slotine_li_wrong_parameters_converges() -> None:
    """±25 % model, start 0.2 rad off: V non-increasing, s -> 0, θ̂ inside the Lyapunov ball.

    Measured (Λ = 10, K_D = 100, Γ = 5, 6 s): V0 = 6.73, V(t) <= V0 throughout, V(6 s) = 0.71;
    V(T) + ∫ sᵀ(K_D + B0)s dt = V0 within 1.3 %; max|s| 2.0 at t0 -> 0.039 in [1, 2] s,
    0.017 in [5, 6] s (slow: the reference is not rich); max|Δθ|² = 15.4 <= 2 Γ V0 = 67;
    max|Δq| in [5, 6] s 0.092°.
    """
    est = FREE_ARM.with_error(ERR25)
    gamma = 5.0
    ctrl = make("slotine_li", Lambda=10.0, K_D=100.0, Gamma=gamma)
    r = simulate(ctrl, FREE_ARM, est, sinusoid, 6.0, q0=(1.2, -0.2), keep=("s1", "s2") + THETA_HAT_KEYS)
    V = _lyapunov_slotine(r, FREE_ARM, est.theta(), gamma)
    assert V.max() <= V[0] * (1.0 + 1e-3)
    # dissipation: V(T) + ∫ sᵀ (K_D + B0) s dt ≈ V0 (SPEC §3.2 / seed 004 eq. (11))
    s = np.stack([r["s1"], r["s2"]], axis=1)
    p_diss = (100.0 + 2.0) * (s**2).sum(axis=1)
    diss = DT * (p_diss.sum() - 0.5 * (p_diss[0] + p_diss[-1]))  # trapezoid
    assert abs(V[-1] + diss - V[0]) < 0.03 * V[0]
    smax = np.abs(s).max(axis=1)
    assert smax[-1000:].max() < 0.02 * smax[0]
    th = np.stack([r[n] for n in THETA_HAT_KEYS], axis=1)
    assert ((th - FREE_ARM.theta()) ** 2).sum(axis=1).max() <= 2.0 * gamma * V[0]
    assert amax_deg(r["e"][-1000:]) < 0.2


# --- wrong parameters: Parra-Vega ----------------------------------------------------------
def _predicted_error(t: np.ndarray, e0: np.ndarray, S0: np.ndarray, a: float, k: float):
    """Δq(t) with S_q ≡ 0 (SPEC §3.3): e^{-αt} Δq0 + S0 (e^{-κt} - e^{-αt}) / (α - κ)."""
    return np.exp(-a * t)[:, None] * e0 + S0 * ((np.exp(-k * t) - np.exp(-a * t)) / (a - k))[:, None]


@pytest.mark.parametrize("estimator", ["gradient", "enhanced"])
@pytest.mark.parametrize("parametrization", ["base", "physical"])
def test_parra_vega_wrong_parameters_exponential(estimator: str, parametrization: str) -> None:
    """±25 % model, start (0.5, 0.5) rad: Δq follows the S_q ≡ 0 prediction at rate min(α, κ) = 2.

    Measured (α = 4, κ = 2, γ = 10, K_D = 10, Γ = 6, δ = 0.05, 6 s): max|S_q| 0.030–0.032,
    max|Δq − prediction| = 0.028–0.042° (0.1–0.15 % of max|Δq| = 28.6°), fitted rate of
    ‖Δq‖ over [1, 3] s 1.97 /s, |Δq(3 s)| 0.142°; |θ̂| <= 4.3.
    """
    est = FREE_ARM.with_error(ERR25)
    ctrl = make("parra_vega_free", alpha=4.0, kappa=2.0, gamma=10.0, K_D=10.0, Gamma=6.0,
                delta=0.05, estimator=estimator, parametrization=parametrization,
                initial_estimate="model")
    keep = ("S1", "S2", "S_q1", "S_q2") + THETA_HAT_KEYS
    r = simulate(ctrl, FREE_ARM, est, sinusoid, 6.0, q0=(0.5, 0.5), dq0=(0.0, 0.0), keep=keep)
    t, e = r["t"], r["e"]
    S0 = np.array([r["S1"][0], r["S2"][0]])
    pred = _predicted_error(t, e[0], S0, 4.0, 2.0)
    assert np.abs(e - pred).max() < 0.005 * np.abs(e).max()
    n = np.linalg.norm(e, axis=1)
    rate = -math.log(n[3000] / n[1000]) / 2.0
    assert 1.8 < rate < 2.2
    assert np.abs(np.stack([r["S_q1"], r["S_q2"]])).max() < 0.05
    th = np.stack([r[k] for k in THETA_HAT_KEYS], axis=1)
    assert np.abs(th).max() < 6.0 and np.all(np.isfinite(th))


def test_parra_vega_free_motion_task_from_zero() -> None:
    """SPEC §4.4 FreeMotion (seed 002 §4.1): physical p from zero, q(0) = (0.5, 0.5).

    Measured (YAML FreeMotion gains, 10 s): max|S_q| = 0.29 (reached while Ĥ ≈ 0),
    |S_q| < δ after 0.25 s; |Δq(2 s)| = 1.05° (prediction 1.04°); |Δq(10 s)| = 5.7e-4°
    against 1.15° for Slotine-Li (Λ = α = 4, K_D = 10, Γ = 6, exact model): ~2000x.
    p̂(10 s) = (3.87, 2.17, 0.07, 1.99), true (4, 2, 2, 2). Mean |Δu| per step 0.031 / 0.008 N m.
    """
    gains = load_gains("parra_vega_free", "FreeMotion")
    assert gains["initial_estimate"] == "zero" and gains["parametrization"] == "physical"
    ctrl = make("parra_vega_free", **gains)
    keep = ("S1", "S2", "S_q1", "S_q2", "p_m1", "p_m2", "p_b1", "p_b2")
    r = simulate(ctrl, FREE_ARM, FREE_ARM, sinusoid, 10.0, q0=(0.5, 0.5), dq0=(0.0, 0.0), keep=keep)
    Sq = np.abs(np.stack([r["S_q1"], r["S_q2"]], axis=1)).max(axis=1)
    assert 0.1 < Sq.max() < 1.0  # SPEC §3.3: 0.3–0.9 while Ĥ ≈ 0
    assert Sq[250:].max() < gains["delta"]
    e = r["e"]
    pred = _predicted_error(r["t"], e[0], np.array([r["S1"][0], r["S2"][0]]), 4.0, 2.0)
    e2 = np.abs(e[2000]).max()
    assert abs(e2 - np.abs(pred[2000]).max()) < 0.05 * e2
    assert np.abs(np.diff(r["u"], axis=0)).mean() < 0.1  # smooth torques (chattering index, N m)
    p_end = np.array([r[k][-1] for k in ("p_m1", "p_m2", "p_b1", "p_b2")])
    assert np.all(np.isfinite(p_end)) and np.abs(p_end).max() < 10.0
    sl = make("slotine_li", **load_gains("slotine_li", "FreeMotion"))
    r_sl = simulate(sl, FREE_ARM, FREE_ARM, sinusoid, 10.0, q0=(0.5, 0.5), dq0=(0.0, 0.0))
    assert np.abs(r_sl["e"][-1]).max() > 100.0 * np.abs(e[-1]).max()


def test_parra_vega_enhanced_estimator_switches_on_in_the_layer() -> None:
    """Theorem 2 term acts only while max|S_q| <= δ, changes the estimates, keeps the tracking.

    Measured (FreeMotion gains, P = 0.01, from zero): active at 100 % of the steps after
    1 s; over 20 s |p̂ − p| = 1.80 (gradient) vs 1.93 (enhanced; 1.92 with P = 0.05 / 0.1),
    b1 unidentified by both on this reference; max|Δq| after 5 s 5.1e-3° vs 4.3e-3°.
    """
    gains = load_gains("parra_vega_free", "FreeMotion")
    keep = ("S_q1", "S_q2", "enhanced_active", "p_m1", "p_m2")
    runs = {}
    for estimator in ("gradient", "enhanced"):
        gains.update(estimator=estimator)
        runs[estimator] = simulate(make("parra_vega_free", **gains), FREE_ARM, FREE_ARM, sinusoid,
                                   4.0, q0=(0.5, 0.5), dq0=(0.0, 0.0), keep=keep)
    enh, grad = runs["enhanced"], runs["gradient"]
    inside = np.abs(np.stack([enh["S_q1"], enh["S_q2"]])).max(axis=0) <= gains["delta"]
    assert np.array_equal(enh["enhanced_active"] == 1.0, inside)
    assert enh["enhanced_active"][1000:].mean() > 0.9 and grad["enhanced_active"].max() == 0.0
    assert np.abs(enh["p_m2"] - grad["p_m2"]).max() > 0.05
    assert amax_deg(enh["e"][3000:]) < 0.2  # prediction 0.142° at 3 s


def test_parra_vega_exact_estimate_keeps_sliding_mode() -> None:
    """With θ̂(0) = θ, max |S_q| < 1e-4 (SPEC §3.3); measured 5.0–5.5e-5 from q(0) = (0.5, 0.5)."""
    for parametrization in ("base", "physical"):
        for estimator in ("gradient", "enhanced"):
            ctrl = make("parra_vega_free", parametrization=parametrization, estimator=estimator,
                        initial_estimate="model")
            r = simulate(ctrl, FREE_ARM, FREE_ARM, sinusoid, 5.0, q0=(0.5, 0.5), dq0=(0.0, 0.0),
                         keep=("S_q1", "S_q2"))
            assert np.abs(np.stack([r["S_q1"], r["S_q2"]])).max() < 1e-4


def test_parra_vega_gamma_zero_equals_slotine_li() -> None:
    """γ = 0 and S(t0) = 0 (start on the reference) -> Slotine-Li with Λ = α I (SPEC §3.3).

    Both run the same closed loop with a ±25 % model, so the adaptation is busy.
    """
    est = FREE_ARM.with_error(ERR25)
    pv = make("parra_vega_free", alpha=[4.0, 6.0], gamma=0.0, kappa=2.0, K_D=[10.0, 5.0],
              Gamma=[6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.5], parametrization="base",
              initial_estimate="model")
    sl = make("slotine_li", Lambda=[4.0, 6.0], K_D=[10.0, 5.0],
              Gamma=[6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.5])
    r_pv = simulate(pv, FREE_ARM, est, sinusoid, 3.0, keep=("S_r1", "S_r2") + THETA_HAT_KEYS)
    r_sl = simulate(sl, FREE_ARM, est, sinusoid, 3.0, keep=("s1", "s2") + THETA_HAT_KEYS)
    assert amax_deg(r_pv["e"]) > 0.01  # the parameter error is felt
    assert np.allclose(r_pv["u"], r_sl["u"], rtol=0, atol=1e-10 * np.abs(r_sl["u"]).max())
    assert np.allclose(r_pv["S_r1"], r_sl["s1"], atol=1e-12)
    for n in THETA_HAT_KEYS:
        assert np.allclose(r_pv[n], r_sl[n], atol=1e-12)
    # and S(t0) != 0 breaks the identity (S_d is felt)
    r_off = simulate(pv, FREE_ARM, est, sinusoid, 0.2, q0=(1.1, 0.0))
    r_sl2 = simulate(sl, FREE_ARM, est, sinusoid, 0.2, q0=(1.1, 0.0))
    assert np.abs(r_off["u"] - r_sl2["u"]).max() > 1e-3


# --- PayloadTracking (seed 004 Examples 1–2) ----------------------------------------------
def test_payload_tracking_ordering() -> None:
    """Quintic (0, 0) -> (60°, 90°) in 1 s, hold 1 s; true payload arm, estimated model.

    Measured max joint errors (gains from configs/baselines/*.yaml, Γ = 50 I):
    PD 7.14°, PD + FF 2.98°, adaptive without sliding surface 0.20°, Slotine-Li
    (Λ = 30) 0.079°, Slotine-Li Λ = 5 0.16°; paper 7.5° / 3° / 0.5° / 0.08° (0.12°).
    """
    task = "PayloadTracking"
    traj = quintic()

    def run(name: str, **over) -> tuple[float, dict]:
        gains = load_gains(name, task)
        gains.update(over)
        r = simulate(make(name, **gains), PAYLOAD_TRUE, PAYLOAD_EST, traj, 2.0, task=task,
                     keep=("s1", "s2") if name == "slotine_li" else ())
        return amax_deg(r["e"]), r

    pd, _ = run("pd")
    pd_ff, _ = run("pd_ff")
    no_sliding, r_ns = run("slotine_li", sliding=False)
    sliding, r_sl = run("slotine_li")
    sliding5, _ = run("slotine_li", Lambda=5.0)
    assert pd > pd_ff > no_sliding > sliding
    assert sliding < sliding5 < no_sliding  # seed 004: Λ = 5 I sits between (0.12°)
    assert 6.5 < pd < 8.0 and 2.5 < pd_ff < 3.5  # Γ-independent, paper 7.5° / 3°
    # during the 1 s hold s -> 0 (Slotine-Li) and Δdq -> 0 (no sliding surface)
    assert np.abs(np.stack([r_sl["s1"], r_sl["s2"]])[:, -100:]).max() < 1e-6
    assert np.abs(r_ns["dq"][-100:]).max() < 1e-3


# --- reset ---------------------------------------------------------------------------------
RESET_CASES = [
    ("pd", dict(gravity_compensation=True)),
    ("pd_ff", {}),
    ("computed_torque", {}),
    ("slotine_li", dict(k=2.0, Phi=0.02)),
    ("slotine_li", dict(space="cartesian")),
    ("parra_vega_free", dict(estimator="enhanced", parametrization="physical")),
    ("parra_vega_free", dict(initial_estimate="zero", parametrization="base")),
]


@pytest.mark.parametrize("name,gains", RESET_CASES)
def test_reset_clears_state(name: str, gains: dict) -> None:
    """Two episodes with one controller instance give identical torques and signals."""
    est = FREE_ARM.with_error(ERR25)
    ctrl = make(name, **gains)
    keep = tuple(ctrl.signals())  # {} before the first call
    assert keep == ()
    r1 = simulate(ctrl, FREE_ARM, est, elbow_up, 0.5, q0=(1.1, 1.0))
    sig1 = ctrl.signals()
    r2 = simulate(ctrl, FREE_ARM, est, elbow_up, 0.5, q0=(1.1, 1.0))
    assert np.array_equal(r1["u"], r2["u"])
    assert ctrl.signals() == sig1
    ctrl.reset(context(est))
    assert ctrl.signals() == {}


# --- configs and default gains on every task arm ----------------------------------------
TASK_ARMS = {
    # SPEC §4.1 / §4.3 arm (vertical), WallPolish 25 % and FineMotion −10 % model error
    "WallPolish": (SPEC_ARM, dict(m1=0.25, m2=0.25, I1=0.25, I2=0.25)),
    "FineMotion": (SPEC_ARM, dict(m1=-0.1, m2=-0.1, I1=-0.1, I2=-0.1)),
    # SPEC §4.2: point masses at the link ends, J = 0
    "CircleConstraint": (spec_arm(l1=1.0, l2=0.8, lc1=1.0, lc2=0.8, m1=0.5, m2=0.5, I1=0.0,
                                   I2=0.0), {}),
    "FreeMotion": (FREE_ARM, ERR25),
    "PayloadTracking": (PAYLOAD_TRUE, None),
}
NAMES = ("pd", "pd_ff", "computed_torque", "slotine_li", "parra_vega_free")


def slow_wave(t: float):
    """A slow joint motion around an elbow-up pose inside every task's workspace."""
    c, s = math.cos(t), math.sin(t)
    return (-0.3 + 0.2 * s, 1.5 + 0.2 * c), (0.2 * c, -0.2 * s), (-0.2 * s, -0.2 * c)


@pytest.mark.parametrize("task", list(TASK_ARMS))
@pytest.mark.parametrize("name", NAMES)
def test_yaml_gains_work_on_every_task(name: str, task: str) -> None:
    """The YAML entry of each task (or `default`) builds and tracks on that task's arm.

    Measured max |Δq| over 2 s (pd / pd_ff / computed_torque / slotine_li / parra_vega_free):
    WallPolish (25 % heavy model) 2.26 / 2.05 / 0.35 / 0.81 / 0.11°; FineMotion (−10 %)
    0.72 / 0.83 / 1.3e-3 / 0.10 / 0.030°; CircleConstraint (exact) 0.020 / 3.4e-5 / 2.5e-4 /
    2.5e-5 / 7.1e-6°; FreeMotion (±25 %; parra_vega_free from zero estimates) 0.033 / 0.028 /
    0.17 / 0.18 / 0.79°; PayloadTracking 0.11 / 0.044 / 0.020 / 7.1e-3 / 2.9e-3°.
    PD-type errors on the heavy vertical arm are the gravity-model error over K_P.
    """
    true, err = TASK_ARMS[task]
    model = PAYLOAD_EST if err is None else true.with_error(err)
    ctrl = make(name, **load_gains(name, task))
    r = simulate(ctrl, true, model, slow_wave, 2.0, task=task)
    assert amax_deg(r["e"]) < (3.0 if name in ("pd", "pd_ff") else 1.5)
    assert np.all(np.isfinite(r["u"]))


def test_yaml_files_only_known_keys() -> None:
    """Every entry of every YAML file is accepted by its controller (unknown key -> ValueError)."""
    import yaml

    for name in NAMES:
        table = yaml.safe_load((ROOT / "configs" / "baselines" / f"{name}.yaml").read_text())
        assert "default" in table
        for task, entry in table.items():
            assert task in {"default", *TASK_ARMS}
            make(name, **load_gains(name, task))
            assert entry


# --- robust term ---------------------------------------------------------------------------
def test_slotine_li_adaptation_frozen_inside_boundary_layer() -> None:
    """With k > 0 and s inside the layer Φ, θ̂ does not move (seed 004 §2.3.3)."""
    est = FREE_ARM.with_error(ERR25)
    ctrl = make("slotine_li", Lambda=10.0, K_D=100.0, Gamma=5.0, k=20.0, Phi=1.0)
    r = simulate(ctrl, FREE_ARM, est, sinusoid, 2.0, keep=("s1", "s2") + THETA_HAT_KEYS)
    assert np.abs(np.stack([r["s1"], r["s2"]])).max() < 1.0
    th = np.stack([r[n] for n in THETA_HAT_KEYS], axis=1)
    assert np.array_equal(th, np.broadcast_to(est.theta(), th.shape))
    # outside the layer it adapts
    r = simulate(ctrl, FREE_ARM, est, sinusoid, 0.5, q0=(0.0, 0.5), keep=THETA_HAT_KEYS)
    assert abs(r["theta1_hat"][-1] - est.theta()[0]) > 1e-3


# --- bad input -----------------------------------------------------------------------------
BAD = [
    ("pd", dict(K_P=[1.0, 2.0, 3.0]), "K_P"),
    ("pd", dict(K_D=-1.0), "K_D"),
    ("pd", dict(K_P=0.0), "K_P"),
    ("pd", dict(gravity_compensation="yes"), "gravity_compensation"),
    ("pd", dict(Kp=1.0), "Kp"),
    ("pd_ff", dict(K_D=[[1.0, 0.0], [0.0, 1.0]]), "K_D"),
    ("computed_torque", dict(K_V=float("nan")), "K_V"),
    ("computed_torque", dict(K_D=1.0), "K_D"),
    ("slotine_li", dict(Gamma=[1.0, 2.0]), "Gamma"),
    ("slotine_li", dict(Gamma=-1.0), "Gamma"),
    ("slotine_li", dict(Lambda=[1.0, -1.0]), "Lambda"),
    ("slotine_li", dict(space="task"), "space"),
    ("slotine_li", dict(sliding=1), "sliding"),
    ("slotine_li", dict(Phi=0.0), "Phi"),
    ("slotine_li", dict(k=-1.0), "k"),
    ("parra_vega_free", dict(estimator="vss"), "estimator"),
    ("parra_vega_free", dict(initial_estimate="true"), "initial_estimate"),
    ("parra_vega_free", dict(parametrization="full"), "parametrization"),
    ("parra_vega_free", dict(parametrization="physical", Gamma=[1.0] * 7), "Gamma"),
    ("parra_vega_free", dict(parametrization="base", Gamma=[1.0] * 4), "Gamma"),
    ("parra_vega_free", dict(kappa=[1.0, 2.0]), "kappa"),
    ("parra_vega_free", dict(delta=-0.05), "delta"),
    ("parra_vega_free", dict(gamma=-1.0), "gamma"),
    ("parra_vega_free", dict(alpha=0.0), "alpha"),
    ("parra_vega_free", dict(Lambda=4.0), "Lambda"),
]


@pytest.mark.parametrize("name,gains,field", BAD)
def test_bad_gains_raise(name: str, gains: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        make(name, **gains)


def test_gains_are_frozen_and_normalised() -> None:
    ctrl = make("parra_vega_free", Gamma=[1, 2, 3, 4], alpha=3)
    assert ctrl.gains.Gamma == (1.0, 2.0, 3.0, 4.0) and ctrl.gains.alpha == (3.0, 3.0)
    with pytest.raises(ValidationError, match="frozen"):
        ctrl.gains.alpha = (1.0, 1.0)  # type: ignore[misc]


def test_signals_names() -> None:
    """signals() exposes Δq, the sliding variables and every θ̂ component by THETA_HAT_KEYS."""
    est = FREE_ARM.with_error(ERR25)
    expected = {
        "pd": {"delta_q1", "delta_q2"},
        "slotine_li": {"s1", "s2", *THETA_HAT_KEYS},
        "parra_vega_free": {"S_q1", "S_r2", "S_d1", "int_sat1", "enhanced_active", *THETA_HAT_KEYS,
                            "p_m1", "p_m2", "p_b1", "p_b2"},
    }
    for name, keys in expected.items():
        ctrl = make(name)
        simulate(ctrl, FREE_ARM, est, sinusoid, 0.01)
        sig = ctrl.signals()
        assert keys <= set(sig) and all(isinstance(v, float) for v in sig.values())
