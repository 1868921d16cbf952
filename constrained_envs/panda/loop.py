"""The physics-step loop of one Panda env step (the n-joint counterpart of :mod:`constrained_envs.physics_loop`).

Each physics step: torque = (the prior's torque, if any) + the scaled action,
clipped at the limit → PyBullet step → one trace row → measurement for the
next prior call. Per step it sums what the env's reward and terminations need.
Trace columns (one row per physics step, row 0 the reset state): ``t, q (n),
dq (n), force (3), f_n, tau (n), saturated, contact_f_n``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from constrained_envs.interfaces import Controller
from constrained_envs.panda.context import JointMeasurement, JointReference
from constrained_envs.robots.constraint import TaskPlane
from constrained_envs.sim.panda_sim import PandaSimulation
from constrained_envs.tasks.base import ReferenceTable


class PandaStepStats(NamedTuple):
    """Sums over the physics steps of one env step (``steps`` of them ran; ``finite`` False when a state or a
    prior torque was not finite); ``joint_limit`` True when a joint left its limits."""

    steps: int
    finite: bool
    normal_force: float
    contact_normal_force: float
    max_joint_speed: float
    collision_steps: int
    effort: float
    joint_limit: bool


def trace_layout(n: int) -> dict[str, slice]:
    """Column slices of the trace of an n-joint arm."""
    spans = (("t", 1), ("q", n), ("dq", n), ("force", 3), ("f_n", 1), ("tau", n), ("saturated", 1),
             ("contact_f_n", 1))
    out, start = {}, 0
    for key, width in spans:
        out[key] = slice(start, start + width)
        start += width
    return out


class PandaLoop:
    """The loop of an env (module docstring): ``sim``, the reference ``table`` (its rows at the physics
    step), ``limit`` (n,, N m), ``action_scale``, ``prior``, the ``normal`` of the task's plane (or
    ``None``), ``avoid`` a plane the tool must not touch (or ``None``), ``robot_fk`` the tool position
    of q (for the clearance), joint limits ``lower, upper`` (rad), ``rows`` the trace's capacity."""

    def __init__(self, sim: PandaSimulation, table: ReferenceTable, *, dt: float, substeps: int, limit: np.ndarray,
                 action_scale: float, prior: Controller | None, normal: np.ndarray | None, avoid: TaskPlane | None,
                 robot_fk, lower: np.ndarray, upper: np.ndarray, rows: int) -> None:
        self.sim, self.table, self.prior = sim, table, prior
        self.dt, self.substeps, self.scale = dt, substeps, action_scale
        self.n = len(limit)
        self.limit = np.asarray(limit, dtype=float)
        self.normal = None if normal is None else np.asarray(normal, dtype=float)
        self.avoid, self.fk = avoid, robot_fk
        self.lower, self.upper = lower, upper
        self.layout = trace_layout(self.n)
        self.trace = np.zeros((rows, self.layout["contact_f_n"].stop))
        self.k = 0
        self.measurement: JointMeasurement | None = None
        self.prior_torque = np.zeros(self.n)
        self._prior_k = -1

    def reference(self, k: int) -> JointReference:
        """The reference at physics step ``k`` (the table's last row after its end)."""
        tb, k = self.table, min(k, len(self.table.t) - 1)
        return JointReference(float(tb.t[k]), tb.q[k], tb.dq[k], tb.ddq[k], tb.x[k], tb.dx[k], tb.ddx[k],
                              float(tb.f_d[k]), float(tb.f_d_integral[k]))

    def _normal_force(self, force: tuple[float, float, float]) -> float:
        return 0.0 if self.normal is None else -float(self.normal @ force)

    def start(self) -> JointMeasurement:
        """Record row 0 after ``sim.reset`` and return the reset measurement."""
        q, dq, force, cf = self.sim.readings()
        self.k = 0
        self._write(0, 0.0, q, dq, force, np.zeros(self.n), 0.0, cf)
        self.measurement = JointMeasurement(0.0, np.array(q), np.array(dq), np.array(force), self._normal_force(force))
        self._prior_k = -1
        self.prior_torque = self.torque_of_prior() if self.prior is not None else np.zeros(self.n)
        return self.measurement

    def _write(self, k: int, t: float, q, dq, force, tau, saturated: float, cf: float) -> None:
        L, row = self.layout, self.trace[k]
        row[0] = t
        row[L["q"]] = q
        row[L["dq"]] = dq
        row[L["force"]] = force
        row[L["f_n"]] = self._normal_force(force)
        row[L["tau"]] = tau
        row[L["saturated"]] = saturated
        row[L["contact_f_n"]] = cf

    def torque_of_prior(self) -> np.ndarray:
        """The prior's torque (N m) at physics step :attr:`k` for the current measurement."""
        tau = np.asarray(self.prior.torque(self.measurement, self.reference(self.k)), dtype=float)
        if tau.shape != (self.n,):
            raise ValueError(f"the prior's torque must have shape ({self.n},), got {tau.shape}")
        self._prior_k = self.k
        return tau

    def run(self, action: np.ndarray) -> PandaStepStats:
        """Hold ``action`` ∈ [−1, 1]^n for ``substeps`` physics steps."""
        u = self.scale * self.limit * action
        lim = self.limit
        fn_sum = cf_sum = effort = w_max = 0.0
        collisions, finite, beyond = 0, True, False
        k0 = self.k
        for _ in range(self.substeps):
            c = u
            if self.prior is not None:
                p = self.prior_torque if self.k == self._prior_k else self.torque_of_prior()
                c = p + u
                if not np.all(np.isfinite(c)):
                    finite = False
                    break
            tau = np.minimum(np.maximum(c, -lim), lim)
            saturated = float(not np.array_equal(tau, c))
            q, dq, force, cf = self.sim.advance(tau.tolist())
            if not math.isfinite(sum(q) + sum(dq) + sum(force) + cf):
                finite = False
                break
            self.k += 1
            t = self.k * self.dt
            self._write(self.k, t, q, dq, force, tau, saturated, cf)
            qa, dqa = np.array(q), np.array(dq)
            fn = self._normal_force(force)
            fn_sum += fn
            cf_sum += cf
            effort += float(np.sum((tau / lim) ** 2))
            w_max = max(w_max, float(np.max(np.abs(dqa))))
            beyond = beyond or bool(np.any(qa < self.lower) or np.any(qa > self.upper))
            if self.avoid is not None:
                collisions += cf > 0.0 or self.avoid.value_at(self.fk(qa)) >= 0.0
            self.measurement = JointMeasurement(t, qa, dqa, np.array(force), fn)
        return PandaStepStats(self.k - k0, finite, fn_sum, cf_sum, w_max, collisions, effort, beyond)

    def arrays(self) -> dict[str, np.ndarray]:
        """The trace so far as named arrays (views)."""
        rows = self.trace[: self.k + 1]
        return {key: (rows[:, s] if s.stop - s.start > 1 or key in ("q", "dq", "tau", "force") else rows[:, s.start])
                for key, s in self.layout.items()}


__all__ = ["PandaLoop", "PandaStepStats", "trace_layout"]
