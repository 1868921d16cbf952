"""Property-based tests (hypothesis) of the model identities over random states and parameters.

The oracle is the mechanics itself, not the model's formulas: the inertia
matrix is read off the kinetic energy of the two links (centre-of-mass
velocities from the link geometry, polarisation of the quadratic form), the
Coriolis matrix is the Christoffel form of finite differences of that
matrix, gravity the finite-difference gradient of the potential energy, and
the constraint Jacobian and its rate finite differences of φ(q) along q and
of J_φ along the motion.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from constrained_envs.model import (
    ArmParams,
    CircleConstraint,
    PlaneConstraint,
    coriolis_matrix,
    gravity_torque,
    mass_matrix,
    regressor,
)
from constrained_envs.model.planar import constraint_geometry

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True)
angle = st.floats(-math.pi, math.pi)
rate = st.floats(-5.0, 5.0)


@st.composite
def arms(draw) -> ArmParams:
    l1, l2 = draw(st.floats(0.2, 2.0)), draw(st.floats(0.2, 2.0))
    return ArmParams(l1=l1, l2=l2, lc1=draw(st.floats(0.05, 1.0)) * l1, lc2=draw(st.floats(0.05, 1.0)) * l2,
                     m1=draw(st.floats(0.1, 20.0)), m2=draw(st.floats(0.1, 20.0)), I1=draw(st.floats(0.0, 2.0)),
                     I2=draw(st.floats(0.0, 2.0)), b1=draw(st.floats(0.0, 5.0)), b2=draw(st.floats(0.0, 5.0)),
                     g=draw(st.floats(0.0, 10.0)))


pairs = st.tuples(angle, angle).map(np.array)
rates = st.tuples(rate, rate).map(np.array)


def kinetic_energy(arm: ArmParams, q: np.ndarray, dq: np.ndarray) -> float:
    """½ Σ (m |v_c|² + I ω²) of the two links, from their centre-of-mass positions."""
    q1, q12 = q[0], q[0] + q[1]
    w1, w12 = dq[0], dq[0] + dq[1]
    v1 = arm.lc1 * w1 * np.array([-math.sin(q1), math.cos(q1)])
    v2 = (arm.l1 * w1 * np.array([-math.sin(q1), math.cos(q1)])
          + arm.lc2 * w12 * np.array([-math.sin(q12), math.cos(q12)]))
    return 0.5 * (arm.m1 * v1 @ v1 + arm.I1 * w1**2 + arm.m2 * v2 @ v2 + arm.I2 * w12**2)


def potential_energy(arm: ArmParams, q: np.ndarray) -> float:
    z1 = arm.lc1 * math.sin(q[0])
    z2 = arm.l1 * math.sin(q[0]) + arm.lc2 * math.sin(q[0] + q[1])
    return arm.g * (arm.m1 * z1 + arm.m2 * z2)


def inertia_from_energy(arm: ArmParams, q: np.ndarray) -> np.ndarray:
    """H_ij = T(e_i + e_j) − T(e_i) − T(e_j) (T is quadratic in the rates: exact)."""
    e = np.eye(2)
    t = [kinetic_energy(arm, q, e[i]) for i in range(2)]
    return np.array([[2 * t[i] if i == j else kinetic_energy(arm, q, e[i] + e[j]) - t[i] - t[j]
                      for j in range(2)] for i in range(2)])


def christoffel_coriolis(arm: ArmParams, q: np.ndarray, dq: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """C_ij = Σ_k ½ (∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i) dq_k, with central differences of H."""
    dH = [(inertia_from_energy(arm, q + h * e) - inertia_from_energy(arm, q - h * e)) / (2 * h) for e in np.eye(2)]
    return np.array([[sum(0.5 * (dH[k][i, j] + dH[j][i, k] - dH[i][j, k]) * dq[k] for k in range(2))
                      for j in range(2)] for i in range(2)])


def gravity_from_energy(arm: ArmParams, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.array([(potential_energy(arm, q + h * e) - potential_energy(arm, q - h * e)) / (2 * h)
                     for e in np.eye(2)])


@SETTINGS
@given(arms(), pairs, rates, rates, st.tuples(rate, rate).map(np.array))
def test_regressor_times_theta_is_the_lagrangian_dynamics(arm, q, dq, v, a):
    H, C, G = inertia_from_energy(arm, q), christoffel_coriolis(arm, q, dq), gravity_from_energy(arm, q)
    expected = H @ a + C @ v + G + np.diag([arm.b1, arm.b2]) @ v
    scale = 1.0 + np.abs(H).max() * (1 + np.abs(a).max() + np.abs(dq).max() * np.abs(v).max()) + np.abs(G).max()
    np.testing.assert_allclose(regressor(q, dq, v, a, arm.g) @ arm.theta(), expected, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(mass_matrix(arm, q), H, rtol=0, atol=1e-12 * (1 + np.abs(H).max()))
    np.testing.assert_allclose(gravity_torque(arm, q), G, rtol=0, atol=1e-7 * (1 + np.abs(G).max()))


@SETTINGS
@given(arms(), pairs, rates, st.tuples(rate, rate).map(np.array))
def test_dH_minus_2C_is_skew_symmetric(arm, q, dq, x):
    h = 1e-6
    dH = (mass_matrix(arm, q + h * dq) - mass_matrix(arm, q - h * dq)) / (2 * h)  # dH/dt along dq
    N = dH - 2 * coriolis_matrix(arm, q, dq)
    scale = 1.0 + np.abs(dH).max()
    np.testing.assert_allclose(N, -N.T, rtol=0, atol=1e-7 * scale)
    assert abs(x @ N @ x) <= 1e-7 * scale * (1 + x @ x)
    np.testing.assert_allclose(mass_matrix(arm, q), mass_matrix(arm, q).T, rtol=0, atol=0)  # symmetric
    assert np.linalg.eigvalsh(mass_matrix(arm, q)).min() > 0  # positive definite


surfaces = st.one_of(
    st.builds(lambda a, d, j: PlaneConstraint(dependent_joint=j, offset=0.0, normal=(math.cos(a), math.sin(a)),
                                              distance=d), st.floats(-math.pi, math.pi), st.floats(0.1, 1.5),
              st.integers(0, 1)),
    st.builds(lambda r, j: CircleConstraint(dependent_joint=j, offset=0.0, radius=r), st.floats(0.3, 2.5),
              st.just(1)),
)


@SETTINGS
@given(arms(), surfaces, pairs, rates)
def test_J_phi_Q_is_zero_and_J_phi_is_the_gradient_of_phi(arm, surface, q, dq):
    try:
        phi, J1, J2, dJ1, dJ2, Q1, Q2, dQ1, dQ2 = constraint_geometry(surface, arm.l1, arm.l2, *q, *dq)
    except ValueError:  # the dependent joint is singular here (|J_φ| < 1e-9): nothing to check
        return
    scale = arm.l1 + arm.l2
    assert abs(J1 * Q1 + J2 * Q2) <= 1e-9 * scale * (1 + abs(Q1) + abs(Q2))
    if abs(J2 if surface.dependent_joint == 1 else J1) < 1e-3 * scale:
        return  # near singular: Q is large and the rate check ill-conditioned
    h = 1e-6
    grad = [(surface.phi(arm, q + h * e) - surface.phi(arm, q - h * e)) / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose([J1, J2], grad, rtol=0, atol=1e-7 * scale)
    J = lambda qq: np.array(constraint_geometry(surface, arm.l1, arm.l2, *qq, *dq)[1:3])  # noqa: E731
    np.testing.assert_allclose([dJ1, dJ2], (J(q + h * dq) - J(q - h * dq)) / (2 * h), rtol=0,
                               atol=1e-6 * scale * (1 + np.abs(dq).max() ** 2))
    # d/dt (J_φ Q) = 0 along the motion: dJ_φ Q + J_φ dQ = 0
    assert abs(dJ1 * Q1 + dJ2 * Q2 + J1 * dQ1 + J2 * dQ2) <= 1e-8 * scale * (1 + np.abs(dq).max()) * (
        1 + abs(Q1) + abs(Q2) + abs(dQ1) + abs(dQ2))
