"""Free-motion baselines in closed loop: tracking, adaptation and convergence (SPEC §3.1–§3.3, §4.4).

Controllers: ``pd``, ``pd_ff``, ``computed_torque`` (baselines.classic),
``slotine_li`` (baselines.slotine_li), ``parra_vega_free``
(baselines.parra_vega_free) on the numpy arm model of SPEC §1 (harness in
``baselines_free_helpers``): the harness's plant and regressor against the model, exact-model
tracking bounds, Slotine-Li and Parra-Vega with a wrong model (Lyapunov function,
exponential S_q ≡ 0 prediction, FreeMotion task from zero estimates, γ = 0 identity),
the PayloadTracking ordering of seed 004 and the Slotine-Li robust term.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from baselines_free_helpers import (
    DT,
    ERR25,
    FREE_ARM,
    PAYLOAD_EST,
    PAYLOAD_TRUE,
    JointTraj,
    amax_deg,
    elbow_up,
    make,
    make_plant,
    quintic,
    simulate,
    sinusoid,
)
from spec_arm import SPEC_ARM

from baselines.base import THETA_HAT_KEYS, load_gains
from baselines.parra_vega_free import physical_map
from constrained_envs.model import ArmParams, regressor, rk4_step, tool_position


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
