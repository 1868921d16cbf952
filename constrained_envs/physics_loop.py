"""The physics-step loop of one env step: the one place where torques meet the simulation.

:class:`PhysicsLoop` runs ``substeps`` physics steps per env step. Each one:
torque = (the prior's torque at this step, if any) + the scaled action,
clipped at the applied limit → (payload change) → + disturbance → PyBullet
step → true readings → one trace row → sensor model → measurement. Baselines
in the prior hook, residual RL and pure RL all pass through it, so they are
compared on identical terms. It returns the step's sums as a :class:`StepStats`.

The nominal world and every scenario run the same code: what a scenario
changes is read from the episode's
:class:`~constrained_envs.scenarios.session.EpisodeScenario` (applied torque
limit, true surface, disturbance table, payload change) and its
:class:`~constrained_envs.sensing.Sensor`, which is absent (the identity)
when the scenario does not act inside the loop. Plain floats throughout: this
is the hot path.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from constrained_envs.interfaces import Controller, Measurement
from constrained_envs.model.constraints import Constraint, PlaneConstraint
from constrained_envs.model.planar import tool_point
from constrained_envs.reference_window import ReferenceWindow
from constrained_envs.scenarios.session import EpisodeScenario
from constrained_envs.sensing import Sensor, normal_force_of
from constrained_envs.trace import SENSED_VIEWS, Trace

if TYPE_CHECKING:  # the loop is handed a simulation; importing this module loads no simulator
    from constrained_envs.sim.arm_sim import ArmSimulation

_isfinite = math.isfinite
_measurement = Measurement._make  # a Measurement from the first eight columns of a trace row


class StepStats(NamedTuple):
    """Sums over the physics steps of one env step (N, N m, rad/s; ``steps`` of them were run).

    ``force_*`` and ``normal_force`` are the true readings, ``sensed_*`` the
    sensor model's (equal to the true ones without a sensor model);
    ``contact_normal_force`` sums the simulation's contact ``normalForce``;
    ``effort`` sums ``Σ (τ/limit)²``; ``finite`` is False when a physics step
    left a non-finite state or the prior's torque was not finite (that step
    is not recorded and the episode ends ``unstable``).
    """

    steps: int
    finite: bool
    contact_normal_force: float
    force_x: float
    force_z: float
    normal_force: float
    sensed_force_x: float
    sensed_force_z: float
    sensed_normal_force: float
    max_joint_speed: float
    collision_steps: int
    effort: float


class PhysicsLoop:
    """The physics-step loop of an env (see the module docstring).

    ``sim`` the simulation, ``trace`` the episode's trace (one row per physics
    step), ``reference`` the task's reference rows, ``dt`` the physics step
    (s), ``substeps`` physics steps per env step, ``torque_limit`` the task's
    limit (N m; scales the action and the effort), ``l1, l2`` the link lengths
    (m), ``prior`` a controller called at every physics step (or ``None``),
    ``action_scale`` the action's share of the limit (the residual scale with a
    prior, else 1), ``collision_surface`` True when the task's surface must
    not be touched (each such step is counted), ``nominal_surface`` the
    controllers' surface (a sensor model reads the normal force with it),
    ``sensed`` a trace for the sensed readings (or ``None``). A prior's
    torque must be two numbers (``ValueError`` otherwise).
    """

    def __init__(self, sim: ArmSimulation, trace: Trace, reference: ReferenceWindow, *, dt: float, substeps: int,
                 torque_limit: np.ndarray, l1: float, l2: float, prior: Controller | None, action_scale: float,
                 collision_surface: bool, nominal_surface: Constraint | None, sensed: Trace | None) -> None:
        self.sim, self.trace, self.reference, self.prior = sim, trace, reference, prior
        self.dt, self.substeps, self.scale = dt, substeps, action_scale
        self.limit = (float(torque_limit[0]), float(torque_limit[1]))
        self.l1, self.l2 = l1, l2
        self._collision_surface = collision_surface
        self._nominal_normal_force = normal_force_of(nominal_surface, l1, l2)
        self._sensed = sensed
        #: The episode's scenario and sensor model (``None``: the identity), set by :meth:`start`.
        self.episode: EpisodeScenario | None = None
        self.sensor: Sensor | None = None
        #: Physics steps since reset: the trace row of :attr:`true_measurement`.
        self.k = 0
        #: What the sensors read after the last physics step (what the prior and the observation see).
        self.measurement: Measurement | None = None
        #: The true state after the last physics step (the measurement without the sensor model).
        self.true_measurement: Measurement | None = None
        #: The prior's torque (N m) for physics step :attr:`k` (0 without a prior).
        self.prior_torque = (0.0, 0.0)
        self._prior_k = -1

    def start(self, episode: EpisodeScenario) -> Measurement:
        """Start an episode after ``sim.reset``: record row 0 and return the sensed reset measurement."""
        self.episode = episode
        surface = episode.surface
        self._normal_force = normal_force_of(surface, self.l1, self.l2)
        # φ(x, z) of a surface the tool must not touch (a plane: the env checks it), else None
        if self._collision_surface and not isinstance(surface, PlaneConstraint):
            raise ValueError(f"a surface the tool must not touch must be a plane, got {type(surface).__name__}")
        self._avoid = surface.value_at if self._collision_surface else None
        plan = episode.plan
        self._disturbance = plan.disturbance if episode.in_loop else None
        self._jump = (plan.jump_step, plan.jump_mass) if episode.in_loop else (-1, 0.0)
        self.sensor = Sensor(plan, self._nominal_normal_force, self.dt, self._sensed) if episode.in_loop else None
        q1, q2, w1, w2, fx, fz = self.sim.readings()
        m = self.true_measurement = Measurement(0.0, q1, q2, w1, w2, fx, fz, self._normal_force(q1, q2, fx, fz))
        self.trace.length = 0
        self.trace.append((*m, 0.0, 0.0, 0.0, self.sim.contact_normal_force()))
        self.k = 0
        self._prior_k = -1
        self.measurement = self.sensor.start(q1, q2, w1, w2, fx, fz) if self.sensor is not None else m
        self.prior_torque = self.torque_of_prior() if self.prior is not None else (0.0, 0.0)
        return self.measurement

    def torque_of_prior(self) -> tuple[float, float]:
        """The prior's torque (N m) at physics step :attr:`k` for the current measurement (called once per step)."""
        tau = np.asarray(self.prior.torque(self.measurement, self.reference.at(self.k)), dtype=float)
        if tau.shape != (2,):
            raise ValueError(f"the prior's torque must have shape (2,), got shape {tau.shape}")
        self._prior_k = self.k
        t1, t2 = tau.tolist()
        return t1, t2

    def run(self, a0: float, a1: float) -> StepStats:
        """Hold the action ``(a0, a1)`` ∈ [-1, 1]² for ``substeps`` physics steps (see the module docstring).

        The prior is called once per physics step, with the measurement after the
        previous step and the reference at this time; a non-finite prior torque is
        never applied and a physics step that leaves a non-finite state (q, dq,
        force) is not recorded: the loop stops there, so the trace, measurement and
        sums hold finite values only. A collision step is one where PyBullet reports
        contact with a surface not to touch (summed ``normalForce`` > 0) or the
        tool's clearance is ≤ 0.
        """
        lim0, lim1 = self.limit
        L0, L1 = self.episode.torque_limit
        u0, u1 = self.scale * lim0 * a0, self.scale * lim1 * a1  # the action's torque (N m)
        t0, t1 = min(max(u0, -L0), L0), min(max(u1, -L1), L1)  # the action alone, clipped to the limit
        # (τ, saturated, Σ (τ/limit)²) of the action alone
        applied = (t0, t1, float(t0 != u0 or t1 != u1), (t0 / lim0) ** 2 + (t1 / lim1) ** 2)
        k0, n = self.k, self.substeps
        dist = self._disturbance[k0:k0 + n].tolist() if self._disturbance is not None else None
        if self.sensor is not None:
            self.sensor.load(k0, n)
        rows: list[tuple[float, ...]] = []
        finite, s, sums = self._physics_steps(u0, u1, applied, dist, rows)
        self.trace.extend(rows)
        if rows:
            self.true_measurement = m = _measurement(rows[-1][:8])
            self.measurement = m if s is None else s
        self.k = k = k0 + len(rows)
        contact, fx_sum, fz_sum, fn_sum, sx_sum, sz_sum, sn_sum, w_hi, w_lo, collisions, effort = sums
        if self.sensor is None:
            sx_sum, sz_sum, sn_sum = fx_sum, fz_sum, fn_sum
        return StepStats(k - k0, finite, contact, fx_sum, fz_sum, fn_sum, sx_sum, sz_sum, sn_sum, max(w_hi, -w_lo),
                         collisions, effort)

    def _physics_steps(self, u0: float, u1: float, applied: tuple, dist: list | None, rows: list
                       ) -> tuple[bool, Measurement | None, tuple]:
        """The physics steps of :meth:`run` (action torque ``u``, N m; ``applied`` without a prior) into ``rows``:
        (all finite, the last sensed measurement or None, the sums of :class:`StepStats`)."""
        advance, prior, dt = self.sim.advance, self.prior, self.dt
        (lim0, lim1), (L0, L1) = self.limit, self.episode.torque_limit
        t0, t1, saturated, effort_step = applied  # recomputed at each step when a prior acts
        avoid, l1, l2, normal_force, sensor = self._avoid, self.l1, self.l2, self._normal_force, self.sensor
        k = k0 = self.k
        jump, jump_mass = self._jump
        add_row = rows.append
        contact = fx_sum = fz_sum = fn_sum = effort = w_hi = w_lo = sx_sum = sz_sum = sn_sum = 0.0
        collisions, finite, s = 0, True, None
        for _ in range(self.substeps):
            if prior is not None:
                p0, p1 = self.prior_torque if k == self._prior_k else self.torque_of_prior()
                c0, c1 = p0 + u0, p1 + u1
                if not (_isfinite(c0) and _isfinite(c1)):  # never applied: "unstable"
                    finite = False
                    break
                t0, t1 = min(max(c0, -L0), L0), min(max(c1, -L1), L1)
                saturated = float(t0 != c0 or t1 != c1)
                effort_step = (t0 / lim0) ** 2 + (t1 / lim1) ** 2
            if k == jump:
                self.sim.set_payload_mass(jump_mass)
            if dist is not None:  # a disturbance torque: added after the clip, not in the trace's tau
                d0, d1 = dist[k - k0]
                q1, q2, w1, w2, fx, fz, cf = advance(t0 + d0, t1 + d1)
            else:
                q1, q2, w1, w2, fx, fz, cf = advance(t0, t1)
            if not _isfinite(q1 + q2 + w1 + w2 + fx + fz + cf):  # NaN, ±inf or an overflowing blow-up
                finite = False
                break
            k += 1
            fn = normal_force(q1, q2, fx, fz)
            row = (k * dt, q1, q2, w1, w2, fx, fz, fn, t0, t1, saturated, cf)
            add_row(row)
            contact += cf
            fx_sum += fx
            fz_sum += fz
            fn_sum += fn
            effort += effort_step
            if w1 > w_hi:  # the fastest joint: max |dq| = max(w_hi, −w_lo) after the loop
                w_hi = w1
            elif w1 < w_lo:
                w_lo = w1
            if w2 > w_hi:
                w_hi = w2
            elif w2 < w_lo:
                w_lo = w2
            if avoid is not None:  # a touch (PyBullet contact, or clearance −φ ≤ 0) of a surface not to touch
                collisions += cf > 0.0 or avoid(*tool_point(l1, l2, q1, q2)) >= 0.0
            if sensor is not None:
                s = sensor.read(k, q1, q2, w1, w2, fx, fz)
                sx_sum += s.fx
                sz_sum += s.fz
                sn_sum += s.normal_force
            if prior is not None:  # the next physics step's prior sees this reading
                self.k = k
                self.measurement = _measurement(row[:8]) if s is None else s
        return finite, s, (contact, fx_sum, fz_sum, fn_sum, sx_sum, sz_sum, sn_sum, w_hi, w_lo, collisions, effort)

    def scenario_trace(self) -> dict[str, np.ndarray]:
        """Extra trace arrays of an episode whose scenario acts in the loop (else none): the sensed
        readings (with a sensed trace) and the disturbance torque."""
        if not self.episode.in_loop:
            return {}
        n = self.trace.length
        record = self.sensor.record
        out = {k: v.copy() for k, v in record.views(SENSED_VIEWS, 0, n).items()} if record is not None else {}
        if self._disturbance is not None:
            d = np.zeros((n, 2))  # row k: the disturbance during the step that led to row k
            d[1:] = self._disturbance[: n - 1]
            out["tau_disturbance"] = d
        return out


__all__ = ["PhysicsLoop", "StepStats"]
