"""Closed-loop harness for the free-motion baseline tests (SPEC §1, §3.1–§3.3, §4.4).

Shared by ``test_baselines_free_tracking.py`` and ``test_baselines_free_interface.py``:
the task arms, a plain-float RK4 plant of the numpy model of SPEC §1 at dt = 1 ms (a copy
of ``constrained_envs.model.dynamics.rk4_step``, checked against it in
``test_baselines_free_tracking.py::test_float_helpers_match_model``), joint references and
``simulate``, which calls the controller once per step with zero-order hold.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from spec_arm import spec_arm

# Importing these modules registers their controllers (the package __init__ also
# imports the constrained-motion controllers written in parallel).
import baselines.classic  # noqa: F401
import baselines.slotine_li  # noqa: F401
from baselines.base import BaseController, make_controller
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model import ArmParams, jacobian, jacobian_dot, tool_position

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
        ddx=J @ ddq + jacobian_dot(model, q, dq) @ dq, f_d=0.0,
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
