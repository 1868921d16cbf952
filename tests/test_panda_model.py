"""The Panda's one source of truth (configs/robots/panda.yaml) applied to the pybullet_data URDF:
pinocchio's model against PyBullet's own dynamics, the seam's identities, the published DH
kinematics, the regressors, and no placeholder inertia in a simulation."""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from constrained_envs.robots.description import inertia_matrix, load_description, mass_beyond  # noqa: E402
from constrained_envs.robots.pinocchio_robot import PinocchioRobot  # noqa: E402
from tests.robot_identities import (  # noqa: E402
    christoffel_symmetry_error,
    inverse_mass_and_bias_error,
    jacobian_error,
    jdot_error,
    regressor_error,
    skew_error,
    tool_motion_error,
)

DESC = load_description("panda")
ROBOT = PinocchioRobot.from_description(DESC)
#: The URDF's placeholder: every link of pybullet_data's panda.urdf has this inertia (kg m²).
PLACEHOLDER = 0.1


def _states(seed: int, n: int = 4):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(DESC.limits.position_lower), np.array(DESC.limits.position_upper)
    for _ in range(n):
        yield rng.uniform(lo, hi), rng.uniform(-2, 2, 7), rng.uniform(-2, 2, 7), rng.uniform(-5, 5, 7)


@pytest.fixture(scope="module")
def sim():
    from constrained_envs.sim.panda_sim import PandaSimulation

    s = PandaSimulation(DESC, surface=None)
    yield s
    s.close()


def test_pybullet_equals_pinocchio(sim):
    for q, dq, _, ddq in _states(0):
        np.testing.assert_allclose(sim.mass_matrix(q), ROBOT.mass_matrix(q), rtol=0, atol=1e-9)
        expected = ROBOT.mass_matrix(q) @ ddq + ROBOT.coriolis_matrix(q, dq) @ dq + ROBOT.gravity(q)
        np.testing.assert_allclose(sim.inverse_dynamics(q, dq, ddq), expected, rtol=0, atol=1e-9)


def test_no_placeholder_inertia_reaches_the_simulation(sim):
    for link, mass, diagonal in sim.link_dynamics():
        spec = DESC.inertial[link] if link in DESC.inertial else None
        if spec is None:  # the tool: a solid sphere
            assert mass == pytest.approx(DESC.tool.mass)
            continue
        assert mass == pytest.approx(spec.mass, abs=1e-12)
        principal = np.linalg.eigvalsh(inertia_matrix(spec.inertia))
        np.testing.assert_allclose(np.sort(diagonal), principal, rtol=1e-9, atol=1e-12)
        assert not np.any(np.isclose(diagonal, PLACEHOLDER))


def test_a_link_without_parameters_is_an_error():
    from constrained_envs.robots.description import robot_urdf

    inertial = dict(DESC.inertial)
    del inertial["panda_hand"]
    with pytest.raises(ValueError, match=r"no inertial for link\(s\) \['panda_hand'\].*placeholders"):
        robot_urdf(DESC.model_copy(update={"inertial": inertial}))


@pytest.mark.parametrize("seed", range(3))
def test_seam_identities(seed):
    for q, dq, v, a in _states(seed):
        assert regressor_error(ROBOT, q, dq, v, a) < 1e-9
        assert skew_error(ROBOT, q, dq) < 1e-6
        assert christoffel_symmetry_error(ROBOT, q, dq, v) < 1e-9
        assert jacobian_error(ROBOT, q) < 1e-8
        assert jdot_error(ROBOT, q, dq) < 1e-7
        assert tool_motion_error(ROBOT, q, dq) < 1e-12
        assert inverse_mass_and_bias_error(ROBOT, q, dq, 1.3 * ROBOT.theta()) < 1e-9


def test_mass_matrix_rate_is_c_plus_c_transpose():
    for q, dq, _, _ in _states(5):
        # Ṁ = C + Cᵀ for the Christoffel C (Ṁ − 2C skew); pinocchio's computeCoriolisMatrix is that C
        C = ROBOT.coriolis_matrix(q, dq)
        h = 1e-6
        Mdot = (ROBOT.mass_matrix(q + h * dq) - ROBOT.mass_matrix(q - h * dq)) / (2 * h)
        np.testing.assert_allclose(Mdot, C + C.T, rtol=0, atol=1e-7)


def _dh_flange(q: np.ndarray) -> np.ndarray:
    """Flange position from the YAML's modified DH table (Craig), independent of the URDF."""
    k = DESC.kinematics
    T = np.eye(4)
    for a, d, alpha, qi in zip(k.a, k.d, k.alpha, q):
        ca, sa, cq, sq = np.cos(alpha), np.sin(alpha), np.cos(qi), np.sin(qi)
        T = T @ np.array([[cq, -sq, 0, a], [sq * ca, cq * ca, -sa, -sa * d], [sq * sa, cq * sa, ca, ca * d],
                          [0, 0, 0, 1]])
    return (T @ np.array([0.0, 0.0, k.d_flange, 1.0]))[:3]


def test_urdf_kinematics_are_the_published_dh():
    fid = ROBOT.model.getFrameId("panda_link8")
    for q, *_ in _states(3):
        pin.framesForwardKinematics(ROBOT.model, ROBOT.data, q)
        # the URDF writes π/2 as 1.57079632679 (1e-12 off): agreement to 1e-9 m
        np.testing.assert_allclose(ROBOT.data.oMf[fid].translation, _dh_flange(q), rtol=0, atol=1e-9)


def test_theta_round_trip_and_perturbation():
    theta = ROBOT.theta()
    assert len(theta) == len(ROBOT.theta_names) == 77
    same = ROBOT.with_theta(theta)
    q = np.array([0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.7])
    np.testing.assert_allclose(same.mass_matrix(q), ROBOT.mass_matrix(q), rtol=0, atol=1e-14)
    heavier = ROBOT.with_theta(theta * 1.25)
    np.testing.assert_allclose(heavier.mass_matrix(q), 1.25 * ROBOT.mass_matrix(q), rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="theta needs 77"):
        ROBOT.with_theta(theta[:10])


def test_joint_torque_regressor_is_rnea():
    for q, dq, _, a in _states(4):
        R = ROBOT.torque_regressor(q, dq, a)
        assert R.shape == (7, 70)
        rnea = pin.rnea(ROBOT.model, ROBOT.data, q, dq, a)
        np.testing.assert_allclose(R @ ROBOT.theta()[:70], rnea, rtol=0, atol=1e-9)


def test_sensor_carries_the_hand_fingers_and_tool():
    assert mass_beyond(DESC, DESC.sensor_joint) == pytest.approx(0.73 + 2 * 0.015 + DESC.tool.mass)
