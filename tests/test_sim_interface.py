"""PyBullet simulation of the arm (SPEC §1, §2, §6): state read-back and rest, instances and their lifetime
(close, no leak), rendering and bad input (contact model, surface, geometry). The physics against the numpy
model is in test_sim_physics.py."""

from __future__ import annotations

import gc
import math

import numpy as np
import pybullet
import pytest
from sim_helpers import CIRCLE, PAYLOAD, POINT_MASS, WALL, WALL_POLISH, X_W

from constrained_envs.model import CircleConstraint, gravity_torque, inverse_kinematics
from constrained_envs.sim import ArmSimulation, ContactModel


# ------------------------------------------------------------------ state, lifetime
def test_reset_reads_back_and_rest_stays_at_rest(sims):
    sim = sims(PAYLOAD, None)  # g = 0
    sim.reset([0.3, -1.1], [0.5, -0.25])
    np.testing.assert_array_equal(sim.q, [0.3, -1.1])
    np.testing.assert_array_equal(sim.dq, [0.5, -0.25])
    with pytest.raises(ValueError):
        sim.q[0] = 1.0  # the cached state is read-only
    assert sim.contact_normal_force() == 0.0 and np.all(sim.tool_force() == 0.0)
    sim.reset([0.7, 0.2], [0.0, 0.0])
    for _ in range(200):
        sim.step(np.zeros(2))
    np.testing.assert_allclose(sim.q, [0.7, 0.2], atol=1e-12)
    np.testing.assert_allclose(sim.dq, 0.0, atol=1e-12)
    np.testing.assert_allclose(sim.tool_force(), 0.0, atol=1e-9)


def test_gravity_compensation_holds_the_arm(sims):
    sim = sims(WALL_POLISH, None)
    q = np.array([0.4, 0.9])
    sim.reset(q, np.zeros(2))
    for _ in range(200):
        sim.step(gravity_torque(WALL_POLISH, q))
    np.testing.assert_allclose(sim.q, q, atol=1e-9)


def test_instances_are_independent(sims):
    a, b = sims(WALL_POLISH, None), sims(WALL_POLISH, WALL)
    assert a.client_id != b.client_id
    a.reset([0.5, 0.5], [0.0, 0.0])
    b.reset([0.1, 0.2], [0.0, 0.0])
    for _ in range(100):
        b.step([0.0, 0.0])
    np.testing.assert_array_equal(a.q, [0.5, 0.5])  # a was not stepped
    a.reset([0.1, 0.2], [0.0, 0.0])
    for _ in range(100):
        a.step([0.0, 0.0])
    np.testing.assert_array_equal(a.q, b.q)  # the wall is out of reach: same free fall


def test_close_is_idempotent_and_frees_the_client():
    sim = ArmSimulation(WALL_POLISH, WALL)
    cid = sim.client_id
    assert pybullet.isConnected(physicsClientId=cid)
    sim.close()
    sim.close()
    assert sim.closed and not pybullet.isConnected(physicsClientId=cid)


def _rss_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS")


def test_many_instances_leak_nothing():
    """200 create/step/close cycles: measured RSS growth ~0 MB (one live client ~28 MB)."""
    ArmSimulation(POINT_MASS, CIRCLE).close()  # warm-up: first-time allocations
    gc.collect()
    rss0 = _rss_mb()
    ids = set()
    for _ in range(200):
        sim = ArmSimulation(POINT_MASS, CIRCLE)
        sim.step(np.zeros(2))
        ids.add(sim.client_id)
        sim.close()
        assert not pybullet.isConnected(physicsClientId=sim.client_id)
    gc.collect()
    assert _rss_mb() - rss0 < 50.0
    assert len(ids) <= 2  # ids are reused: no client stays allocated
    for cid in ids:
        assert not pybullet.isConnected(physicsClientId=cid)
    # an instance that is never closed is disconnected when collected
    sim = ArmSimulation(POINT_MASS, None)
    cid = sim.client_id
    del sim
    gc.collect()
    assert not pybullet.isConnected(physicsClientId=cid)


# ------------------------------------------------------------------ rendering, input
def test_render_returns_an_rgb_image(sims):
    sim = sims(WALL_POLISH, WALL)
    sim.reset(inverse_kinematics(WALL_POLISH, np.array([X_W, -0.35])), np.zeros(2))
    img = sim.render(160, 120, markers={"target": np.array([X_W, 0.0])})
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 2
    moved = sim.render(160, 120, markers={"target": np.array([0.5, 0.5])})
    assert not np.array_equal(img, moved)
    sphere = sims(POINT_MASS, CIRCLE).render(64, 48)
    assert sphere.shape == (48, 64, 3) and sphere.std() > 0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"stiffness": -1.0}, "stiffness"), ({"stiffness": 0.0}, "stiffness"),
     ({"friction": -0.1}, "friction"), ({"friction": 11.0}, "friction"),
     ({"stiffness": 1e4, "damping": -1.0}, "damping"), ({"damping": 10.0}, "damping"),
     ({"friction": float("nan")}, "friction")],
)
def test_contact_model_rejects_bad_input(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ContactModel(**kwargs)


def test_critical_damping_default():
    c = ContactModel(stiffness=3e4)
    assert c.resolved_damping(6.0) == pytest.approx(2 * math.sqrt(3e4 * 6.0))
    assert ContactModel(stiffness=3e4, effective_mass=2.0).resolved_damping(6.0) == pytest.approx(
        2 * math.sqrt(3e4 * 2.0))
    assert ContactModel(stiffness=3e4, damping=5.0).resolved_damping(6.0) == 5.0


def test_bad_surface_and_geometry():
    with pytest.raises(TypeError, match="surface"):
        ArmSimulation(WALL_POLISH, "wall")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tool_radius"):
        ArmSimulation(POINT_MASS, CircleConstraint(dependent_joint=1, offset=0.0, radius=0.005))
    with pytest.raises(ValueError, match="dt"):
        ArmSimulation(WALL_POLISH, None, dt=0.0)
