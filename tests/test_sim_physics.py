"""PyBullet simulation of the arm against the numpy model (SPEC §1, §2, §6): URDF split and dynamics, tool
kinematics, free rollout against RK4, static presses and sliding contact (compliance, Coulomb friction).
State, lifetime, rendering and bad input are in test_sim_interface.py."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet
import pytest
from sim_helpers import CIRCLE, FREE_MOTION, PAYLOAD, POINT_MASS, R_CIRCLE, WALL, WALL_POLISH, X_W

from constrained_envs.model import (
    PlaneConstraint,
    coriolis_matrix,
    friction_matrix,
    gravity_torque,
    inverse_dynamics,
    inverse_kinematics,
    jacobian,
    joint_reference,
    mass_matrix,
    rk4_step,
    tool_position,
    tool_velocity,
)
from constrained_envs.sim import ArmSimulation, ContactModel, arm_urdf, split_link2

ARMS = {"wall_polish": WALL_POLISH, "point_mass": POINT_MASS, "payload": PAYLOAD,
        "free_motion": FREE_MOTION}

F_D = 20.0
INSIDE = 1e-5  # start the tool centre this far inside the surface (SPEC §6)


def circle_q(q1: float) -> np.ndarray:
    """Point-mass arm pose with the tool centre INSIDE m inside the circle."""
    r = R_CIRCLE - INSIDE
    return np.array([q1, math.acos((r * r - 1.64) / 1.6)])


# --------------------------------------------------------------------- URDF / model
def test_split_link2_is_exact():
    for tool_mass in (0.0, 0.05, 0.5):
        s = split_link2(WALL_POLISH, tool_mass)
        m = s.mass + s.tool_mass
        com = (s.mass * s.com + s.tool_mass * WALL_POLISH.l2) / m
        inertia = s.inertia + s.mass * (s.com - com) ** 2 + s.tool_mass * (WALL_POLISH.l2 - com) ** 2
        assert m == pytest.approx(WALL_POLISH.m2, abs=1e-12)
        assert com == pytest.approx(WALL_POLISH.lc2, abs=1e-12)
        assert inertia == pytest.approx(WALL_POLISH.I2, abs=1e-12)
    with pytest.raises(ValueError, match="tool_mass"):
        split_link2(WALL_POLISH, 7.0)
    with pytest.raises(ValueError, match="I2"):
        split_link2(WALL_POLISH, 3.0)  # would need more inertia than I2 about the COM
    # point mass at l2: any split leaves no inertia about the COM (0 up to round-off, clamped at 0 below)
    assert split_link2(POINT_MASS, 0.1).inertia == pytest.approx(0.0, abs=1e-12)
    assert "<collision>" in arm_urdf(WALL_POLISH) and arm_urdf(WALL_POLISH).count("<collision>") == 1


@pytest.mark.parametrize("name", list(ARMS))
@pytest.mark.parametrize("tool_mass", [0.0, 0.05])
def test_model_matches_pybullet(sims, name, tool_mass):
    params = ARMS[name]
    sim = sims(params, None, tool_mass=tool_mass)
    rng = np.random.default_rng(1)
    B0 = friction_matrix(params)
    err_h = err_id = 0.0
    for _ in range(50):
        q, dq, ddq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        err_h = max(err_h, np.abs(sim.mass_matrix(q) - mass_matrix(params, q)).max())
        ref = inverse_dynamics(params, q, dq, ddq) - B0 @ dq  # PyBullet knows no B0
        err_id = max(err_id, np.abs(sim.inverse_dynamics(q, dq, ddq) - ref).max())
    assert err_h < 1e-9
    assert err_id < 1e-9


def test_tool_frame_matches_model_kinematics(sims):
    sim = sims(WALL_POLISH, None)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 2)
        sim.reset(q, np.zeros(2))
        state = pybullet.getLinkState(sim.body_id, 2, computeForwardKinematics=True,
                                      physicsClientId=sim.client_id)
        x, y, z = state[4]
        assert y == pytest.approx(0.0, abs=1e-6)
        np.testing.assert_allclose((x, z), tool_position(WALL_POLISH, q), atol=1e-6)  # float32


# ------------------------------------------------------------------ free rollout
def _rollout(sim_params, model_params, dt, seconds=2.0):
    sim = ArmSimulation(sim_params, None, dt=dt)
    try:
        q = np.array([-math.pi / 2, 0.0])
        dq = np.zeros(2)
        sim.reset(q, dq)
        for k in range(int(round(seconds / dt))):
            t = k * dt
            tau = np.array([60.0 * math.sin(2 * t), 20.0 * math.cos(3 * t)])
            sim.step(tau)
            q, dq = rk4_step(model_params, q, dq, tau, dt)
        return float(np.abs(sim.q - q).max())
    finally:
        sim.close()


@pytest.mark.parametrize("b", [0.0, 2.0])
def test_torque_rollout_matches_rk4_to_first_order(b):
    """PyBullet integrates at first order (SPEC §6: 0.02–0.05 rad over 2 s at 1 ms).

    Measured: 0.030 rad (b = 0) and 0.0055 rad (b = 2) at 1 ms; halving dt halves it.
    """
    params = dataclasses.replace(WALL_POLISH, b1=b, b2=b)
    d = _rollout(params, params, 1e-3)
    assert 1e-4 < d < 0.1
    if b == 0.0:
        ratio = d / _rollout(params, params, 5e-4)
        assert 1.7 < ratio < 2.3  # first order
    else:
        # the viscous friction is really applied: ignoring it in the model is far worse
        assert _rollout(params, WALL_POLISH, 1e-3) > 10 * d


# ------------------------------------------------------------------ static press
def _press(sim, q, surface, params, steps=300):
    sim.reset(q, np.zeros(2))
    tau = gravity_torque(params, q) + surface.J_phi(params, q) * F_D
    fn, ft = [], []
    for _ in range(steps):
        sim.step(tau)
        fn.append(sim.contact_normal_force())
        n = surface.gradient(tool_position(params, sim.q))
        ft.append(-float(n @ sim.tool_force()))
    return np.array(fn), np.array(ft)


@pytest.mark.parametrize(("tilt", "tool_mass"), [(0.0, 0.0), (0.4, 0.0), (0.4, 0.05)])
def test_static_press_on_wall_reads_desired_force(sims, tilt, tool_mass):
    wall = PlaneConstraint(dependent_joint=1, offset=0.0, normal=(math.cos(tilt), math.sin(tilt)),
                           distance=X_W)
    sim = sims(WALL_POLISH, wall, tool_mass=tool_mass)
    # tool centre INSIDE beyond the constraint line, z = -0.35 along the wall
    n, t = np.array(wall.normal), np.array([-wall.normal[1], wall.normal[0]])
    q = inverse_kinematics(WALL_POLISH, (X_W + INSIDE) * n - 0.35 * t)
    fn, ft = _press(sim, q, wall, WALL_POLISH)
    assert np.mean(fn[-100:]) == pytest.approx(F_D, rel=0.01)
    assert np.mean(ft[-100:]) == pytest.approx(F_D, rel=0.01)
    assert np.abs(fn[-100:] - F_D).max() < 0.01 * F_D
    assert np.abs(sim.q - q).max() < 1e-6  # the arm stays at rest


def test_growth_offset_is_ignored_for_geometry(sims):
    for real, grown in (
        (WALL, dataclasses.replace(WALL, offset=0.001)),
        (CIRCLE, dataclasses.replace(CIRCLE, offset=0.001)),
    ):
        a, b = sims(WALL_POLISH, real), sims(WALL_POLISH, grown)
        pa = pybullet.getBasePositionAndOrientation(a.surface_id, physicsClientId=a.client_id)
        pb = pybullet.getBasePositionAndOrientation(b.surface_id, physicsClientId=b.client_id)
        assert pa == pb


def test_static_press_on_sphere_reads_desired_force(sims):
    sim = sims(POINT_MASS, CIRCLE)
    q = circle_q(-math.pi / 2)
    fn, ft = _press(sim, q, CIRCLE, POINT_MASS)
    assert np.mean(fn[-100:]) == pytest.approx(F_D, rel=0.01)
    assert np.mean(ft[-100:]) == pytest.approx(F_D, rel=0.01)
    contacts = pybullet.getContactPoints(sim.body_id, physicsClientId=sim.client_id)
    assert contacts and all(c[2] == sim.surface_id and c[3] == 2 for c in contacts)  # tool only


@pytest.mark.parametrize("k", [3e4, 1e5])
def test_compliant_press_deflects_by_force_over_stiffness(sims, k):
    sim = sims(WALL_POLISH, WALL, contact=ContactModel(stiffness=k))
    q = inverse_kinematics(WALL_POLISH, np.array([X_W + INSIDE, -0.35]))
    sim.reset(q, np.zeros(2))
    for _ in range(600):  # G(q) + J_phi^T f_d at the current pose, tangential PD holds z
        q, dq = sim.q, sim.dq
        p, v = tool_position(WALL_POLISH, q), tool_velocity(WALL_POLISH, q, dq)
        f_t = np.array([0.0, -(2000.0 * (p[1] + 0.35) + 100.0 * v[1])])
        sim.step(gravity_torque(WALL_POLISH, q) + WALL.J_phi(WALL_POLISH, q) * F_D
                 + jacobian(WALL_POLISH, q).T @ f_t)
    assert sim.contact_normal_force() == pytest.approx(F_D, rel=0.01)
    penetration = tool_position(WALL_POLISH, sim.q)[0] - X_W
    assert penetration == pytest.approx(F_D / k, abs=2e-5)  # Bullet adds ~1e-5 m


# ------------------------------------------------------------------ sliding
def _slide_wall(sim, params, steps=800, v=0.25):
    """Feed-forward H ddq_d + C dq_d + G + J_phi^T f_d, plus a tangential PD along the wall."""
    x = X_W + INSIDE

    def ref(t):
        return joint_reference(params, np.array([x, -0.35 + v * t]), np.array([0.0, v]),
                               np.zeros(2))

    q_d, dq_d, _ = ref(0.0)
    sim.reset(q_d, dq_d)
    fn, force = [], []
    for k in range(steps):
        t = k * sim.dt
        q_d, dq_d, ddq_d = ref(t)
        q, dq = sim.q, sim.dq
        p, dp = tool_position(params, q), tool_velocity(params, q, dq)
        f_t = np.array([0.0, -(2000.0 * (p[1] + 0.35 - v * t) + 100.0 * (dp[1] - v))])
        tau = (mass_matrix(params, q) @ ddq_d + coriolis_matrix(params, q, dq) @ dq_d
               + gravity_torque(params, q) + WALL.J_phi(params, q) * F_D
               + jacobian(params, q).T @ f_t)
        sim.step(tau)
        fn.append(sim.contact_normal_force())
        force.append(sim.tool_force())
    return np.array(fn), np.array(force)


SKIP = 5  # first steps of a new sliding contact (no warm start): SPEC §6's start transient


def test_slide_along_wall_keeps_force_smooth(sims):
    sim = sims(WALL_POLISH, WALL)
    fn, force = _slide_wall(sim, WALL_POLISH)
    s = fn[SKIP:]
    assert s.mean() == pytest.approx(F_D, rel=0.01)
    assert np.abs(np.diff(s)).max() < 0.01 * s.mean()
    np.testing.assert_allclose(-force[SKIP:, 0], s, atol=1e-3)  # sensor == contact points
    assert tool_position(WALL_POLISH, sim.q)[1] == pytest.approx(-0.35 + 0.25 * 0.8, abs=2e-3)


def test_slide_on_sphere_keeps_force_smooth(sims):
    sim = sims(POINT_MASS, CIRCLE)
    w = 0.25 / R_CIRCLE
    q0 = circle_q(-math.pi / 2)
    sim.reset(q0, np.array([w, 0.0]))
    fn = []
    for k in range(800):
        t = k * sim.dt
        q, dq = sim.q, sim.dq
        dq_d = np.array([w, 0.0])
        tau = (coriolis_matrix(POINT_MASS, q, dq) @ dq_d + gravity_torque(POINT_MASS, q)
               + CIRCLE.J_phi(POINT_MASS, q) * F_D)
        tau[0] += 200.0 * (q0[0] + w * t - q[0]) + 20.0 * (w - dq[0])
        sim.step(tau)
        fn.append(sim.contact_normal_force())
    s = np.array(fn[SKIP:])
    assert s.mean() == pytest.approx(F_D, rel=0.01)
    assert np.abs(np.diff(s)).max() < 0.01 * s.mean()
    assert sim.q[0] - q0[0] == pytest.approx(w * 0.8, rel=0.02)  # it really slid
    assert sim.q[1] == pytest.approx(q0[1], abs=1e-6)


def test_coulomb_friction_while_sliding(sims):
    mu = 0.3
    sim = sims(WALL_POLISH, WALL, contact=ContactModel(friction=mu))
    fn, force = _slide_wall(sim, WALL_POLISH)
    sliding = slice(100, None)
    tangential = -force[sliding, 1]  # the tool moves up (+z): friction pushes down
    ratio = tangential / fn[sliding]
    assert np.mean(ratio) == pytest.approx(mu, rel=0.05)
    assert np.all(np.abs(ratio - mu) < 0.05 * mu)
