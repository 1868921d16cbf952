"""The physics-step loop of one Panda env step (the n-joint counterpart of :mod:`constrained_envs.physics_loop`).

Each physics step: torque = (the prior's torque, if any) + the scaled action,
clipped at the applied limit → (payload change) → + disturbance → PyBullet
step → one trace row (the true state) → sensor model → measurement for the next
prior call. Per step it sums what the env's reward and terminations need. What
a scenario changes is read from the episode's
:class:`~constrained_envs.panda.scenario.PandaEpisode` given to :meth:`PandaLoop.start`
(the nominal world: none of it, the loop as without scenarios).
Trace columns (one row per physics step, row 0 the reset state): ``t, q (n),
dq (n), force (3), f_n, tau (n), saturated, contact_f_n``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from constrained_envs.interfaces import Controller
from constrained_envs.panda.context import JointMeasurement, JointReference
from constrained_envs.panda.scenario import PandaEpisode
from constrained_envs.robots.constraint import TaskPlane
from constrained_envs.sensing import VectorSensor
from constrained_envs.sim.panda_sim import PandaSimulation
from constrained_envs.tasks.base import ReferenceTable

_isfinite = math.isfinite


class PandaStepStats(NamedTuple):
    """Sums over the physics steps of one env step (``steps`` of them ran; ``finite`` False when a state or a
    prior torque was not finite): the true tool force (N, base frame), its normal component, the
    contact ``normalForce``, Σ(τ/limit)²; the fastest joint speed (rad/s), the collision steps,
    ``joint_limit`` True when a joint left its limits, and the sensed force and normal force (the
    scenario's sensor model; the true ones without it)."""

    steps: int
    finite: bool
    force: tuple[float, float, float]
    normal_force: float
    contact_normal_force: float
    max_joint_speed: float
    collision_steps: int
    effort: float
    joint_limit: bool
    sensed_force: tuple[float, float, float]
    sensed_normal_force: float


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
        self._n = None if normal is None else tuple(float(v) for v in normal)
        # the reference rows as Python lists (row views and floats, made once): reference(k) only indexes them
        self._ref_rows = (table.t.tolist(), list(table.q), list(table.dq), list(table.ddq), list(table.x),
                          list(table.dx), list(table.ddx), table.f_d.tolist())
        self.layout = trace_layout(self.n)
        self.trace = np.zeros((rows, self.layout["contact_f_n"].stop))
        self.k = 0
        #: What the sensors read after the last physics step (what the prior and the observation see).
        self.measurement: JointMeasurement | None = None
        #: The true state after the last physics step (the measurement without a sensor model).
        self.true_measurement: JointMeasurement | None = None
        self.prior_torque = np.zeros(self.n)
        self._prior_k = -1
        self._clip = self.limit.copy()  # the applied torque limit (N m)
        self._disturbance, self._jump, self.sensor = None, (-1, 0.0), None

    def reference(self, k: int) -> JointReference:
        """The reference at physics step ``k`` (the table's last row after its end)."""
        t, q, dq, ddq, x, dx, ddx, f_d = self._ref_rows
        k = min(k, len(t) - 1)
        return JointReference(t[k], q[k], dq[k], ddq[k], x[k], dx[k], ddx[k], f_d[k])

    def _normal_force(self, force) -> float:
        if self.normal is None:
            return 0.0
        n0, n1, n2 = self._n
        return -(n0 * force[0] + n1 * force[1] + n2 * force[2])

    def start(self, episode: PandaEpisode) -> JointMeasurement:
        """Record row 0 after ``sim.reset`` for the ``episode``'s scenario; return the sensed reset measurement."""
        plan = episode.plan if episode.in_loop else None
        self._clip = np.array(episode.torque_limit, dtype=float) if plan is not None else self.limit.copy()
        self._disturbance = None if plan is None else plan.disturbance
        self._jump = (-1, 0.0) if plan is None else (plan.jump_step, plan.jump_mass)
        self.sensor = None if plan is None else VectorSensor(plan, self.normal)
        q, dq, force, cf = self.sim.readings()
        self.k = 0
        fn = self._normal_force(force)
        self.trace[0] = (0.0, *q, *dq, *force, fn, *([0.0] * self.n), 0.0, cf)
        self.measurement = self.true_measurement = JointMeasurement(0.0, np.array(q), np.array(dq), np.array(force),
                                                                    fn)
        if self.sensor is not None:
            self.measurement = JointMeasurement(0.0, *self.sensor.start(q, dq, force))
        self._prior_k = -1
        self.prior_torque = self.torque_of_prior() if self.prior is not None else np.zeros(self.n)
        return self.measurement

    def torque_of_prior(self) -> np.ndarray:
        """The prior's torque (N m) at physics step :attr:`k` for the current measurement."""
        tau = np.asarray(self.prior.torque(self.measurement, self.reference(self.k)), dtype=float)
        if tau.shape != (self.n,):
            raise ValueError(f"the prior's torque must have shape ({self.n},), got {tau.shape}")
        self._prior_k = self.k
        return tau

    def run(self, action: np.ndarray) -> PandaStepStats:
        """Hold ``action`` ∈ [−1, 1]^n for ``substeps`` physics steps (plain floats on the hot path; the
        step's sums, speeds and joint-limit check from its block of trace rows)."""
        u_array = self.scale * self.limit * action
        upper, lower = self._clip, -self._clip
        if self.prior is None:  # the action alone: one torque for the whole env step
            c = u_array.tolist()
            tau = np.minimum(np.maximum(u_array, lower), upper).tolist()
        advance, dt, prior, avoid = self.sim.advance, self.dt, self.prior, self.avoid
        normal_force, sensor, jump = self._normal_force, self.sensor, self._jump[0]
        k0 = k = self.k
        dist = None if self._disturbance is None else self._disturbance[k0:k0 + self.substeps].tolist()
        rows: list[tuple[float, ...]] = []
        sensed_force, sensed_fn = [0.0, 0.0, 0.0], 0.0
        collisions, finite, s = 0, True, None
        for _ in range(self.substeps):
            if prior is not None:
                p = self.prior_torque if k == self._prior_k else self.torque_of_prior()
                c_array = p + u_array
                c = c_array.tolist()
                if not all(map(_isfinite, c)):
                    finite = False
                    break
                tau = np.minimum(np.maximum(c_array, lower), upper).tolist()  # clipped at the applied limit
            if k == jump:
                self.sim.set_payload_mass(self._jump[1])
            # a disturbance torque: added after the clip, not in the trace's tau
            q, dq, force, cf = advance(tau if dist is None else [t + d for t, d in zip(tau, dist[k - k0])])
            if not _isfinite(sum(q) + sum(dq) + force[0] + force[1] + force[2] + cf):
                finite = False
                break
            k += 1
            fn = normal_force(force)
            rows.append((k * dt, *q, *dq, *force, fn, *tau, float(tau != c), cf))
            if sensor is not None:
                s = JointMeasurement(k * dt, *sensor.read(k, q, dq, force))
                sensed_force = [a + b for a, b in zip(sensed_force, s.force.tolist())]
                sensed_fn += s.normal_force
            if avoid is not None or prior is not None:
                qa = np.array(q)
                if avoid is not None:
                    collisions += cf > 0.0 or avoid.value_at(self.fk(qa)) >= 0.0
                if prior is not None:  # the next physics step's prior sees this reading
                    self.k = k
                    self.measurement = JointMeasurement(k * dt, qa, np.array(dq), np.array(force), fn) \
                        if s is None else s
        self.k = k
        if not rows:
            return PandaStepStats(0, finite, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, collisions, 0.0, False,
                                  (0.0, 0.0, 0.0), 0.0)
        return self._stats(np.array(rows), k0, finite, collisions, s, sensed_force, sensed_fn)

    def _stats(self, block: np.ndarray, k0: int, finite: bool, collisions: int, s: JointMeasurement | None,
               sensed_force: list[float], sensed_fn: float) -> PandaStepStats:
        """Store the env step's trace ``block`` after row ``k0``, set the measurements, sum the step."""
        self.trace[k0 + 1:k0 + 1 + len(block)] = block
        L = self.layout
        if self.prior is None or s is not None:
            last = block[-1]
            self.true_measurement = JointMeasurement(float(last[0]), last[L["q"]].copy(), last[L["dq"]].copy(),
                                                     last[L["force"]].copy(), float(last[L["f_n"].start]))
            self.measurement = self.true_measurement if s is None else s
        else:
            self.true_measurement = self.measurement
        q_rows = block[:, L["q"]]
        force_sum = block[:, L["force"]].sum(axis=0)
        force = (float(force_sum[0]), float(force_sum[1]), float(force_sum[2]))
        f_n = float(block[:, L["f_n"].start].sum())
        return PandaStepStats(
            len(block), finite, force, f_n, float(block[:, L["contact_f_n"].start].sum()),
            float(np.abs(block[:, L["dq"]]).max()), collisions,
            float(np.square(block[:, L["tau"]] / self.limit).sum()),
            bool(np.any(q_rows < self.lower) or np.any(q_rows > self.upper)),
            force if s is None else tuple(sensed_force), f_n if s is None else sensed_fn)

    def arrays(self) -> dict[str, np.ndarray]:
        """The trace so far as named arrays (views)."""
        rows = self.trace[: self.k + 1]
        return {key: (rows[:, s] if s.stop - s.start > 1 or key in ("q", "dq", "tau", "force") else rows[:, s.start])
                for key, s in self.layout.items()}


__all__ = ["PandaLoop", "PandaStepStats", "trace_layout"]
