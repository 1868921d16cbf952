"""One-call (or few-call) checks of the controllers' laws against independent oracles.

Each controller is fed hand-picked measurements and references with distinct values per joint and
distinct gains per joint, and its torque, estimate update and signals are compared with the law of
its module docstring written here in numpy from the model's own matrices (``mass_matrix``,
``coriolis_matrix``, ``gravity_torque``, ``friction_matrix``), its regressor ``Y`` (``Y θ = H a +
C v + G + B0 v``), its Jacobians, and finite differences. Written to kill the mutants that the
closed-loop tests let through (``scripts/mutation.py baselines``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from spec_arm import spec_arm

from baselines.base import make_controller
from baselines.common import initial_estimate, sat
from baselines.parra_vega_free import physical_map
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model import (
    coriolis_matrix,
    friction_matrix,
    gravity_torque,
    jacobian,
    jacobian_dot,
    mass_matrix,
    regressor,
    tool_position,
)
from constrained_envs.model.params import THETA_NAMES

DT = 1e-3
#: An estimated arm with joint friction and gravity, so that every column of Y matters.
ARM = spec_arm(b1=0.7, b2=0.3)
CTX = ControllerContext("FreeMotion", ARM, None, DT, np.array([1e4, 1e4]))
THETA_KEYS = tuple(f"{n}_hat" for n in THETA_NAMES)

Q, DQ = np.array([0.3, -0.7]), np.array([0.4, -0.9])
QD, DQD, DDQD = np.array([0.25, -0.6]), np.array([0.1, 0.2]), np.array([1.5, -0.8])
XD, DXD, DDXD = np.array([1.2, -0.5]), np.array([0.3, -0.2]), np.array([-0.4, 0.9])


def _m(t: float = 0.2, q=Q, dq=DQ) -> Measurement:
    return Measurement.from_arrays(t, q, dq, (1.1, -2.3), 0.5)


def _r(t: float = 0.2, q=QD, dq=DQD, ddq=DDQD) -> Reference:
    return Reference.from_arrays(t, q, dq, ddq, XD, DXD, DDXD, 3.0)


def _dynamics(q, dq, v, a, arm=ARM) -> np.ndarray:
    """H a + C(q, dq) v + B0 v + G (the model's matrices)."""
    return (mass_matrix(arm, q) @ a + coriolis_matrix(arm, q, dq) @ v + friction_matrix(arm) @ v
            + gravity_torque(arm, q))


def _built(name: str, **gains):
    c = make_controller(name, task="FreeMotion", **gains)
    c.reset(CTX)
    return c


# --- shared helpers ------------------------------------------------------------------------------------
def test_sat_is_the_smooth_signum():
    assert sat(0.3, 0.1) == pytest.approx(0.75, rel=1e-15)
    assert sat(-0.3, 0.1) == pytest.approx(-0.75, rel=1e-15)
    assert sat(0.0, 0.1) == 0.0


def test_initial_estimate_is_the_given_theta_else_the_model():
    gains = make_controller("slotine_li", task="FreeMotion", initial_theta=[1, 2, 3, 4, 5, 6, 7]).gains
    assert initial_estimate(gains, CTX) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    none = make_controller("slotine_li", task="FreeMotion").gains
    assert initial_estimate(none, CTX) == pytest.approx(list(ARM.theta()), rel=1e-15)


def test_physical_map_is_the_derivative_of_theta_in_the_masses_and_frictions():
    """θ = D (m1, m2, b1, b2) with I_i = k_i m_i: D's columns are finite differences of ArmParams.theta."""
    arm = replace(ARM, l1=1.3, lc1=0.6)  # no length of 1 m, which would hide l1·l1 against l1/l1
    D = physical_map(arm)
    k1, k2 = arm.I1 / arm.m1, arm.I2 / arm.m2
    base = arm.theta()
    steps = ({"m1": arm.m1 + 1.0, "I1": k1 * (arm.m1 + 1.0)}, {"m2": arm.m2 + 1.0, "I2": k2 * (arm.m2 + 1.0)},
             {"b1": arm.b1 + 1.0}, {"b2": arm.b2 + 1.0})
    for j, change in enumerate(steps):
        np.testing.assert_allclose(D[:, j], replace(arm, **change).theta() - base, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(D @ [arm.m1, arm.m2, arm.b1, arm.b2], base, rtol=1e-12)


# --- PD, PD + feed-forward, computed torque (SPEC §3.1) --------------------------------------------------
@pytest.mark.parametrize("gravity", [True, False])
def test_pd_is_its_law(gravity):
    kp, kd = np.array([30.0, 50.0]), np.array([7.0, 3.0])
    c = _built("pd", K_P=list(kp), K_D=list(kd), gravity_compensation=gravity)
    assert c.signals() == {}
    u = c.torque(_m(), _r())
    want = -kp * (Q - QD) - kd * (DQ - DQD) + (gravity_torque(ARM, Q) if gravity else 0.0)
    np.testing.assert_allclose(u, want, rtol=1e-13)
    assert c.signals() == pytest.approx({"delta_q1": Q[0] - QD[0], "delta_q2": Q[1] - QD[1],
                                         "delta_dq1": DQ[0] - DQD[0], "delta_dq2": DQ[1] - DQD[1]}, rel=1e-15)


def test_pd_ff_is_its_law():
    kp, kd = np.array([30.0, 50.0]), np.array([7.0, 3.0])
    c = _built("pd_ff", K_P=list(kp), K_D=list(kd))
    assert c.signals() == {}
    u = c.torque(_m(), _r())
    # seed 004 eq. (3): Ĥ ddq_d + Ĉ(q, dq) dq_d + B̂0 dq_d + Ĝ − K_P Δq − K_D Δdq
    want = _dynamics(Q, DQ, DQD, DDQD) - kp * (Q - QD) - kd * (DQ - DQD)
    np.testing.assert_allclose(u, want, rtol=1e-13)
    assert c.signals()["delta_dq2"] == pytest.approx(DQ[1] - DQD[1], rel=1e-15)


def test_computed_torque_is_its_law():
    kp, kv = np.array([300.0, 500.0]), np.array([40.0, 20.0])
    c = _built("computed_torque", K_P=list(kp), K_V=list(kv))
    u = c.torque(_m(), _r())
    a = DDQD - kv * (DQ - DQD) - kp * (Q - QD)
    np.testing.assert_allclose(u, _dynamics(Q, DQ, DQ, a), rtol=1e-13)
    assert c.signals()["delta_q1"] == pytest.approx(Q[0] - QD[0], rel=1e-15)


# --- Slotine-Li (SPEC §3.2) -------------------------------------------------------------------------------
SL = {"Lambda": [4.0, 9.0], "K_D": [11.0, 6.0], "K_P": [80.0, 30.0], "Gamma": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
      "k": 0.0, "Phi": [0.05, 0.05], "adapt": True, "sliding": True, "space": "joint", "initial_theta": None}


def _slotine_li_oracle(gains: dict, m: Measurement, r: Reference):
    """(u, θ̂ after the update, s, Δx) of one call, from the module docstring."""
    lam, kd, kp, G = (np.array(gains[k], dtype=float) * np.ones(n) for k, n in
                      (("Lambda", 2), ("K_D", 2), ("K_P", 2), ("Gamma", 7)))
    k, phi = np.array(gains["k"], dtype=float) * np.ones(2), np.array(gains["Phi"], dtype=float) * np.ones(2)
    q, dq = m.q, m.dq
    if not gains["sliding"]:
        lam = np.zeros(2)
    else:
        kp = np.zeros(2)
    dx = np.zeros(2)
    if gains["space"] == "joint":
        vr, ar, ep = r.dq - lam * (q - r.q), r.ddq - lam * (dq - r.dq), q - r.q
    else:
        J, dJ = jacobian(ARM, q), jacobian_dot(ARM, q, dq)
        dx = tool_position(ARM, q) - r.x
        ddx = J @ dq - r.dx
        vr = np.linalg.solve(J, r.dx - lam * dx)
        ar = np.linalg.solve(J, r.ddx - lam * ddx - dJ @ vr)
        ep = np.linalg.solve(J, dx)
    s = dq - vr
    robust = np.clip(s / phi, -1.0, 1.0)
    u = _dynamics(q, dq, vr, ar) - kd * s - kp * ep - k * robust
    s_adapt = s - phi * robust if np.any(k > 0) else s
    theta = ARM.theta() - DT * G * (regressor(q, dq, vr, ar, ARM.g).T @ s_adapt)
    return u, theta, s, dx


@pytest.mark.parametrize("variant", [{}, {"sliding": False}, {"k": [2.0, 3.0], "Phi": [0.5, 50.0]},
                                     {"k": [0.5, 0.0], "Phi": [0.5, 0.05]}, {"k": [0.0, 0.5], "Phi": [0.05, 0.5]},
                                     {"Gamma": 0.5},
                                     {"space": "cartesian"}, {"space": "cartesian", "sliding": False}])
def test_slotine_li_is_its_law(variant):
    gains = {**SL, **variant}
    c = _built("slotine_li", **gains)
    assert c.signals() == {}
    u = c.torque(_m(), _r())
    want_u, want_theta, s, dx = _slotine_li_oracle(gains, _m(), _r())
    np.testing.assert_allclose(u, want_u, rtol=1e-12)
    np.testing.assert_allclose(c.theta_hat, want_theta, rtol=1e-12)
    sig = c.signals()
    assert [sig[k] for k in THETA_KEYS] == pytest.approx(list(want_theta), rel=1e-12)
    assert (sig["s1"], sig["s2"]) == pytest.approx(tuple(s), rel=1e-12)
    assert (sig["delta_q1"], sig["delta_q2"], sig["delta_dq1"], sig["delta_dq2"]) == pytest.approx(
        (*(Q - QD), *(DQ - DQD)), rel=1e-15)
    cart = variant.get("space") == "cartesian"
    assert ("delta_x" in sig) == cart and ("delta_z" in sig) == cart
    if cart:
        assert (sig["delta_x"], sig["delta_z"]) == pytest.approx(tuple(dx), rel=1e-12)


def test_slotine_li_without_adaptation_keeps_the_model():
    for gains in ({**SL, "adapt": False}, {**SL, "Gamma": 0.0}):
        c = _built("slotine_li", **gains)
        c.torque(_m(), _r())
        np.testing.assert_array_equal(c.theta_hat, ARM.theta())


def test_slotine_li_cartesian_refuses_a_singular_arm():
    c = _built("slotine_li", **{**SL, "space": "cartesian"})
    with pytest.raises(ValueError, match=r"^slotine_li \(cartesian\) at a kinematic singularity: q2 = 1e-12 rad$"):
        c.torque(_m(q=np.array([0.3, 1e-12])), _r())


# --- Parra-Vega free motion (seed 002, SPEC §3.3) ----------------------------------------------------------
PVF = {"alpha": [4.0, 6.0], "kappa": 2.0, "gamma": [10.0, 7.0], "K_D": [10.0, 5.0], "Gamma": 6.0, "delta": 0.05,
       "P": [0.01, 0.02], "estimator": "gradient", "initial_estimate": "model", "parametrization": "base",
       "adapt": True}
#: Three calls (time, q, dq): the first sets S(t0); the third sees a nonzero ∫ sat(S_q).
PVF_CALLS = ((0.2, Q, DQ), (0.25, Q + [0.01, -0.02], DQ + [0.3, 0.1]), (0.3, Q + [0.03, 0.01], DQ + [-0.2, 0.4]))


def _theta_of(gains: dict, p: np.ndarray) -> np.ndarray:
    return physical_map(ARM) @ p if gains["parametrization"] == "physical" else p


def _parra_vega_free_oracle(gains: dict):
    """Per call: (u, θ̂ after the update, S, S_d, S_q, S_r, ∫sat before the update, enhanced active)."""
    alpha, gamma, kd, P = (np.array(gains[k], dtype=float) * np.ones(2) for k in ("alpha", "gamma", "K_D", "P"))
    kappa, delta = gains["kappa"], gains["delta"]
    physical = gains["parametrization"] == "physical"
    D = physical_map(ARM)
    p = np.array([ARM.m1, ARM.m2, ARM.b1, ARM.b2]) if physical else ARM.theta()
    if gains["initial_estimate"] == "zero":
        p = np.zeros_like(p)
    G = np.array(gains["Gamma"], dtype=float) * np.ones(len(p))
    integral, out = np.zeros(2), []
    S0 = t0 = None
    for t, q, dq in PVF_CALLS:
        r = _r(t)
        S = dq - r.dq + alpha * (q - r.q)
        if S0 is None:
            S0, t0 = S, t
        Sd = S0 * math.exp(-kappa * (t - t0))
        Sq = S - Sd
        sq_sat = Sq / (np.abs(Sq) + delta)
        vr = r.dq - alpha * (q - r.q) + Sd - gamma * integral
        ad = r.ddq - alpha * (dq - r.dq) - kappa * Sd
        ar = ad - gamma * sq_sat
        Sr = dq - vr
        theta = _theta_of(gains, p)
        Yr = regressor(q, dq, vr, ar, ARM.g)
        u = Yr @ theta - kd * Sr
        w = Yr.T @ Sr
        active = gains["estimator"] == "enhanced" and bool(np.all(np.abs(Sq) <= delta))
        if active:
            yc = regressor(q, dq, Sr, gamma * sq_sat, 0.0) @ theta  # Y_c θ̂: no gravity columns
            w = w + regressor(q, dq, dq, ad, ARM.g).T @ (P * (kd * Sr + yc))
        if gains["adapt"]:
            p = p - DT * G * (D.T @ w if physical else w)
        out.append((u, _theta_of(gains, p), S, Sd, Sq, Sr, integral.copy(), active))
        integral = integral + DT * sq_sat
    return out


@pytest.mark.parametrize("variant", [{}, {"estimator": "enhanced", "delta": 20.0}, {"estimator": "enhanced"},
                                     {"parametrization": "physical", "Gamma": [1.0, 2.0, 3.0, 4.0]},
                                     {"parametrization": "physical", "Gamma": [1.0, 2.0, 3.0, 4.0],
                                      "estimator": "enhanced", "delta": 20.0, "initial_estimate": "zero"},
                                     {"initial_estimate": "zero", "Gamma": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]},
                                     {"adapt": False}, {"Gamma": 0.5}])
def test_parra_vega_free_is_its_law(variant):
    gains = {**PVF, **variant}
    c = _built("parra_vega_free", **gains)
    assert c.signals() == {}
    for (t, q, dq), (u, theta, S, Sd, Sq, Sr, integral, active) in zip(PVF_CALLS, _parra_vega_free_oracle(gains),
                                                                       strict=True):
        got = c.torque(_m(t, q, dq), _r(t))
        np.testing.assert_allclose(got, u, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(c.theta_hat, theta, rtol=1e-11, atol=1e-14)
        sig = c.signals()
        for key, want in (("S", S), ("S_d", Sd), ("S_q", Sq), ("S_r", Sr), ("int_sat", integral)):
            assert (sig[key + "1"], sig[key + "2"]) == pytest.approx(tuple(want), rel=1e-11, abs=1e-14), key
        assert sig["enhanced_active"] == (1.0 if active else 0.0)
        assert [sig[k] for k in THETA_KEYS] == pytest.approx(list(theta), rel=1e-11, abs=1e-14)
        assert ("p_m1" in sig) == (gains["parametrization"] == "physical")
    # the Theorem-2 term acts inside the boundary layer: always at t0 (S_q = 0), later only with a wide δ
    enhanced = gains["estimator"] == "enhanced"
    assert [a for *_, a in _parra_vega_free_oracle(gains)] == [enhanced, enhanced and gains["delta"] > 1.0,
                                                               enhanced and gains["delta"] > 1.0]


# --- the gain schemas (baselines.gains, baselines.ndof.gains) -----------------------------------------------
def _fresh_schemas():
    """The schema modules executed afresh, so that their field types are built in this test."""
    import importlib

    import baselines.gains
    import baselines.ndof.gains

    return importlib.reload(baselines.gains), importlib.reload(baselines.ndof.gains)


def _error(schema, data: dict, label: str) -> str | None:
    from constrained_envs.schema import validate

    try:
        validate(schema, data, label)
    except ValueError as exc:
        return str(exc)
    return None


def test_the_planar_gain_types_bound_and_describe_every_gain():
    from baselines.base import load_gains

    G, _ = _fresh_schemas()
    assert G.MAX_GAIN == 1e7
    pd, su = load_gains("pd", "FreeMotion"), load_gains("su_stepanenko", "WallPolish")
    force, free = load_gains("parra_vega_force", "WallPolish"), load_gains("parra_vega_free", "FreeMotion")
    cases = [  # (schema, valid gains, field, value, the message's allowed values or None when accepted)
        (G.PDGains, pd, "K_P", 0, "a finite number or a list of 2 finite numbers in (0, 1e+07] N m/rad"),
        (G.PDGains, pd, "K_P", 1e7, None), (G.PDGains, pd, "K_P", [1.0, 2.0, 3.0], "a finite number or a list "
                                                "of 2 finite numbers in (0, 1e+07] N m/rad"),
        (G.PDGains, pd, "K_D", 0, "a finite number or a list of 2 finite numbers in (0, 1e+07] N m s/rad"),
        (G.SuStepanenkoGains, su, "K_lambda", 0, None),
        (G.SuStepanenkoGains, su, "K_lambda", -1, "a finite number in [0, 1e+07]"),
        (G.SuStepanenkoGains, su, "epsilon", 0, "a finite number in (0, 1e+07] rad/s"),
        (G.SuStepanenkoGains, su, "epsilon", 1e7 * (1 + 1e-15), "a finite number in (0, 1e+07] rad/s"),
        (G.SuStepanenkoGains, su, "eta", [1, 2], "a finite number or a list of 3 finite numbers in [0, 1e+07]"),
        (G.SuStepanenkoGains, su, "eta", [0, 0, 0], None),
        (G.ParraVegaForceGains, force, "gamma2", 0, "a finite number in (0, 1e+07] N"),
        (G.ParraVegaForceGains, force, "gamma1", 0, "a finite number in (0, 1e+07]"),
        (G.ParraVegaForceGains, force, "Gamma_w", 0, "a finite number or a list of 2 finite numbers in (0, 1e+07]"),
        (G.ParraVegaForceGains, force, "Gamma", [1] * 6, "a finite number or a list of 7 finite numbers in "
                                                          "[0, 1e+07]"),
        (G.ParraVegaForceGains, force, "Gamma", [0] * 7, None),
        (G.ParraVegaForceGains, force, "initial_theta", 3.0, "a list of 7 finite numbers in [-1e+06, 1e+06] "
                                                              "or null"),
        (G.ParraVegaForceGains, force, "initial_theta", [1e6] * 7, None),
        (G.ParraVegaFreeGains, free, "Gamma", [1, 2, 3], "a list of 4 (physical) or 7 (base) finite numbers in "
                                                          "[0, 1e+07]"),
        (G.ParraVegaFreeGains, free, "Gamma", [1, 2, 3, -4], "a list of 4 (physical) or 7 (base) finite numbers "
                                                              "in [0, 1e+07]"),
        (G.ParraVegaFreeGains, free, "Gamma", "6", "a list of 4 (physical) or 7 (base) finite numbers in "
                                                    "[0, 1e+07]"),
    ]
    for schema, gains, field, value, allowed in cases:
        got = _error(schema, {**gains, field: value}, "c")
        assert got == (None if allowed is None else f"c.{field} must be {allowed}, got {value!r}"), (field, value)
    assert _error(G.ParraVegaFreeGains, {**free, "Gamma": [1.0] * 7}, "c") == (
        "c: Gamma must have 4 entries with parametrization 'physical', got 7")
    base = {**free, "parametrization": "base"}
    assert _error(G.ParraVegaFreeGains, {**base, "Gamma": [1.0] * 4}, "c") == (
        "c: Gamma must have 7 entries with parametrization 'base', got 4")
    from constrained_envs.schema import validate

    assert validate(G.ParraVegaFreeGains, {**free, "Gamma": 2}, "c").Gamma == (2.0,) * 4  # a scalar broadcast
    assert validate(G.ParraVegaFreeGains, {**base, "Gamma": 2.0}, "c").Gamma == (2.0,) * 7
    assert validate(G.ParraVegaFreeGains, {**base, "Gamma": [0, 1, 2, 3, 4, 5, 1e7]}, "c").Gamma == (
        0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 1e7)
    assert _error(G.ParraVegaFreeGains, {**base, "Gamma": True}, "c") is not None  # a bool is no number


def test_the_n_joint_gain_types_bound_and_describe_every_gain():
    from baselines.base import load_gains
    from constrained_envs.schema import validate

    _, N = _fresh_schemas()
    pd, sl = load_gains("pd", "FreeMotion"), load_gains("slotine_li", "FreeMotion")
    force = load_gains("parra_vega_force", "WallPolish")
    positive = "a number or a list of numbers, each > 0 and <= 1e+07"
    nonneg = "a number or a list of numbers, each >= 0 and <= 1e+07"
    theta = "null or a list of finite numbers in [-1e6, 1e6] (one per θ entry)"
    cases = [
        (N.PDGainsN, pd, "K_P", 0, positive), (N.PDGainsN, pd, "K_P", [], positive),
        (N.PDGainsN, pd, "K_P", True, positive), (N.PDGainsN, pd, "K_P", [1.0, float("nan")], positive),
        (N.PDGainsN, pd, "K_P", [1.0, 1e7 * (1 + 1e-15)], positive), (N.PDGainsN, pd, "K_P", "1", positive),
        (N.PDGainsN, pd, "K_P", [1, False], positive),
        (N.SlotineLiGainsN, sl, "Gamma", -1, nonneg), (N.SlotineLiGainsN, sl, "Gamma", [0.0, -1e-300], nonneg),
        (N.SlotineLiGainsN, sl, "initial_theta", [float("nan")], theta),
        (N.SlotineLiGainsN, sl, "initial_theta", [1e6 * (1 + 1e-15)], theta),
        (N.SlotineLiGainsN, sl, "initial_theta", [True], theta), (N.SlotineLiGainsN, sl, "initial_theta", [], theta),
        (N.SlotineLiGainsN, sl, "initial_theta", 1.0, theta),
        (N.ParraVegaForceGainsN, force, "gamma2", 0, "a finite number in (0, 1e+07] N"),
        (N.ParraVegaForceGainsN, force, "gamma1", 0, "a finite number in (0, 1e+07]"),
        (N.ParraVegaForceGainsN, force, "delta_w", 0, "a finite number in (0, 1e+07] N m"),
    ]
    for schema, gains, field, value, allowed in cases:
        got = _error(schema, {**gains, field: value}, "c")
        assert got == f"c.{field} must be {allowed}, got {value!r}", (field, value)
    long = [0.0] + [1.0] * 40  # the message shows the value's first 80 characters
    assert _error(N.PDGainsN, {**pd, "K_P": long}, "c") == f"c.K_P must be {positive}, got {repr(long)[:80]}"
    assert _error(N.SlotineLiGainsN, {**sl, "initial_theta": long[::-1] + [math.inf]}, "c") == (
        f"c.initial_theta must be {theta}, got {repr(long[::-1] + [math.inf])[:80]}")
    g = validate(N.SlotineLiGainsN, {**sl, "Gamma": 0, "K_D": [1, 2.5, 1e7], "initial_theta": [-1e6, 2, 1e6]}, "c")
    assert (g.Gamma, g.K_D, g.initial_theta) == ((0.0,), (1.0, 2.5, 1e7), (-1e6, 2.0, 1e6))
    assert all(type(v) is float for v in g.K_D + g.initial_theta)
    assert validate(N.SlotineLiGainsN, {**sl, "initial_theta": None}, "c").initial_theta is None
    assert validate(N.SlotineLiGainsN, {**sl, "initial_theta": [2]}, "c").initial_theta == (2.0,)  # checked at reset
    assert validate(N.ParraVegaForceGainsN, {**force, "gamma2": 1e7}, "c").gamma2 == 1e7


# --- the registry and the lazy schema -------------------------------------------------------------------------
def test_register_adds_a_controller_once(monkeypatch):
    from baselines import base

    for registry, add in (("_REGISTRY", base.register), ("_NDOF_REGISTRY", base.register_ndof)):
        monkeypatch.setattr(base, registry, dict(getattr(base, registry)))
        cls = type("Dummy", (base.BaseController,), {"name": "dummy_controller"})
        assert add(cls) is cls
        assert getattr(base, registry)["dummy_controller"] is cls
        with pytest.raises(ValueError, match="'dummy_controller' registered twice"):
            add(cls)


def test_lazy_schema_imports_the_named_class_on_first_access():
    import baselines.gains
    from baselines.base import lazy_schema

    descriptor = lazy_schema("baselines.gains", "SlotineLiGains")
    holder = type("Holder", (), {"Gains": descriptor})
    assert (descriptor.module, descriptor.name) == ("baselines.gains", "SlotineLiGains")
    assert holder.Gains is baselines.gains.SlotineLiGains
    assert holder().Gains is baselines.gains.SlotineLiGains


# --- the n-joint forms: gain lengths named, signals as the planar forms' ------------------------------------
def _ndof_cases():
    from baselines.base import _NDOF_REGISTRY

    for name in sorted(_NDOF_REGISTRY):
        task = {"parra_vega_fine": "FineMotion", "parra_vega_force": "WallPolish"}.get(name, "FreeMotion")
        yield name, task


@pytest.mark.parametrize(("name", "task"), list(_ndof_cases()))
def test_an_n_joint_gain_of_the_wrong_length_is_named(name, task):
    """A diagonal gain of 3 entries on the planar arm (2 joints, 7 θ, 4 physical p, 1 independent joint)."""
    from baselines.base import _NDOF_REGISTRY, load_gains
    from constrained_envs.tasks import make_task

    cls = _NDOF_REGISTRY[name]
    context = make_task(task).context(DT)
    fields = [f for f, info in cls.Gains.model_fields.items()  # the Diagonal and DiagonalOrZero gains
              if info.annotation == tuple[float, ...] and f != "initial_theta"]
    assert fields
    for field in fields:
        used = {"sliding": False} if (name, field) == ("slotine_li", "K_P") else {}  # K_P: no sliding only
        c = cls(**{**load_gains(name, task), **used, field: [1.0, 2.0, 3.0]})
        with pytest.raises(ValueError, match=rf"^{name}\.{field} needs 1 or \d+ entries for this arm, got 3$"):
            c.reset(context)


def _twin_calls(name: str, task: str, calls: int, gains: dict | None = None, context=None):
    """The planar form and the n-joint form of ``name`` (the task's gains updated by ``gains``, reset with
    ``context``, by default the task's) fed the same ``calls`` inputs: their signals per call."""
    from baselines.base import _NDOF_REGISTRY, load_gains
    from constrained_envs.tasks import make_task

    t = make_task(task)
    context = t.context(DT) if context is None else context
    gains = {**load_gains(name, task), **(gains or {})}
    planar, ndof = make_controller(name, task=task, **gains), _NDOF_REGISTRY[name](**gains)
    planar.reset(context)
    ndof.reset(context)
    assert planar.signals() == {} and ndof.signals() == {}
    q0, dq0 = t.initial_state()
    out = []
    for k in range(calls):
        time = 0.005 + k * DT
        q = q0 + [0.01 * k, 0.1 - 0.02 * k]  # 0.1 rad off the start: PayloadTracking starts at q2 = 0
        m = Measurement.from_arrays(time, q, dq0 + [0.1, -0.05 * k], (0.3, -2.0), 4.0 + k)
        np.testing.assert_allclose(ndof.torque(m, t.reference(time)), planar.torque(m, t.reference(time)),
                                   rtol=1e-12, atol=1e-12)
        out.append((planar.signals(), ndof.signals()))
    return out


#: Planar signal names that the n-joint forms spell otherwise (else a planar scalar ``k`` is ``k1``).
RENAMED = {"delta_x": "delta_x1", "delta_z": "delta_x2"}


def _assert_same_signals(name: str, calls) -> None:
    """Same values under the n-joint names. The planar fine-motion and force forms report the θ̂ their
    torque used, the n-joint forms θ̂ after the step's update: the next call's."""
    theta_before = name in ("parra_vega_fine", "parra_vega_force")
    planar_only = {"int_sat1", "int_sat2", "p_m1", "p_m2", "p_b1", "p_b2"}
    for k, (planar, ndof) in enumerate(calls):
        renamed = {}
        for key, value in planar.items():
            if key in planar_only or (theta_before and key in THETA_KEYS):
                continue
            renamed[RENAMED.get(key, key if key in ndof else key + "1")] = value
        theta = {key: v for key, v in ndof.items() if key in THETA_KEYS}
        assert set(ndof) == set(renamed) | (set(theta) if theta_before else set()), k
        for key, value in renamed.items():
            assert ndof[key] == pytest.approx(value, rel=1e-12, abs=1e-12, nan_ok=True), key
        if theta_before and k + 1 < len(calls):
            assert theta == pytest.approx({key: calls[k + 1][0][key] for key in THETA_KEYS}, rel=1e-12)


@pytest.mark.parametrize(("name", "task"), list(_ndof_cases()) + [("parra_vega_fine", "CircleConstraint"),
                                                                   ("parra_vega_force", "CircleConstraint")])
def test_the_n_joint_signals_are_the_planar_ones(name, task):
    _assert_same_signals(name, _twin_calls(name, task, 3))


# --- the planar constraint behind the joint-space interface (baselines.ndof.common) -------------------------
@pytest.mark.parametrize("task", ["CircleConstraint", "FineMotion", "WallPolish"])
def test_planar_constraint_geometry_is_its_finite_differences(task):
    """φ' = φ(p(q)) + offset; J_φ = ∂φ'/∂q and dJ_φ = d/dt J_φ along dq by central differences; the
    geometry's third output is dJ_φ dq; the interface's dependent joint and offset are the constraint's."""
    from baselines.ndof.common import PlanarConstraint, constraint_of
    from constrained_envs.robots.planar import PlanarRobot
    from constrained_envs.tasks import make_task

    context = make_task(task).context(DT)
    surface = context.constraint
    pc = constraint_of(context)
    assert isinstance(pc, PlanarConstraint) and pc.constraint is surface
    assert (pc.dependent_joint, pc.offset) == (surface.dependent_joint, surface.offset)
    robot = PlanarRobot.from_params(context.model)
    q, dq, h = np.array([0.5, 1.1]), np.array([0.7, -1.3]), 1e-6

    def phi(x):
        return surface.surface_value(tool_position(context.model, x)) + surface.offset

    J_fd = np.array([(phi(q + h * e) - phi(q - h * e)) / (2 * h) for e in np.eye(2)])
    phi_g, J_g, jdq = pc.geometry(robot, q, dq)
    phi_m, J_m, dJ_m = pc.motion(robot, q, dq)
    dJ = pc.dJ_phi(robot, q, dq)
    dJ_fd = (pc.motion(robot, q + h * dq, dq)[1] - pc.motion(robot, q - h * dq, dq)[1]) / (2 * h)
    assert phi_g == pytest.approx(phi(q), rel=1e-14) and phi_m == pytest.approx(phi(q), rel=1e-14)
    for J in (J_g, J_m):
        np.testing.assert_allclose(J, J_fd, rtol=1e-7, atol=1e-8)
    for d in (dJ_m, dJ):
        np.testing.assert_allclose(d, dJ_fd, rtol=1e-6, atol=1e-7)
    assert jdq == pytest.approx(float(dJ_fd @ dq), rel=1e-6, abs=1e-7)
    assert constraint_of(make_task("FreeMotion").context(DT)) is None


# --- a baseline as an SB3-style policy (baselines.policy) ----------------------------------------------------
class _FakeEnv:
    """The parts of a ConstrainedArmEnv that ControllerPolicy reads (``unwrapped`` is itself)."""

    def __init__(self, prior=None) -> None:
        from types import SimpleNamespace

        self.prior, self.substeps, self.dt, self.physics_step = prior, 4, 2.5e-4, 0
        self.task = SimpleNamespace(name="FreeMotion", torque_limit=np.array([50.0, 20.0]))
        self.measurement = _m()
        self.reference = SimpleNamespace(at=lambda k: _r(t=float(k)))
        self.periods: list[float] = []

    @property
    def unwrapped(self):
        return self

    def controller_context(self, period: float):
        self.periods.append(period)
        return replace(CTX, dt=period)


class _Recorder:
    """A controller returning a fixed torque and counting its resets."""

    def __init__(self, tau) -> None:
        self.tau, self.resets, self.calls = np.array(tau), [], []

    def reset(self, context) -> None:
        self.resets.append(context.dt)

    def torque(self, m, r):
        self.calls.append((m, r))
        return self.tau


def test_controller_policy_returns_the_clipped_torque_fraction_and_resets_on_a_new_episode():
    from baselines.policy import ControllerPolicy, controller_inputs

    env = _FakeEnv()
    rec = _Recorder([30.0, -45.0])
    policy = ControllerPolicy(rec, env)
    assert policy.controller is rec and policy.env is env and policy.control_period == pytest.approx(1e-3)
    action, state = policy.predict(np.zeros(5), state="s", episode_start=False)
    assert state == "s" and action.dtype == np.float64
    np.testing.assert_array_equal(action, [0.6, -1.0])  # 30/50, clip(−45/20)
    assert rec.resets == [pytest.approx(1e-3)] and env.periods == [pytest.approx(1e-3)]
    assert rec.calls[-1] == (env.measurement, _r(t=0.0)) == controller_inputs(env)
    for k, start, resets in ((3, False, 1), (7, None, 1), (7, np.array([True]), 2), (5, False, 3), (0, False, 4),
                             (2, False, 4)):
        env.physics_step = k
        batched, _ = policy.predict(np.zeros((1, 5)), episode_start=start)
        assert batched.shape == (1, 2) and len(rec.resets) == resets, (k, start)
        assert rec.calls[-1][1] == _r(t=float(k))
    policy.reset()
    assert len(rec.resets) == 5


def test_controller_policy_builds_a_named_controller_for_the_task_and_refuses_a_prior():
    from baselines.classic import PD
    from baselines.policy import ControllerPolicy

    policy = ControllerPolicy("pd", _FakeEnv())
    assert isinstance(policy.controller, PD)
    assert policy.controller.gains == make_controller("pd", task="FreeMotion").gains
    with pytest.raises(ValueError, match="needs an env without a prior"):
        ControllerPolicy("pd", _FakeEnv(prior=object()))


# --- constrained motion: shared finite-difference geometry --------------------------------------------------
def _surface_fd(context, q, dq, h=1e-6):
    """(φ', J_φ, dJ_φ dq, Q, dQ) of the context's surface at (q, dq), by central differences of φ'(q)."""
    surface, arm = context.constraint, context.model

    def phi(x):
        return surface.surface_value(tool_position(arm, x)) + surface.offset

    def grad(x):
        return np.array([(phi(x + h * e) - phi(x - h * e)) / (2 * h) for e in np.eye(2)])

    def Q_of(x):
        J, i, d = grad(x), surface.independent_joint, surface.dependent_joint
        out = np.zeros(2)
        out[i], out[d] = 1.0, -J[i] / J[d]  # J_φ Q = 0 with the independent joint's rate 1
        return out

    J = grad(q)
    dJ = (grad(q + 1e-4 * dq) - grad(q - 1e-4 * dq)) / 2e-4
    dQ = (Q_of(q + 1e-4 * dq) - Q_of(q - 1e-4 * dq)) / 2e-4
    return phi(q), J, float(dJ @ dq), Q_of(q), dQ


def _constrained_context(t, dependent: int):
    """The task's context, its constraint with ``dependent`` as the dependent joint (the tasks' is 1)."""
    context = t.context(DT)
    return replace(context, constraint=replace(context.constraint, dependent_joint=dependent))


PVFINE = {"Gamma": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], "K_s": [50.0, 10.0], "alpha": 8.0, "a": 10.0, "b": 40.0,
          "gamma": 12.0, "rho": 20.0, "boundary": 0.5, "initial_theta": None}


#: (task, dependent joint): the circle's q1 leaves |p| unchanged, so there q2 must be the dependent joint.
DEPENDENT = [("FineMotion", 1), ("FineMotion", 0), ("CircleConstraint", 1)]


@pytest.mark.parametrize(("task", "dependent"), DEPENDENT)
@pytest.mark.parametrize("stabilizer", ["sliding", "baumgarte"])
def test_parra_vega_fine_is_its_law(task, stabilizer, dependent):
    """seed 000 eqs. (16)–(19), (27), (29) from finite-difference geometry; applied to the estimated model, u
    gives the normal acceleration d²φ'/dt² = u_cs (seed 000 Remark 2)."""
    from constrained_envs.model import forward_dynamics
    from constrained_envs.tasks import make_task

    t = make_task(task)
    context = _constrained_context(t, dependent)
    arm, i = context.model, context.constraint.independent_joint
    gains = {**PVFINE, "stabilizer": stabilizer}
    c = make_controller("parra_vega_fine", task=task, **gains)
    c.reset(context)
    assert c.signals() == {}
    q0, dq0 = t.initial_state()
    theta, G, ks = arm.theta(), np.array(gains["Gamma"]), np.array(gains["K_s"])
    for k in range(2):
        time = 0.01 + k * DT
        q, dq = q0 + [0.004 * (k + 1), -0.003], dq0 + [0.05, -0.02 * (k + 1)]
        r = t.reference(time)
        u = c.torque(Measurement.from_arrays(time, q, dq, (0.0, 0.0), 0.0), r)
        phi, J, dJdq, Qv, dQ = _surface_fd(context, q, dq)
        e, de = q[i] - r.q[i], dq[i] - r.dq[i]
        v, acc = r.dq[i] - gains["alpha"] * e, r.ddq[i] - gains["alpha"] * de
        vr, ar = Qv * v, dQ * v + Qv * acc
        S = dq - vr
        Yr = regressor(q, dq, vr, ar, arm.g)
        u0 = Yr @ theta - ks * S
        dphi = float(J @ dq)
        if stabilizer == "sliding":
            Scs = dphi + gains["gamma"] * phi
            ucs = -gains["gamma"] * dphi - gains["rho"] * Scs / (abs(Scs) + gains["boundary"])
        else:
            Scs, ucs = math.nan, -(gains["a"] + gains["b"]) * dphi - gains["a"] * gains["b"] * phi
        lam = float((u - u0) @ J / (J @ J))
        np.testing.assert_allclose(u, u0 + lam * J, rtol=1e-6, atol=1e-6)
        if k == 0:  # θ̂ is the model's: its normal acceleration follows the stabiliser
            ddq = forward_dynamics(arm, q, dq, u)
            assert float(J @ ddq) + dJdq == pytest.approx(ucs, rel=1e-5, abs=1e-5)
        sig = c.signals()
        want = {"delta_q_ind": e, "S1": S[0], "S2": S[1], "phi_growth": phi, "dphi_growth": dphi, "S_cs": Scs,
                "u_cs": ucs, "lambda_c": lam, **dict(zip(THETA_KEYS, theta, strict=True))}
        assert set(sig) == set(want)
        for key, value in want.items():
            assert sig[key] == pytest.approx(value, rel=1e-5, abs=1e-6, nan_ok=True), key
        theta = theta - DT * G * (Yr.T @ S)  # eq. (19), explicit Euler after the torque


@pytest.mark.parametrize(("task", "dependent"), [("CircleConstraint", 1), ("WallPolish", 1), ("WallPolish", 0)])
def test_su_stepanenko_is_its_law(task, dependent):
    """seed 003 eqs. (15)–(21), (29) with L = Q and J_φ from finite differences; ρ̂ after two calls."""
    from constrained_envs.tasks import make_task

    t = make_task(task)
    context = _constrained_context(t, dependent)
    i = context.constraint.independent_joint
    gains = {"K_d": [5.0, 3.0], "K_lambda": 0.8, "eta": [4.5, 2.0, 3.0], "rho0": [2.0, 1.0, 0.5], "epsilon": 0.05,
             "Lambda": 10.0}
    c = make_controller("su_stepanenko", task=task, **gains)
    c.reset(context)
    assert c.signals() == {}
    q0, dq0 = t.initial_state()
    rho, kd, eta = np.array(gains["rho0"]), np.array(gains["K_d"]), np.array(gains["eta"])
    for k in range(2):
        time, f_n = 0.01 + k * DT, 7.0 + 3.0 * k
        q, dq = q0 + [0.004 * (k + 1), -0.003], dq0 + [0.3, -0.2 * (k + 1)]
        r = t.reference(time)
        u = c.torque(Measurement.from_arrays(time, q, dq, (0.0, 0.0), f_n), r)
        _, J, _, L, _ = _surface_fd(context, q, dq)
        e, de = q[i] - r.q[i], dq[i] - r.dq[i]
        s1, vr, ar = de + 10.0 * e, r.dq[i] - 10.0 * e, r.ddq[i] - 10.0 * de
        lam_c = r.f_d - 0.8 * (f_n - r.f_d)
        bounds = rho @ [abs(ar), abs(dq[i]) * abs(vr), 1.0]
        want = -kd * L * s1 - L * s1 / (abs(s1) + 0.05) * bounds + J * lam_c
        np.testing.assert_allclose(u, want, rtol=1e-7, atol=1e-7)
        assert c.signals() == pytest.approx({"e_m": e, "de_m": de, "s1": s1, "force_error": f_n - r.f_d,
                                             "lambda_c": lam_c, "rho1_hat": rho[0], "rho2_hat": rho[1],
                                             "rho3_hat": rho[2]}, rel=1e-12)
        rho = rho + DT * eta * abs(s1) * np.array([abs(ar), abs(dq[i]) * abs(vr), 1.0])


PVFORCE = {"gamma1": 10.0, "gamma2": 7.0, "K_d": [10.0, 6.0], "beta": 0.3, "Gamma": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
           "alpha": 2.0, "kappa": 3.0, "eta": 1.5, "delta": 0.5, "estimator": "gradient", "Gamma_w": [0.05, 0.02],
           "delta_w": 1.0, "force_feedthrough": True, "integrate_force_first": True, "initial_theta": None}


def _parra_vega_force_oracle(gains: dict, context, calls):
    """Per call: (u, signals) of seed 001 eqs. (10)–(19), (36), (37), (43) as the module docstring states them,
    from finite-difference geometry (J_φ⁺ᵀ = J_φ/‖J_φ‖², its rate by differences along dq)."""
    g = gains
    arm, i = context.model, context.constraint.independent_joint
    kd, Gam, Gw = np.array(g["K_d"]), np.array(g["Gamma"]), np.array(g["Gamma_w"])
    theta = arm.theta()
    int_p = int_F = dF = 0.0
    Sp0 = t0 = None
    out = []
    for time, q, dq, f_n, r in calls:
        _, J, _, Qv, dQ = _surface_fd(context, q, dq)
        h = 1e-4
        Jp = J / (J @ J)
        Jn, Jm = _surface_fd(context, q + h * dq, dq)[1], _surface_fd(context, q - h * dq, dq)[1]
        dJp = (Jn / (Jn @ Jn) - Jm / (Jm @ Jm)) / (2 * h)
        e, de = q[i] - r.q[i], dq[i] - r.dq[i]
        Sp = de + g["alpha"] * e
        if t0 is None:
            Sp0, t0 = Sp, time
        Sdp = Sp0 * math.exp(-g["kappa"] * (time - t0))
        Sqp = Sp - Sdp
        sat_p = Sqp / (abs(Sqp) + g["delta"])
        dlam = f_n - r.f_d
        if g["integrate_force_first"] and time != t0:
            dF += DT * dlam
        SqF = dF  # S_dF ≡ 0: ΔF(t0) = 0
        sat_F = SqF / (abs(SqF) + g["delta"])
        vp = r.dq[i] - g["alpha"] * e + Sdp - g["gamma1"] * int_p
        vF = dF + g["gamma2"] * int_F
        ap = r.ddq[i] - g["alpha"] * de - g["kappa"] * Sdp - g["gamma1"] * sat_p
        aF = (dlam if g["force_feedthrough"] else 0.0) + g["gamma2"] * sat_F
        vr = Qv * vp - g["beta"] * Jp * vF
        ar = dQ * vp + Qv * ap - g["beta"] * (dJp * vF + Jp * aF)
        S = dq - vr
        Yr = regressor(q, dq, vr, ar, arm.g)
        w_force = g["eta"] * dF + g["gamma2"] * sat_F + g["eta"] * g["gamma2"] * int_F
        lam_c = r.f_d - w_force
        u = Yr @ theta - kd * S + J * lam_c
        Svp, SvF = Sqp + g["gamma1"] * int_p, SqF + g["gamma2"] * int_F
        rate = -Gam * (Yr.T @ S)
        E = np.full(2, math.nan)
        if g["estimator"] != "gradient":
            dS = dQ * Svp + g["gamma1"] * Qv * sat_p + g["beta"] * (dJp * SvF + g["gamma2"] * Jp * sat_F)
            Yc = regressor(q, dq, S, dS, 0.0)
            E = -kd * S - J * (dlam + w_force) - Yc @ theta
            w = Gw * (E / (np.abs(E) + g["delta_w"]) if g["estimator"] == "vss" else E)
            rate = rate + Gam * ((Yr + Yc).T @ w)
        out.append((u, {"S_p": Sp, "S_dp": Sdp, "S_qp": Sqp, "S_qF": SqF, "S_vp": Svp, "S_vF": SvF, "S1": S[0],
                        "S2": S[1], "force_error": dlam, "lambda_c": lam_c, "E1": E[0], "E2": E[1],
                        "delta_q_ind": e, **dict(zip(THETA_KEYS, theta, strict=True))}))
        theta = theta + DT * rate
        int_p, int_F = int_p + DT * sat_p, int_F + DT * sat_F
        if not g["integrate_force_first"]:
            dF += DT * dlam
    return out


@pytest.mark.parametrize(("task", "dependent"), [("CircleConstraint", 1), ("WallPolish", 1), ("WallPolish", 0)])
@pytest.mark.parametrize("variant", [{}, {"estimator": "robust"}, {"estimator": "vss"},
                                     {"integrate_force_first": False, "force_feedthrough": False}])
def test_parra_vega_force_is_its_law(task, variant, dependent):
    from constrained_envs.tasks import make_task

    t = make_task(task)
    context = _constrained_context(t, dependent)
    gains = {**PVFORCE, **variant}
    c = make_controller("parra_vega_force", task=task, **gains)
    c.reset(context)
    assert c.signals() == {}
    q0, dq0 = t.initial_state()
    calls = [(0.01 + k * DT, q0 + [0.004 * (k + 1), -0.003 * k], dq0 + [0.3, -0.2 * (k + 1)], 9.0 + 4.0 * k,
              t.reference(0.01 + k * DT)) for k in range(3)]
    for (time, q, dq, f_n, r), (u, signals) in zip(calls, _parra_vega_force_oracle(gains, context, calls),
                                                   strict=True):
        got = c.torque(Measurement.from_arrays(time, q, dq, (0.0, 0.0), f_n), r)
        np.testing.assert_allclose(got, u, rtol=1e-6, atol=1e-6)
        sig = c.signals()
        assert set(sig) == set(signals)
        for key, value in signals.items():
            assert sig[key] == pytest.approx(value, rel=1e-6, abs=1e-7, nan_ok=True), key


# --- the n-joint forms on the variants checked above ---------------------------------------------------------
VARIANTS = [("slotine_li", "FreeMotion", {**SL, **v}) for v in ({}, {"sliding": False},
                                                               {"k": [2.0, 3.0], "Phi": [0.5, 50.0]})] + [
    ("slotine_li", "PayloadTracking", {**SL, "space": "cartesian", **v}) for v in ({}, {"sliding": False})] + [
    ("parra_vega_free", "FreeMotion", {**PVF, **v}) for v in (
        {}, {"estimator": "enhanced", "delta": 20.0}, {"parametrization": "physical", "Gamma": [1.0, 2.0, 3.0, 4.0]},
        {"parametrization": "physical", "Gamma": [1.0, 2.0, 3.0, 4.0], "estimator": "enhanced", "delta": 20.0,
         "initial_estimate": "zero"}, {"adapt": False})] + [
    ("parra_vega_fine", task, {**PVFINE, "stabilizer": s}) for task in ("FineMotion", "CircleConstraint")
    for s in ("sliding", "baumgarte")] + [
    ("parra_vega_force", task, {**PVFORCE, **v}) for task in ("WallPolish", "CircleConstraint")
    for v in ({}, {"estimator": "robust"}, {"estimator": "vss"},
              {"integrate_force_first": False, "force_feedthrough": False})] + [
    ("pd", "FreeMotion", {"K_P": [30.0, 50.0], "K_D": [7.0, 3.0], "gravity_compensation": gc}) for gc in (True, False)]


@pytest.mark.parametrize(("name", "task", "gains"), VARIANTS)
def test_the_n_joint_forms_equal_the_oracle_checked_planar_forms_for_every_variant(name, task, gains):
    """Per-joint gains and the branches the tests above check on the planar forms, on the n-joint code."""
    _assert_same_signals(name, _twin_calls(name, task, 3, gains))


def test_n_joint_slotine_li_cartesian_refuses_a_singular_arm():
    from baselines.base import _NDOF_REGISTRY

    c = _NDOF_REGISTRY["slotine_li"](**{**SL, "space": "cartesian"})
    c.reset(CTX)
    with pytest.raises(ValueError, match=r"^slotine_li \(cartesian\) at a kinematic singularity: "
                                         r"q = \[0\.1235, 0\.0\]$"):  # rounded to 4 digits
        c.torque(_m(q=np.array([0.123456, 0.0])), _r())


# --- the policy adapter's edge cases and the base class's default signals ------------------------------------
class _BareEnv(_FakeEnv):
    """An env with no ``prior`` attribute at all (a plain env of another package)."""

    def __getattribute__(self, name):
        if name == "prior":
            raise AttributeError(name)
        return super().__getattribute__(name)


def test_controller_policy_resets_exactly_at_a_new_episode_and_clips_both_ways():
    from baselines.policy import ControllerPolicy

    env = _BareEnv()
    env.task.name = "PayloadTracking"  # its pd gains are not the default entry's
    named = ControllerPolicy("pd", env)
    assert named.controller.gains == make_controller("pd", task="PayloadTracking").gains
    assert not named.controller.gains.gravity_compensation
    rec = _Recorder([80.0, 5])
    policy = ControllerPolicy(rec, env)
    env.physics_step = 3  # the first call resets whatever the step
    action, _ = policy.predict(np.zeros(5))
    np.testing.assert_array_equal(action, [1.0, 0.25])  # clip(80/50), 5/20
    assert len(rec.resets) == 1
    for k, resets in ((3, 1), (0, 2), (0, 3), (1, 3), (4, 3)):  # a repeated step is the same episode; k = 0 a new one
        env.physics_step = k
        policy.predict(np.zeros(5))
        assert len(rec.resets) == resets, k
    policy.reset()
    env.physics_step = 6
    policy.predict(np.zeros(5))  # after reset() the next call resets again
    assert len(rec.resets) == 5
    with pytest.raises(ValueError, match=r"^ControllerPolicy needs an env without a prior \(its action is the "
                                         r"whole torque\)$"):
        ControllerPolicy("pd", _FakeEnv(prior=object()))


def test_a_controller_without_its_own_signals_reports_none():
    from baselines.base import BaseController

    bare = type("Bare", (BaseController,), {"name": "bare", "Gains": make_controller("pd").Gains,
                                             "_reset": lambda self, context: None,
                                             "torque": lambda self, m, r: np.zeros(2)})
    c = bare(**make_controller("pd").gains.model_dump())
    c.reset(CTX)
    assert c.signals() == {} and c.context is CTX
    c._signals["x"] = 1.0
    out = c.signals()
    assert out == {"x": 1.0} and out is not c._signals  # a copy


def test_initial_estimates_of_gains_without_initial_theta_are_the_model():
    from baselines.base import _NDOF_REGISTRY
    from baselines.ndof.common import initial_theta
    from constrained_envs.robots.planar import PlanarRobot

    pd = make_controller("pd", task="FreeMotion").gains  # no initial_theta field
    assert initial_estimate(pd, CTX) == pytest.approx(list(ARM.theta()), rel=1e-15)
    robot = PlanarRobot.from_params(ARM)
    np.testing.assert_allclose(initial_theta(pd, robot), ARM.theta(), rtol=1e-15)
    given = _NDOF_REGISTRY["slotine_li"](**{**SL, "initial_theta": [1, 2, 3, 4, 5, 6, 7]})
    np.testing.assert_array_equal(initial_theta(given.gains, robot), [1, 2, 3, 4, 5, 6, 7])
    short = _NDOF_REGISTRY["slotine_li"](**{**SL, "initial_theta": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match=r"^initial_theta needs 7 entries for this arm, got 3$"):
        short.reset(CTX)


MORE_VARIANTS = [("slotine_li", "FreeMotion", {**SL, **v}) for v in (
    {"k": [0.5, 0.0], "Phi": [0.5, 0.05]}, {"Gamma": 0.5}, {"adapt": False},
    {"initial_theta": [8.0, 2.0, 3.0, 9.0, 3.5, 0.5, 0.25]})] + [
    ("parra_vega_free", "FreeMotion", {**PVF, **v}) for v in (
        {"Gamma": 0.5}, {"initial_estimate": "zero", "Gamma": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]})] + [
    ("parra_vega_fine", "FineMotion", {**PVFINE, "stabilizer": "sliding",
                                       "initial_theta": [8.0, 2.0, 3.0, 9.0, 3.5, 0.5, 0.25]}),
    ("parra_vega_force", "WallPolish", {**PVFORCE, "initial_theta": [8.0, 2.0, 3.0, 9.0, 3.5, 0.5, 0.25]})]


@pytest.mark.parametrize(("name", "task", "gains"), MORE_VARIANTS)
def test_the_n_joint_forms_equal_the_planar_forms_at_small_gains_and_a_given_initial_theta(name, task, gains):
    """Γ and k at most 1 (an adaptation or robust switch must compare with 0), no adaptation, θ̂(t0) given."""
    _assert_same_signals(name, _twin_calls(name, task, 3, gains))


def test_the_panda_physical_map_holds_each_bodys_parameters_per_unit_mass():
    """θ = D p with p = (the bodies' masses, the frictions): D p is the arm's θ, block by block."""
    pytest.importorskip("pinocchio")
    from baselines.ndof.parra_vega_free import physical_map as ndof_physical_map
    from constrained_envs.panda.tasks import make_panda_task

    task = make_panda_task("PandaFreeMotion")
    robot = task.estimated_robot
    D, p = ndof_physical_map(task.context(DT), robot)
    theta, n = robot.theta(), robot.n
    assert D.shape == (10 * n + n, 2 * n) == (len(theta), len(p))
    masses = [robot.model.inertias[j].mass for j in range(1, n + 1)]
    np.testing.assert_allclose(p, [*masses, *np.diag(robot.friction_matrix())], rtol=1e-15)
    np.testing.assert_allclose(D @ p, theta, rtol=1e-13, atol=1e-15)
    for i in range(n):  # body i's ten parameters depend on its mass alone, its own in proportion
        block = np.zeros_like(D[:, i])
        block[10 * i:10 * i + 10] = theta[10 * i:10 * i + 10] / masses[i]
        np.testing.assert_allclose(D[:, i], block, rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(D[10 * n:, n:], np.eye(n))
    planar_D, planar_p = ndof_physical_map(CTX, None)  # a planar context: the planar map
    np.testing.assert_array_equal(planar_D, physical_map(ARM))
    np.testing.assert_array_equal(planar_p, [ARM.m1, ARM.m2, ARM.b1, ARM.b2])


@pytest.mark.parametrize("parametrization", ["physical", "base"])
def test_parra_vega_free_on_the_panda_first_call_is_inverse_dynamics(parametrization):
    """At t0 S_q = 0, so dq_r = dq and u = RNEA(q, dq, ddq_d − α Δdq − κ S) + B dq (pinocchio)."""
    pin = pytest.importorskip("pinocchio")
    from baselines.base import _NDOF_REGISTRY
    from constrained_envs.panda.context import JointMeasurement, JointReference
    from constrained_envs.panda.tasks import make_panda_task

    task = make_panda_task("PandaFreeMotion")
    est = task.estimated_robot
    alpha, kappa = np.linspace(3.0, 5.0, 7), 2.0
    n_adapted = 14 if parametrization == "physical" else len(est.theta())
    c = _NDOF_REGISTRY["parra_vega_free"](**{**PVF, "alpha": list(alpha), "K_D": list(np.linspace(5, 11, 7)),
                                             "gamma": 3.0, "P": 0.01, "Gamma": [0.5] * n_adapted,
                                             "parametrization": parametrization})
    c.reset(task.context(DT))
    rng = np.random.default_rng(3)
    q = task.initial_state()[0] + rng.uniform(-0.2, 0.2, 7)
    dq, qd, dqd, ddqd = (rng.uniform(-0.5, 0.5, 7), q + rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.5, 0.5, 7),
                         rng.uniform(-2, 2, 7))
    p, J, jdq = est.tool_kinematics(qd, dqd)
    u = c.torque(JointMeasurement(0.1, q, dq, np.zeros(3), 0.0),
                 JointReference(0.1, qd, dqd, ddqd, p, J @ dqd, J @ ddqd + jdq, 0.0))
    S = dq - dqd + alpha * (q - qd)
    a = ddqd - alpha * (dq - dqd) - kappa * S
    want = pin.rnea(est.model, est.data, q, dq, a) + est.friction_matrix() @ dq
    np.testing.assert_allclose(u, want, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(c.theta_hat, est.theta(), rtol=1e-12, atol=1e-14)  # S_r = 0: no update


def test_n_joint_slotine_li_cartesian_refuses_a_redundant_arm():
    pytest.importorskip("pinocchio")
    from baselines.base import _NDOF_REGISTRY
    from constrained_envs.panda.tasks import make_panda_task

    scalars = {"Lambda": 4.0, "K_D": 11.0, "K_P": 80.0, "Gamma": 1.0, "Phi": 0.05}  # one entry for any arm
    c = _NDOF_REGISTRY["slotine_li"](**{**SL, **scalars, "space": "cartesian"})
    with pytest.raises(ValueError, match=r"^slotine_li space 'cartesian' needs a non-redundant arm \(as many "
                                         r"joints as task coordinates\); this arm has 7 joints$"):
        c.reset(make_panda_task("PandaFreeMotion").context(DT))


def test_make_controller_takes_the_gain_set_asked_for_and_names_the_known_tasks():
    from constrained_envs.registration import PANDA_TASK_NAMES, TASK_NAMES

    paper = make_controller("parra_vega_force", task="WallPolish", gain_set="paper")
    stable = make_controller("parra_vega_force", task="WallPolish")
    assert (paper.gains.beta, stable.gains.beta) == (5.0, 0.05)  # configs/baselines/parra_vega_force.yaml
    known = [*TASK_NAMES, *PANDA_TASK_NAMES]
    with pytest.raises(ValueError) as err:
        make_controller("pd", task="NoSuchTask")
    assert str(err.value) == f"unknown task 'NoSuchTask'; known: {known}"


def test_a_new_controller_has_no_context_nor_signals_and_its_gain_file_is_named(monkeypatch):
    from baselines import base
    from constrained_envs.config_files import packaged_path

    bare = type("Bare2", (base.BaseController,), {"name": "bare2", "Gains": make_controller("pd").Gains,
                                                   "_reset": lambda self, context: None,
                                                   "torque": lambda self, m, r: np.zeros(2)})
    c = bare(**make_controller("pd").gains.model_dump())
    assert c.context is None and c.signals() == {}
    calls = []
    real = base.read_mapping
    monkeypatch.setattr(base, "read_mapping", lambda path, label: calls.append((path, label)) or real(path, label))
    base.load_gains("slotine_li", "PandaFreeMotion")
    base.load_gains("pd", "FreeMotion")
    assert calls == [(packaged_path("panda_baselines", "slotine_li"), "configs/panda_baselines/slotine_li.yaml"),
                     (packaged_path("baselines", "pd"), "configs/baselines/pd.yaml")]


@pytest.mark.parametrize(("table", "task", "gain_set", "message"), [
    ({"WallPolish": {"K_P": 1.0}}, "FreeMotion", None,
     "configs/baselines/pd.yaml has no entry for task 'FreeMotion' and no 'default' entry"),
    ({"default": []}, "FreeMotion", None,
     "configs/baselines/pd.yaml: entry 'default' must be a mapping of gains (or of gain sets), got []"),
    ({"default": {}}, "FreeMotion", None,
     "configs/baselines/pd.yaml: entry 'default' must be a mapping of gains (or of gain sets), got {}"),
    ({"default": {"paper": {}, "K_P": 1.0}}, None, None,
     "configs/baselines/pd.yaml: entry 'default' mixes gain sets ['paper', 'stable'] with gains ['K_P']"),
    ({"default": {"paper": {"K_P": 1.0}}}, None, None,
     "gain_set 'stable' not in configs/baselines/pd.yaml for task None; have ['paper']"),
    ({"default": {"stable": 3}}, None, None,
     "configs/baselines/pd.yaml: gain set default/stable must be a mapping of gains, got 3"),
    ({"default": {"K_P": 1.0}}, None, "stable",
     "configs/baselines/pd.yaml has a single gain set for task None; gain_set must be None or 'paper'"),
])
def test_load_gains_names_the_file_and_what_is_wrong(monkeypatch, table, task, gain_set, message):
    from baselines import base

    monkeypatch.setattr(base, "read_mapping", lambda path, label: table)
    with pytest.raises(ValueError) as err:
        base.load_gains("pd", task, gain_set)
    assert str(err.value) == message


def test_load_gains_single_sets_and_unknown_controllers(monkeypatch):
    from baselines import base

    monkeypatch.setattr(base, "read_mapping", lambda path, label: {"default": {"K_P": 1.0}})
    assert base.load_gains("pd", None, "paper") == base.load_gains("pd", None) == {"K_P": 1.0}
    with pytest.raises(ValueError) as err:
        base.controller_class("nope")
    assert str(err.value) == f"unknown controller 'nope'; known: {base.controller_names()}"
