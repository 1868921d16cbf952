"""The n-joint controllers on the Panda against pinocchio's own dynamics (independent oracles: CRBA,
computeCoriolisMatrix, computeGeneralizedGravity, RNEA, ABA), and the task plane's joint-space geometry
against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from baselines import make_controller  # noqa: E402
from constrained_envs.panda.context import JointMeasurement, JointReference  # noqa: E402
from constrained_envs.panda.tasks import make_panda_task  # noqa: E402
from constrained_envs.robots.constraint import pinv_T, pinv_T_dot  # noqa: E402

FREE = make_panda_task("PandaFreeMotion")
FINE = make_panda_task("PandaFineMotion")


def _state(seed: int, task=FREE):
    rng = np.random.default_rng(seed)
    q = task.initial_state()[0] + rng.uniform(-0.2, 0.2, 7)
    dq, qd, dqd, ddqd = rng.uniform(-0.5, 0.5, 7), q + rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.5, 0.5, 7), \
        rng.uniform(-2, 2, 7)
    m = JointMeasurement(0.1, q, dq, np.zeros(3), 0.0)
    p, J, jdq = task.robot.tool_kinematics(qd, dqd)
    r = JointReference(0.1, qd, dqd, ddqd, p, J @ dqd, J @ ddqd + jdq, 0.0)
    return m, r


def _dynamics(robot, q, dq):
    M = pin.crba(robot.model, robot.data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(robot.model, robot.data, q, dq).copy()
    g = pin.computeGeneralizedGravity(robot.model, robot.data, q).copy()
    return M, C, g


@pytest.mark.parametrize("seed", range(3))
def test_pd_is_its_formula(seed):
    c = make_controller("pd", task="PandaFreeMotion")
    c.reset(FREE.context(1e-3))
    m, r = _state(seed)
    kp, kd = np.array(c.gains.K_P), np.array(c.gains.K_D)
    g = pin.computeGeneralizedGravity(FREE.estimated_robot.model, FREE.estimated_robot.data, m.q)
    np.testing.assert_allclose(c.torque(m, r), -kp * (m.q - r.q) - kd * (m.dq - r.dq) + g, rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", range(3))
def test_pd_ff_and_computed_torque_are_their_formulas(seed):
    m, r = _state(seed)
    est = FREE.estimated_robot
    M, C, g = _dynamics(est, m.q, m.dq)
    B = est.friction_matrix()
    ff = make_controller("pd_ff", task="PandaFreeMotion")
    ff.reset(FREE.context(1e-3))
    kp, kd = np.array(ff.gains.K_P), np.array(ff.gains.K_D)
    expected = M @ r.ddq + C @ r.dq + g + B @ r.dq - kp * (m.q - r.q) - kd * (m.dq - r.dq)
    np.testing.assert_allclose(ff.torque(m, r), expected, rtol=0, atol=1e-9)
    ct = make_controller("computed_torque", task="PandaFreeMotion")
    ct.reset(FREE.context(1e-3))
    a = r.ddq - ct.gains.K_V[0] * (m.dq - r.dq) - ct.gains.K_P[0] * (m.q - r.q)
    rnea = pin.rnea(est.model, est.data, m.q, m.dq, a) + B @ m.dq
    np.testing.assert_allclose(ct.torque(m, r), rnea, rtol=0, atol=1e-9)


def test_slotine_li_torque_and_first_update():
    m, r = _state(4)
    c = make_controller("slotine_li", task="PandaFreeMotion")
    c.reset(FREE.context(1e-3))
    est = FREE.estimated_robot
    lam, kd = c.gains.Lambda[0], np.array(c.gains.K_D)
    vr, ar = r.dq - lam * (m.q - r.q), r.ddq - lam * (m.dq - r.dq)
    s = m.dq - vr
    M, C, g = _dynamics(est, m.q, m.dq)
    expected = M @ ar + C @ vr + g + est.friction_matrix() @ vr - kd * s
    theta0 = c.theta_hat
    np.testing.assert_allclose(c.torque(m, r), expected, rtol=0, atol=1e-9)
    Y = est.regressor(m.q, m.dq, vr, ar)
    np.testing.assert_allclose(c.theta_hat - theta0, -1e-3 * np.array(c.gains.Gamma) * (Y.T @ s), rtol=1e-12,
                               atol=1e-15)


def test_fine_motion_makes_the_models_normal_acceleration_follow_the_stabiliser():
    """With λ_c, the estimated arm's forward dynamics (ABA) gives d²φ'/dt² = u_cs."""
    m, r = _state(5, FINE)
    c = make_controller("parra_vega_fine", task="PandaFineMotion")
    ctx = FINE.context(1e-3)
    c.reset(ctx)
    u = c.torque(m, r)
    est, plane = FINE.estimated_robot, ctx.constraint
    ddq = pin.aba(est.model, est.data, m.q, m.dq, u - est.friction_matrix() @ m.dq)
    _, J, jdq = plane.geometry(est, m.q, m.dq)
    assert float(J @ ddq) + jdq == pytest.approx(c.signals()["u_cs1"], abs=1e-7)


def test_plane_geometry_against_finite_differences():
    plane, robot = FINE.controller_constraint, FINE.robot
    rng = np.random.default_rng(6)
    q, dq = FINE.initial_state()[0] + rng.uniform(-0.1, 0.1, 7), rng.uniform(-0.5, 0.5, 7)
    phi, J, jdq = plane.geometry(robot, q, dq)
    h = 1e-6
    phi_of = lambda x: plane.value_at(robot.tool_position(x)) + plane.offset  # noqa: E731
    np.testing.assert_allclose(J, [(phi_of(q + h * e) - phi_of(q - h * e)) / (2 * h) for e in np.eye(7)],
                               rtol=0, atol=1e-8)
    dJ = plane.dJ_phi(robot, q, dq)
    np.testing.assert_allclose(dJ, (plane.J_phi(robot, q + h * dq) - plane.J_phi(robot, q - h * dq)) / (2 * h),
                               rtol=0, atol=1e-7)
    assert float(dJ @ dq) == pytest.approx(jdq, abs=1e-9)
    Q, dQ = plane.Q(J), plane.dQ(J, dJ)
    assert Q.shape == (7, 6) and np.linalg.matrix_rank(Q) == 6
    np.testing.assert_allclose(J @ Q, 0.0, atol=1e-14)
    np.testing.assert_allclose(dQ, (plane.Q(plane.J_phi(robot, q + h * dq)) - plane.Q(plane.J_phi(robot, q - h * dq)))
                               / (2 * h), rtol=0, atol=1e-6)
    v = rng.uniform(-1, 1, 6)
    np.testing.assert_allclose(plane.Q_times(J, v), Q @ v, rtol=0, atol=1e-14)
    np.testing.assert_allclose(plane.dQ_times(J, dJ, v), dQ @ v, rtol=0, atol=1e-13)
    assert float(J @ pinv_T(J)) == pytest.approx(1.0, abs=1e-14)
    dP = (pinv_T(plane.J_phi(robot, q + h * dq)) - pinv_T(plane.J_phi(robot, q - h * dq))) / (2 * h)
    np.testing.assert_allclose(pinv_T_dot(J, dJ), dP, rtol=0, atol=1e-5)


def test_a_controller_without_an_n_joint_form_is_a_clear_error():
    with pytest.raises(ValueError, match="su_stepanenko.*no n-joint form"):
        make_controller("su_stepanenko", task="PandaWallPolish")


def test_gains_of_the_wrong_length_name_the_gain():
    c = make_controller("pd", task="PandaFreeMotion", K_P=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"pd.K_P needs 1 or 7 entries"):
        c.reset(FREE.context(1e-3))


def test_the_one_pass_constraint_terms_equal_the_separate_ones_bit_for_bit():
    """``Q_terms`` and ``pinv_T_and_dot`` (the controllers' hot path) against ``Q_times``, ``dQ_times``,
    ``pinv_T`` and ``pinv_T_dot`` on random rows."""
    from constrained_envs.robots.constraint import TaskPlane, pinv_T, pinv_T_and_dot, pinv_T_dot

    rng = np.random.default_rng(5)
    plane = TaskPlane((1.0, 0.0, 0.0), 0.55, 0.0, 3)
    for _ in range(50):
        J, dJ, v, a = rng.normal(size=7), rng.normal(size=7), rng.normal(size=6), rng.normal(size=6)
        qv, qa = plane.Q_terms(J, dJ, v, a)
        np.testing.assert_array_equal(qv, plane.Q_times(J, v))
        np.testing.assert_array_equal(qa, plane.dQ_times(J, dJ, v) + plane.Q_times(J, a))
        p, dp = pinv_T_and_dot(J, dJ)
        np.testing.assert_array_equal(p, pinv_T(J))
        np.testing.assert_array_equal(dp, pinv_T_dot(J, dJ))
