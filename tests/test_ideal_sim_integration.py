"""Integration of the ideal-constraint simulation (constrained_envs/ideal_plant.py): RK4 and Euler.

The controller is sampled once per period ``dt`` and its torque held (ZOH), so
against the continuous closed loop any integrator is first order in ``dt``
(the sampling itself is). The integrator's own order is seen where the held
torque is exact: an open-loop torque that is piecewise constant on intervals
of ``HOLD`` = 16 ms, a multiple of every ``dt`` used, is held exactly by the
ZOH, so the sampled system *is* the continuous one and RK4 must converge at
fourth order (error ÷ 16 per halving of ``dt``), Euler at first. With a
feedback controller the period is fixed and the RK4 ``substeps`` are refined.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from baselines import make_controller
from constrained_envs.ideal_plant import simulate_ideal
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.dynamics import forward_dynamics, gravity_torque, inverse_dynamics, mass_matrix
from constrained_envs.model.kinematics import inverse_kinematics
from constrained_envs.tasks import make_task

HOLD = 0.016  # s, the open-loop torque's hold interval
T_END = 0.96  # s, 60 hold intervals
DTS = (0.016, 0.008, 0.004, 0.002, 0.001)
LIMITS = np.array([1e6, 1e6])


class HeldTorque:
    """Open-loop controller: ``u = u0 + a ∘ (sin 6 t_h, cos 9 t_h)``, ``t_h`` = t rounded down to HOLD."""

    def __init__(self, u0: np.ndarray, amplitude: np.ndarray) -> None:
        self.u0, self.amplitude = u0, amplitude

    def at(self, t: float) -> np.ndarray:
        th = HOLD * math.floor(t / HOLD + 1e-9)
        return self.u0 + self.amplitude * np.array([math.sin(6.0 * th), math.cos(9.0 * th)])

    def reset(self, context: ControllerContext) -> None:
        pass

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        return self.at(measurement.t)

    def signals(self) -> dict[str, float]:
        return {}


def _no_reference(t: float) -> Reference:
    z = np.zeros(2)
    return Reference.from_arrays(t, z, z, z, z, z, z, 0.0)


def _state_at_end(arm, surface, ctrl, q0, dt, integrator, bilateral) -> np.ndarray:
    """(q, dq) at T_END of an open-loop rollout at period ``dt``."""
    ctx = ControllerContext("test", arm, surface, dt, LIMITS)
    tr = simulate_ideal(arm, surface, ctrl, ctx, _no_reference, q0, np.zeros(2), T_END + dt, dt=dt,
                        bilateral=bilateral, integrator=integrator)
    k = int(round(T_END / dt))
    assert abs(tr["t"][k] - T_END) < 1e-12
    return np.concatenate([tr["q"][k], tr["dq"][k]])


def _piecewise_solve(rhs, y0: np.ndarray, ctrl: HeldTorque) -> np.ndarray:
    """Reference solution: ``solve_ivp`` (DOP853, rtol = atol = 1e-12) over each hold interval."""
    y = np.asarray(y0, dtype=float)
    for i in range(int(round(T_END / HOLD))):
        u = ctrl.at(i * HOLD)
        y = solve_ivp(rhs, (i * HOLD, (i + 1) * HOLD), y, method="DOP853", rtol=1e-12, atol=1e-12,
                      args=(u,)).y[:, -1]
    return y


def _ratios(errors: list[float]) -> np.ndarray:
    return np.array(errors[:-1]) / np.array(errors[1:])


def test_rk4_free_motion_matches_solve_ivp_at_fourth_order() -> None:
    arm = make_task("WallPolish").arm  # vertical plane: gravity, Coriolis
    q0 = np.array([0.3, 1.2])
    ctrl = HeldTorque(gravity_torque(arm, q0), np.array([20.0, 10.0]))

    def rhs(t, y, u):
        return np.concatenate([y[2:], forward_dynamics(arm, y[:2], y[2:], u)])

    exact = _piecewise_solve(rhs, np.concatenate([q0, np.zeros(2)]), ctrl)
    assert np.max(np.abs(exact[:2] - q0)) > 0.3  # the arm moves
    err = {integ: [np.max(np.abs(_state_at_end(arm, None, ctrl, q0, dt, integ, False) - exact)) for dt in DTS]
           for integ in ("rk4", "euler")}
    print({k: [f"{e:.2e}" for e in v] for k, v in err.items()})
    assert np.all((_ratios(err["rk4"]) > 15.0) & (_ratios(err["rk4"]) < 17.0))  # 15.9–16.0 measured
    assert err["rk4"][-1] < 1e-10  # 4.3e-11 at 1 ms
    assert np.all((_ratios(err["euler"][1:]) > 1.9) & (_ratios(err["euler"][1:]) < 2.1))  # first order
    assert err["euler"][-1] > 1e-3  # 5.5e-3 rad(/s) at 1 ms: PyBullet's bias


def test_rk4_on_the_circle_matches_the_reduced_ode_and_its_force() -> None:
    """On the circle centred on joint 1, q2 is constant and q1 obeys a 1-DOF ODE (SPEC §4.2).

    Independent reference: ``H11(q2) ddq1 + b1(q, dq) = u1`` with ``dq2 = 0``, and the normal force
    from joint 2's row, ``f = (u2 − H21 ddq1 − b2) / J_φ,2`` (``J_φ,1 = 0``).
    """
    task = make_task("CircleConstraint")
    arm, circle = task.arm, task.surface
    q0 = np.array([-math.pi / 2, math.radians(task.config.q2_deg)])  # exactly on the circle
    J0 = circle.J_phi(arm, q0)
    assert abs(circle.phi(arm, q0)) < 1e-15 and abs(J0[0]) < 1e-12
    ctrl = HeldTorque(gravity_torque(arm, q0) + J0 * 20.0, np.array([3.0, 5.0 * J0[1]]))

    def reduced(t, y, u):
        q, dq = np.array([y[0], q0[1]]), np.array([y[1], 0.0])
        return [y[1], (u[0] - inverse_dynamics(arm, q, dq, np.zeros(2))[0]) / mass_matrix(arm, q)[0, 0]]

    exact = _piecewise_solve(reduced, np.array([q0[0], 0.0]), ctrl)
    assert abs(exact[0] - q0[0]) > 0.1
    err = []
    for dt in DTS:
        x = _state_at_end(arm, circle, ctrl, q0, dt, "rk4", True)
        err.append(max(abs(x[0] - exact[0]), abs(x[2] - exact[1])))
    assert np.all((_ratios(err) > 15.0) & (_ratios(err) < 17.0))  # 16.0 measured
    assert err[-1] < 1e-11  # 6.7e-13 at 1 ms
    ctx = ControllerContext("test", arm, circle, 1e-3, LIMITS)
    tr = simulate_ideal(arm, circle, ctrl, ctx, _no_reference, q0, np.zeros(2), T_END)
    np.testing.assert_allclose(tr["q"][:, 1], q0[1], atol=1e-12)
    for q, dq, u, f in zip(tr["q"][::50], tr["dq"][::50], tr["tau"][::50], tr["f_n"][::50]):
        H, b = mass_matrix(arm, q), inverse_dynamics(arm, q, dq, np.zeros(2))
        ddq1 = (u[0] - b[0]) / H[0, 0]
        assert f == pytest.approx((u[1] - H[1, 0] * ddq1 - b[1]) / circle.J_phi(arm, q)[1], abs=1e-9)
    assert 10.0 < np.min(tr["f_n"]) < np.max(tr["f_n"]) < 30.0  # pressing: 13.9–27.2 N


def _wall_press():
    task = make_task("WallPolish")
    arm, wall = task.arm, task.surface
    q0 = inverse_kinematics(arm, np.array([task.config.wall_x, -0.55]), elbow=1)
    J0 = wall.J_phi(arm, q0)
    return arm, wall, q0, HeldTorque(gravity_torque(arm, q0) + J0 * 20.0, np.array([8.0, 3.0]))


def test_rk4_keeps_the_wall_constraint_and_converges_at_fourth_order() -> None:
    arm, wall, q0, ctrl = _wall_press()
    traces = {}
    for integ in ("rk4", "euler"):
        ctx = ControllerContext("test", arm, wall, 1e-3, LIMITS)
        traces[integ] = simulate_ideal(arm, wall, ctrl, ctx, _no_reference, q0, np.zeros(2), T_END,
                                       integrator=integ)
    drift = {}
    for integ, tr in traces.items():
        jdq = np.array([wall.J_phi(arm, q) @ dq for q, dq in zip(tr["q"], tr["dq"])])
        drift[integ] = (np.max(np.abs(tr["phi"])), np.max(np.abs(jdq)))
        assert not tr["diverged"] and np.min(tr["f_n"]) > 0.5  # stays pressed: 1.2–28.5 N
    z = traces["rk4"]["x"][:, 1]
    assert np.ptp(z) > 0.15  # it slides along the wall
    assert drift["rk4"][0] < 1e-10 and drift["rk4"][1] < 1e-8  # φ 8.8e-12 m, J_φ dq 1.7e-9 m/s
    assert drift["euler"][0] > 50 * drift["rk4"][0] and drift["euler"][1] > 50 * drift["rk4"][1]
    # self-convergence (no closed form on the wall): differences of successive halvings
    states = [_state_at_end(arm, wall, ctrl, q0, dt, "rk4", True) for dt in DTS[1:] + (5e-4,)]
    diffs = [np.max(np.abs(a - b)) for a, b in zip(states, states[1:])]
    assert np.all((_ratios(diffs)[1:] > 14.0) & (_ratios(diffs)[1:] < 20.0))  # 20.6, 18.2, 17.1 measured


def test_closed_loop_rk4_at_the_control_period_is_converged() -> None:
    """Feedback controller at 1 kHz: RK4 substeps converge at fourth order; one RK4 step per period suffices."""
    task = make_task("PayloadTracking")
    q0, dq0 = task.initial_state()
    calls = []

    def run(integrator: str, substeps: int) -> dict:
        ctrl = make_controller("slotine_li", task="PayloadTracking")
        inner = ctrl.torque

        def counted(measurement, reference):
            calls.append(measurement.t)
            return inner(measurement, reference)

        ctrl.torque = counted
        return simulate_ideal(task.arm, None, ctrl, task.context(1e-3), task.reference, q0, dq0, 1.0,
                              bilateral=False, integrator=integrator, substeps=substeps)

    fine = run("rk4", 16)
    assert len(calls) == len(fine["t"]) == 1000  # one controller call per period, whatever the substeps
    dev = {(integ, sub): np.max(np.abs(run(integ, sub)["q"] - fine["q"]))
           for integ, sub in (("rk4", 1), ("rk4", 2), ("rk4", 4), ("euler", 1))}
    print({k: f"{v:.2e}" for k, v in dev.items()})
    assert dev[("rk4", 1)] < 1e-9  # 1.7e-11 rad on 1 s measured
    assert 12.0 < dev[("rk4", 1)] / dev[("rk4", 2)] < 20.0
    assert dev[("euler", 1)] > 1e-5  # 1.9e-4 rad on 1 s: the first-order bias RK4 removes


#: Today's (semi-implicit Euler) numbers, recorded before RK4 was added: (task, controller, controller
#: overrides, task overrides, bilateral) → (q(0.299 s), dq(0.299 s), f_n(0.299 s), Σ tau, Σ f_n).
EULER_BEFORE = {
    ("CircleConstraint", "su_stepanenko", (), (), True): (
        [-1.5300132530449388, 1.3962634015954685], [0.3815249213950124, -3.951970513291708e-13],
        23.236355191342554, 7058.446262968045, 7026.299196517407),
    ("FineMotion", "parra_vega_fine", (("stabilizer", "sliding"),), (("terminate_on_collision", False),), False): (
        [-0.6862525844605294, 1.6970753939472618], [0.46952307237062446, -0.03132329460850123],
        0.0, 43608.68101080037, 0.0),
    ("PayloadTracking", "slotine_li", (), (), False): (
        [0.16991784015838662, 0.25436179667087927], [1.3761559984539082, 2.05900811091769],
        0.0, 46200.069474613556, 0.0),
    ("FreeMotion", "parra_vega_free", (), (), False): (
        [0.5556354475153765, 0.5693207501259823], [0.21468515174289626, 0.408406390349053],
        0.0, 14795.779760795614, 0.0),
}


@pytest.mark.parametrize("case", list(EULER_BEFORE), ids=[c[0] for c in EULER_BEFORE])
def test_euler_option_reproduces_the_previous_numbers(case) -> None:
    task_name, ctrl_name, ov, tov, bilateral = case
    task = make_task(task_name, **dict(tov))
    ctrl = make_controller(ctrl_name, task=task_name, **dict(ov))
    q0, dq0 = task.initial_state()
    tr = simulate_ideal(task.arm, task.surface, ctrl, task.context(1e-3), task.reference, q0, dq0, 0.3,
                        bilateral=bilateral, integrator="euler")
    q, dq, f, tau_sum, f_sum = EULER_BEFORE[case]
    got = [*tr["q"][-1], *tr["dq"][-1], tr["f_n"][-1], np.sum(tr["tau"]), np.sum(tr["f_n"])]
    np.testing.assert_allclose(got, [*q, *dq, f, tau_sum, f_sum], rtol=1e-12, atol=1e-14)
    rk4 = simulate_ideal(task.arm, task.surface, make_controller(ctrl_name, task=task_name, **dict(ov)),
                         task.context(1e-3), task.reference, q0, dq0, 0.3, bilateral=bilateral)
    assert np.max(np.abs(rk4["q"][-1] - tr["q"][-1])) > 1e-6  # the default is not Euler


@pytest.mark.parametrize("kwargs, match", [({"integrator": "rk2"}, "integrator must be one of"),
                                           ({"substeps": 0}, "substeps"), ({"substeps": 1.5}, "substeps"),
                                           ({"substeps": True}, "substeps")])
def test_bad_integrator_or_substeps_is_rejected(kwargs, match) -> None:
    arm, wall, q0, ctrl = _wall_press()
    ctx = ControllerContext("test", arm, wall, 1e-3, LIMITS)
    with pytest.raises(ValueError, match=match):
        simulate_ideal(arm, wall, ctrl, ctx, _no_reference, q0, np.zeros(2), 0.01, **kwargs)
