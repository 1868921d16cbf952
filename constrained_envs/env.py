"""One Gymnasium environment class for every constrained-motion task."""

from __future__ import annotations

import importlib
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from constrained_envs.env_options import (
    DEFAULT_CONTROL_HZ,
    DEFAULT_SIM_HZ,
    RENDER_MODES,
    check_options,
    episode_steps,
    resolved_residual_scale,
)
from constrained_envs.interfaces import Controller, Measurement, measurement_from_row
from constrained_envs.metrics import Trace, episode_metrics
from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.reference_window import ReferenceWindow
from constrained_envs.scenario_env import ScenarioMixin
from constrained_envs.scenarios import Scenario, load_scenarios
from constrained_envs.scenarios.runtime import EpisodePlan, base_contact, needs_loop
from constrained_envs.sim import ArmSimulation, ContactModel
from constrained_envs.tasks import Task, make_task

#: Observation slices (see the class docstring), without and with a prior.
OBS_SLICES = {
    "cos_sin_q": slice(0, 4),
    "dq": slice(4, 6),
    "task_error": slice(6, 8),
    "task_error_rate": slice(8, 10),
    "force": slice(10, 12),
    "desired_force": slice(12, 13),
    "force_error": slice(13, 14),
    "force_error_integral": slice(14, 15),
    "constraint_value": slice(15, 16),
    "phase": slice(16, 19),
}
OBS_DIM = 19
PRIOR_SLICE = slice(19, 21)

#: Observation scales: joint velocity (rad/s), position error (m), error rate
#: (m/s), force (N), force integral (N s), constraint value (m).
VELOCITY_SCALE, POSITION_SCALE, RATE_SCALE = 5.0, 0.1, 0.5
FORCE_SCALE, FORCE_INTEGRAL_SCALE, PHI_SCALE = 50.0, 10.0, 0.01

TERMINATIONS = ("collision", "force_limit", "unstable", "workspace")


class _RenderModes(tuple):
    """The render modes, whose membership test rejects a non-string: ``gym.make`` calls string
    methods on a ``render_mode`` it does not find here, so a ``True`` or a list would otherwise
    end in gymnasium's ``AttributeError`` instead of the env's ``ValueError`` naming the argument."""

    def __contains__(self, mode: object) -> bool:
        if mode is not None and not isinstance(mode, str):
            raise ValueError(f"ConstrainedArmEnv.render_mode must be one of {list(self)} or None, got {mode!r}")
        return tuple.__contains__(self, mode)


class ConstrainedArmEnv(ScenarioMixin, gym.Env):
    """Planar two-link arm under joint-torque control in constrained motion (PyBullet).

    ## Description
    A 2-link planar arm (SPEC §1) moves in the motion plane ``(x, z)`` with
    joint 1 at the origin. The task (``WallPolish``, ``CircleConstraint``,
    ``FineMotion``, ``FreeMotion`` or ``PayloadTracking``; SPEC §4) gives a
    surface, a reference trajectory with two derivatives and a desired normal
    force. PyBullet integrates at ``sim_hz``; one :meth:`step` holds the
    action for ``sim_hz / control_hz`` physics steps.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: joint torques as fractions of the task's
    ``torque_limit`` (N m). Finite out-of-range actions are clipped; an action
    that is not two real numbers of shape (2,) (NaN, ±inf, booleans, complex
    numbers, strings, dicts, another shape) raises ``ValueError``. With a
    ``prior`` controller the applied torque at every physics step is
    ``clip(prior(measurement, reference) + residual_scale · limit · action, ±limit)``,
    so action 0 reproduces the prior exactly. A non-finite prior torque is
    never applied: the episode ends ``unstable`` before that physics step.

    ## Observation Space
    Flat ``float32`` vector, each slice O(1)-scaled (names in ``OBS_SLICES``):

    ====  ======================  =============================================
    idx   name                    value
    ====  ======================  =============================================
    0-3   cos_sin_q               cos q1, sin q1, cos q2, sin q2
    4-5   dq                      joint velocities / 5 rad/s
    6-7   task_error              (x − x_d) / 0.1 m, tool centre
    8-9   task_error_rate         (dx − dx_d) / 0.5 m/s
    10-11 force                   sensed force on the tool (env-step mean) / 50 N
                                  (with a scenario's sensor model)
    12    desired_force           f_d / 50 N
    13    force_error             (f_n − f_d) / 50 N (env-step mean)
    14    force_error_integral    ∫(f_n − f_d) dt / 10 N s
    15    constraint_value        φ' (controller's surface) / 0.01 m, 0 without one
    16-18 phase                   sin, cos of 2π t/T and t/T (T = duration)
    19-20 prior_torque            prior's torque / limit (only with a prior; 0 when
                                  it is not finite: the next step ends ``unstable``)
    ====  ======================  =============================================

    ## Rewards
    ``r = −(w_p · min(|x − x_d| / σ_p, c) + w_f · min(|f_n − f_d| / σ_f, c)) / c
    − w_u · mean |τ / limit|² − w_c · collision``, with the task's
    ``reward`` weights (defaults σ_p = 1 cm, σ_f = 2 N, c = 10; the force term
    only when contact is desired). A termination adds
    ``−(w_p + w_f + w_u + w_c) / (1 − 0.99)``, the worst per-step cost over a
    γ = 0.99 horizon, so ending an episode early never pays (SPEC §7). Each
    term is in ``info["reward_terms"]``.

    ## Starting State
    The task's start (e.g. WallPolish: in contact, 0.2 m behind the reference
    in z), 1e-5 m inside a surface the tool should press on. Deterministic,
    unless a scenario's ``start`` section draws offsets at each reset.

    ## Episode End
    Truncation at the task duration. Termination, with the reason in
    ``info["termination"]``: ``collision`` (FineMotion: the tool touches the
    mirror, i.e. PyBullet reports contact with it or the tool's clearance is
    ≤ 0, unless ``terminate_on_collision=False``), ``force_limit`` (the
    normal force averaged over the env step exceeds ``force_limit``),
    ``unstable`` (non-finite state or prior torque, or a joint speed above
    ``max_joint_velocity``: PyBullet's own joint-speed cap is lifted, so the
    true speed is judged), ``workspace`` (tool farther than
    ``max_tracking_error`` from the reference). The last ``info`` of an
    episode holds ``episode_metrics`` (:mod:`constrained_envs.metrics`).

    ## Arguments
    ``task`` (name or :class:`~constrained_envs.tasks.Task`), ``sim_hz``
    (1000, integer in [100, 100000]), ``control_hz`` (100; must divide
    ``sim_hz``), ``prior`` (controller name or instance), ``residual_scale``
    (fraction of the torque limit in [0, 1], default 0.2 with a prior),
    ``render_mode`` (``"rgb_array"`` or ``"human"``), ``record_trace`` (a bool:
    keep the physics-rate trace in the last ``info["trace"]``), and any task
    field of ``configs/tasks/<task>.yaml`` (``duration``, ``model_error``,
    ``arm``, ``contact``, ``reward``, …). Every argument is validated
    (:mod:`constrained_envs.env_options`, the task's schema): a bad one is a
    ``ValueError`` naming it; ``duration × sim_hz`` is capped at 1e6 physics
    steps.
    The env truncates itself at the task duration; the registered
    ``max_episode_steps`` (``TimeLimit``) is the default duration at 100 Hz, so
    when ``gym.make`` lengthens ``duration`` or raises ``control_hz``, pass the
    matching ``max_episode_steps`` too (``env.unwrapped.max_steps`` is the
    right value).

    ``scenario`` (default ``None`` = ``"nominal"``: today's env, bit for bit):
    a name of :func:`constrained_envs.scenarios.scenario_names`, a YAML path, a
    dict or a :class:`~constrained_envs.scenarios.Scenario`. Its values (numbers
    or ``[low, high]`` ranges) are drawn from ``np_random`` at every reset and
    applied (units, frames and timing in :mod:`constrained_envs.scenarios`):

    * ``model_error.<m1|m2|lc1|lc2|I1|I2|b1|b2>`` (fractions): the prior's
      estimated model (``ControllerContext.model``, see ``controller_context``);
      replaces the task's ``model_error`` unless ``base: task``;
    * ``payload.mass`` (kg) at ``payload.position`` (m from joint 2 on link 2,
      default l2), ``payload.jump_mass`` (kg) from ``payload.jump_time`` (s) or
      ``jump_time_fraction``: a point mass in the simulation only;
    * ``contact.friction`` μ, ``contact.stiffness`` (N/m), ``contact.damping``
      (N s/m, default critical); ``surface.offset`` (m, away from the robot),
      ``surface.tilt`` (rad, planes): the physical surface only;
    * ``sensor.force_cutoff`` (Hz, first-order low-pass), ``force_delay``
      (physics steps), ``force_bias_x/z`` (N), ``force_noise`` (N std),
      ``force_resolution`` (N), ``encoder_noise`` (rad std on q),
      ``velocity_noise`` (rad/s std on dq, default 0);
    * ``disturbance.step|impulse|sinusoid.torque1/2`` (N m) with ``time`` (s) /
      ``time_fraction``, ``duration`` (s), ``frequency`` (Hz), ``phase`` (rad):
      joint torque added after the clip, not counted as effort;
    * ``actuator.torque_scale``: the applied torque is clipped at
      ``torque_scale · torque_limit``;
    * ``start.q1/q2`` (rad), ``start.dq1/dq2`` (rad/s): offsets of the start
      state; on a surface task the dependent joint is re-solved so that the
      tool keeps its nominal φ and dφ/dt.

    The prior's :class:`Measurement` and the observation (q, dq, force, force
    error, φ', task error) are built from the *sensed* readings with the
    *nominal* surface; the trace, ``episode_metrics``, reward, terminations and
    ``info`` keep the *true* state (``info["sensed"]`` holds the readings). The
    reset info and the last info hold ``info["scenario"] = {"name": str,
    "values": {flat drawn values}}``; ``episode_metrics`` holds ``scenario``
    and ``scenario_values``. With ``record_trace`` a scenario acting in the
    loop adds ``sensed_q``, ``sensed_dq``, ``sensed_force``, ``sensed_f_n`` and
    ``tau_disturbance`` to ``info["trace"]``.

    Domain randomisation: ``scenario`` may also be a list or tuple of scenarios
    (names, paths, dicts or :class:`Scenario` objects; a suite name, in the list
    or alone, expands to :func:`~constrained_envs.scenarios.suite_members`). At
    every reset one member of the expanded list (a repeated entry counts twice)
    is chosen uniformly with ``np_random`` (before its
    values are drawn, so ``reset(seed=s)`` gives the same member and draw) and
    applied as above; ``info["scenario"]["name"]`` names the chosen member and
    ``env.scenario`` is it (``env.scenarios`` holds all). The members share one
    simulation: they must agree on hard vs compliant contact and on the payload
    position (``ValueError`` otherwise); members without a payload then run with
    a zero payload mass. A single scenario (or a list of one) behaves exactly as
    a single scenario, with no extra draw.

    ## Version History
    * v0: initial release; ``scenario`` perturbations (the default changes nothing).
    """

    metadata = {"render_modes": _RenderModes(RENDER_MODES), "render_fps": 25}

    def __init__(
        self,
        task: str | Task = "WallPolish",
        *,
        sim_hz: int = DEFAULT_SIM_HZ,
        control_hz: int = DEFAULT_CONTROL_HZ,
        prior: str | Controller | None = None,
        residual_scale: float | None = None,
        render_mode: str | None = None,
        record_trace: bool = False,
        scenario: str | dict | Scenario | list | tuple | None = None,
        **task_overrides: Any,
    ) -> None:
        self.task = task if isinstance(task, Task) else make_task(task, **task_overrides)
        if isinstance(task, Task) and task_overrides:
            raise ValueError(f"task overrides {sorted(task_overrides)} need a task name, not a Task object")
        options = check_options(sim_hz=sim_hz, control_hz=control_hz, residual_scale=residual_scale,
                                render_mode=render_mode, record_trace=record_trace)
        self.sim_hz, self.control_hz = options.sim_hz, options.control_hz
        self.substeps = self.sim_hz // self.control_hz
        self.dt = 1.0 / self.sim_hz
        self.render_mode = options.render_mode
        self.record_trace = options.record_trace
        self.prior = _resolve_prior(prior, self.task.name)
        self.residual_scale = resolved_residual_scale(options.residual_scale, self.prior is not None)
        self.max_steps = episode_steps(self.task.config.duration, self.sim_hz, self.control_hz)

        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        dim = OBS_DIM + (2 if self.prior is not None else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, (dim,), np.float32)

        #: Every scenario of this env (one, or the members drawn from at each reset).
        self.scenarios = load_scenarios(scenario)
        #: The scenario of the current episode (the first member until the first reset).
        self.scenario = self.scenarios[0]
        #: The active scenario (None when it changes nothing: the nominal env, bit for bit).
        self._scn = None if self.scenario.is_nominal else self.scenario
        #: True when the scenario acts inside the physics loop (sensors, disturbances, ...).
        self._scn_loop = self._scn is not None and needs_loop(self._scn)
        n_phys = self.max_steps * self.substeps
        contact = ContactModel(**self.task.config.contact)
        payload_position = None
        if len(self.scenarios) > 1:
            contact, payload_position = self._check_members(n_phys)
        elif self._scn is not None:
            contact = base_contact(self._scn, self.task.config.contact)
            payload_position = self._check_scenario(self._scn, n_phys)
        self.sim = ArmSimulation(self.task.arm, self.task.surface, dt=self.dt,
                                 tool_radius=self.task.config.tool_radius, contact=contact,
                                 gui=render_mode == "human", payload_position=payload_position)
        self._base_contact = contact
        self.reference = ReferenceWindow(self.task, n_phys + 1, self.dt)
        self._trace = Trace(n_phys + 1)
        self._limit = self.task.torque_limit
        self._surface = self.task.surface
        self._estimated_arm = self.task.estimated_arm  # the controllers' model; a scenario may redraw it
        if self.prior is not None:  # a controller that cannot serve this task fails here, not at reset
            try:
                self.prior.reset(self.controller_context())
            except ValueError as exc:
                raise ValueError(f"ConstrainedArmEnv.prior: {exc}") from None
        # A plane's normal is constant: read it once (the hot path needs it every physics step).
        self._surface_normal = tuple(self._surface.normal) if isinstance(self._surface, PlaneConstraint) else None
        # A plane the tool must not touch is checked at every physics step: (n_x, n_z, distance).
        self._collision_plane = (*self._surface.normal, self._surface.distance) \
            if self._surface_normal is not None and not self.task.contact_desired else None
        if self._surface is not None and not self.task.contact_desired and self._collision_plane is None:
            raise ValueError("collision checking supports plane surfaces only")
        self._nominal_surface = self._surface
        self._nominal_normal = self._surface_normal
        self._scenario_info = {"name": self.scenario.name, "values": self._model_error_values(None)}
        self._plan: EpisodePlan | None = None
        self._true_measurement: Measurement | None = None
        any_loop = any(not m.is_nominal and needs_loop(m) for m in self.scenarios)
        self._sensed = Trace(n_phys + 1, width=7) if any_loop and self.record_trace else None
        self._closed = False
        self._reset_state()
        self._done = True  # until reset()

    def controller_context(self, dt: float | None = None):
        """The :class:`ControllerContext` of this episode (estimated model, nominal
        constraint) at period ``dt`` (default: the physics step)."""
        return self.task.context(self.dt if dt is None else dt, model=self._estimated_arm)

    # --- gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        q0, dq0 = self.task.initial_state()
        if len(self.scenarios) > 1:  # domain randomisation: choose this episode's member
            i = int(self.np_random.integers(len(self.scenarios)))
            self.scenario = self.scenarios[i]
            self._scn = None if self.scenario.is_nominal else self.scenario
            self._scn_loop = self._scn is not None and needs_loop(self._scn)
            self._base_contact = self._member_contacts[i]
            self._apply_scenario(self.scenario)
        elif self._scn is not None:
            self._apply_scenario()
        if self._plan is not None:  # a scenario's start section may move the start
            q0, dq0 = self._plan.q0, self._plan.dq0
        self.sim.reset(q0, dq0)
        self._reset_state()
        self._done = False
        if self.prior is not None:
            self.prior.reset(self.controller_context())
        m = self._measurement = self._measure(0.0)
        self._trace.append((0.0, *m.q, *m.dq, *m.force, m.normal_force, 0.0, 0.0, 0.0,
                            self.sim.contact_normal_force()))
        if self._scn_loop:
            self._true_measurement = m
            m = self._measurement = self._sense_reset(m)
        self._prior_tau = self._prior_torque(0) if self.prior is not None else np.zeros(2)
        kin = self._kinematics()
        kin_true = self._kinematics(self._true_measurement) if self._scn_loop else kin
        info = self._info(kin_true, {"scenario": self.scenario_info()})
        return self._observation(m.force, m.normal_force, kin), info

    def step(self, action):
        if self._done:
            raise RuntimeError("the episode has ended (or never started): call reset() before step()")
        a = _check_action(action)
        start = self._k
        st = self._run_physics_scenario(a) if self._scn_loop else self._run_physics(a)
        n = max(self._k - start, 1)  # 0 when the first physics step is not finite
        f_n = st[3] / n
        self._steps += 1
        unstable = not st[6]
        if self.prior is not None and not unstable:
            self._prior_tau = self._prior_torque(self._k)
        kin = self._kinematics()
        if self._scn_loop:  # the env judges the true state; the observation is sensed
            kin_true = self._kinematics(self._true_measurement)
            force, f_n_obs = np.array((st[8] / n, st[9] / n)), st[10] / n
        else:
            kin_true, force, f_n_obs = kin, np.array((st[1] / n, st[2] / n)), f_n
        self._collisions = st[5]
        reason = "unstable" if unstable else self._termination(st[4], f_n, kin_true)
        terms = self._reward_terms(f_n, st[7] / n, reason, kin_true)
        reward = float(sum(terms.values()))
        terminated = reason is not None
        truncated = not terminated and self._steps >= self.max_steps
        info = self._info(kin_true, {"reward_terms": terms, "contact_normal_force": st[0] / n,
                                     "normal_force_step_mean": f_n})
        info["termination"] = reason
        self._return += reward
        if terminated or truncated:
            info["episode_metrics"] = self._episode_metrics(reason)
            info["scenario"] = self.scenario_info()
            if self.record_trace:
                info["trace"] = {k: v.copy() for k, v in self._trace.arrays().items()}
                if self._scn_loop:
                    info["trace"].update(self._scenario_trace())
            self._done = True
        if reason == "unstable":  # non-finite, or speeds the float32 observation may not hold
            obs = np.zeros(self.observation_space.shape, np.float32)
        else:
            obs = self._observation(force, f_n_obs, kin)
        return obs, reward, terminated, truncated, info

    def _run_physics(self, a: tuple[float, float]) -> tuple:
        """The physics-step loop of one env step.

        Each physics step: torque = (prior torque at this step, if any) +
        scale · action, clipped to the limits → PyBullet step → sensors →
        one trace row. The prior is called exactly once per physics step, with
        the measurement after the previous step and the reference at this time;
        a non-finite prior torque is never applied, and a physics step that
        leaves a non-finite state (q, dq, force) is not recorded: the loop
        stops there ("all finite" False, the episode ends ``unstable``), so the
        trace, measurement and sums hold finite values only. A collision
        step (a surface the tool must not touch) is one where PyBullet reports
        contact with it (summed ``normalForce`` > 0) or the tool's clearance is
        ≤ 0. Plain floats throughout: this loop is the hot path. Returns sums
        over the physics steps run: ``(contact normal force, force x, force z,
        sensed normal force, max |dq|, collision steps, all finite, Σ|τ/limit|²)``.
        """
        sim, trace, dt, prior = self.sim, self._trace, self.dt, self.prior
        lim0, lim1 = float(self._limit[0]), float(self._limit[1])
        scale = self.residual_scale if prior is not None else 1.0
        u0, u1 = scale * lim0 * a[0], scale * lim1 * a[1]
        t0, t1 = min(max(u0, -lim0), lim0), min(max(u1, -lim1), lim1)
        saturated = float(t0 != u0 or t1 != u1)
        plane = self._collision_plane
        l1, l2 = self.task.arm.l1, self.task.arm.l2
        contact = fx_sum = fz_sum = fn_sum = effort = w_max = 0.0
        collisions, finite = 0, True
        k = self._k
        row = None
        for _ in range(self.substeps):
            if prior is not None:
                p = self._prior_tau if k == self._prior_k else self._prior_torque(k)
                c0, c1 = float(p[0]) + u0, float(p[1]) + u1
                if not (math.isfinite(c0) and math.isfinite(c1)):
                    finite = False
                    break
                t0, t1 = min(max(c0, -lim0), lim0), min(max(c1, -lim1), lim1)
                saturated = float(t0 != c0 or t1 != c1)
            sim.step((t0, t1))
            q1, q2, w1, w2, fx, fz = sim.readings()
            cf = sim.contact_normal_force()
            if not math.isfinite(q1 + q2 + w1 + w2 + fx + fz + cf):  # NaN, ±inf or an overflowing blow-up
                finite = False
                break
            k += 1
            fn = self._normal_force(q1, q2, fx, fz)
            row = (k * dt, q1, q2, w1, w2, fx, fz, fn, t0, t1, saturated, cf)
            trace.append(row)
            contact += cf
            fx_sum += fx
            fz_sum += fz
            fn_sum += fn
            effort += (t0 / lim0) ** 2 + (t1 / lim1) ** 2
            w_max = max(w_max, abs(w1), abs(w2))
            if plane is not None:  # a touch (PyBullet contact, or clearance ≤ 0) of a surface not to touch
                n0, n1, c = plane
                x, z = l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
                collisions += cf > 0.0 or n0 * x + n1 * z - c >= 0.0
            if prior is not None:
                self._measurement = measurement_from_row(row)
        if prior is None and row is not None:
            self._measurement = measurement_from_row(row)
        self._k = k
        return contact, fx_sum, fz_sum, fn_sum, w_max, collisions, finite, effort

    def render(self):
        if self.render_mode == "rgb_array":
            k = min(self._k, self.reference.rows - 1)
            return self.sim.render(markers={"target": self.reference.at(k).x})
        return None

    def close(self) -> None:
        if not self._closed:
            self.sim.close()
            self._closed = True

    # --- per-step pieces -----------------------------------------------------------------
    def _reset_state(self) -> None:
        self._k = 0
        self._step_start = 0
        self._steps = 0
        self._return = 0.0
        self._force_error_integral = 0.0
        self._prior_k = 0
        self._collisions = 0
        self._trace.length = 0

    def _measure(self, t: float) -> Measurement:
        """Sensor readings after the last physics step or reset."""
        q1, q2, w1, w2, fx, fz = self.sim.readings()
        return measurement_from_row((t, q1, q2, w1, w2, fx, fz, self._normal_force(q1, q2, fx, fz)))

    def _normal_force(self, q1: float, q2: float, fx: float, fz: float) -> float:
        """Normal force ``f_n = −∇φ(p)·F`` (N) of the sensed tool force ``F``; 0 without a surface."""
        if self._surface is None:
            return 0.0
        if self._surface_normal is not None:
            n0, n1 = self._surface_normal
        else:
            n0, n1 = self._surface.gradient(self._tool_position(np.array((q1, q2))))
        return -(n0 * fx + n1 * fz)

    def _prior_torque(self, k: int) -> np.ndarray:
        self._prior_k = k
        return np.asarray(self.prior.torque(self._measurement, self.reference.at(k)), dtype=float)

    def _tool_position(self, q: np.ndarray) -> np.ndarray:
        """Tool-centre position (m) at joint angles ``q``."""
        a = self.task.arm
        q1, q12 = float(q[0]), float(q[0] + q[1])
        return np.array([a.l1 * math.cos(q1) + a.l2 * math.cos(q12), a.l1 * math.sin(q1) + a.l2 * math.sin(q12)])

    def _kinematics(self, m: Measurement | None = None) -> dict[str, Any]:
        """Tool position/velocity, tracking errors and constraint value at the current row
        of measurement ``m`` (default: the sensed :attr:`_measurement`)."""
        (ref, k), arm = self.reference.locate(self._k), self.task.arm
        m = self._measurement if m is None else m
        q1, q2 = m.q
        w1, w12 = m.dq[0], m.dq[0] + m.dq[1]
        c1, s1, c12, s12 = math.cos(q1), math.sin(q1), math.cos(q1 + q2), math.sin(q1 + q2)
        p = np.array((arm.l1 * c1 + arm.l2 * c12, arm.l1 * s1 + arm.l2 * s12))
        dp = np.array((-arm.l1 * s1 * w1 - arm.l2 * s12 * w12, arm.l1 * c1 * w1 + arm.l2 * c12 * w12))
        constraint = self.task.controller_constraint
        phi = constraint.surface_value(p) + constraint.offset if constraint is not None else None
        return {"p": p, "dp": dp, "e": p - ref.x[k], "de": dp - ref.dx[k], "phi": phi}

    def _termination(self, w_max: float, f_n: float, kin: dict[str, Any]) -> str | None:
        """Reason to end the episode after this env step, or ``None``."""
        cfg = self.task.config
        if w_max > cfg.max_joint_velocity:
            return "unstable"
        if self._collisions and getattr(cfg, "terminate_on_collision", True):
            return "collision"
        if f_n > cfg.force_limit:
            return "force_limit"
        if math.hypot(*kin["e"]) > cfg.max_tracking_error:
            return "workspace"
        return None

    def _reward_terms(self, f_n: float, effort: float, reason: str | None, kin: dict[str, Any]) -> dict[str, float]:
        """The per-step reward terms of the class docstring (effort = mean Σ(τ/limit)²)."""
        w = self.task.config.reward
        pos = min(math.hypot(*kin["e"]) / w.position_scale, w.clip) / w.clip
        terms = {"position": -w.position * pos, "effort": -w.effort * effort}
        if self.task.contact_desired:
            ref, k = self.reference.locate(self._k)
            terms["force"] = -w.force * min(abs(f_n - ref.f_d[k]) / w.force_scale, w.clip) / w.clip
        terms["collision"] = -w.collision * self._collisions / self.substeps
        worst = w.position + w.force + w.effort + w.collision
        terms["termination"] = -worst / (1.0 - 0.99) if reason is not None else 0.0
        return terms

    def _observation(self, force: np.ndarray, f_n: float, kin: dict[str, Any]) -> np.ndarray:
        """The observation vector of the class docstring."""
        k, m = self._k, self._measurement
        ref, i = self.reference.locate(k)
        f_d = float(ref.f_d[i])
        if k > 0:
            self._force_error_integral += (f_n - f_d) * self.substeps * self.dt
        phi = kin["phi"] if kin["phi"] is not None else 0.0
        t, T = k * self.dt, self.task.config.duration
        q1, q2 = m.q
        e, de = kin["e"], kin["de"]
        values = [
            math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2),
            m.dq[0] / VELOCITY_SCALE, m.dq[1] / VELOCITY_SCALE,
            e[0] / POSITION_SCALE, e[1] / POSITION_SCALE, de[0] / RATE_SCALE, de[1] / RATE_SCALE,
            force[0] / FORCE_SCALE, force[1] / FORCE_SCALE,
            f_d / FORCE_SCALE, (f_n - f_d) / FORCE_SCALE,
            self._force_error_integral / FORCE_INTEGRAL_SCALE, phi / PHI_SCALE,
            math.sin(2 * math.pi * t / T), math.cos(2 * math.pi * t / T), t / T,
        ]
        if self.prior is not None:
            p0, p1 = self._prior_tau[0] / self._limit[0], self._prior_tau[1] / self._limit[1]
            if not (math.isfinite(p0) and math.isfinite(p1)):  # the next step ends "unstable"
                p0 = p1 = 0.0
            values += [p0, p1]
        return np.array(values, dtype=np.float32)

    def _info(self, kin: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
        """Privileged state for controllers' logs and metrics (SI units, motion-plane frame).
        With a scenario acting in the loop these are the true values and ``sensed`` holds the readings."""
        k, m = self._k, self._measurement
        ref, i = self.reference.locate(k)
        if self._scn_loop:
            s, m = m, self._true_measurement
        info = {
            "time": k * self.dt, "q": m.q, "dq": m.dq,
            "tool_position": kin["p"], "tool_velocity": kin["dp"],
            "force": m.force, "normal_force": m.normal_force,
            "q_d": ref.q[i].copy(), "dq_d": ref.dq[i].copy(), "ddq_d": ref.ddq[i].copy(),
            "x_d": ref.x[i].copy(), "dx_d": ref.dx[i].copy(), "ddx_d": ref.ddx[i].copy(),
            "f_d": float(ref.f_d[i]), "f_d_integral": float(ref.f_d_integral[i]),
            "phi": kin["phi"],
            "clearance": -self._surface.surface_value(kin["p"]) if self._surface is not None else None,
            "torque": self._trace.buffer[max(self._trace.length - 1, 0), 8:10].copy(),
            "termination": None,
        }
        if self.prior is not None:
            info["prior_signals"] = self.prior.signals()
        if self._scn_loop:
            info["sensed"] = {"q": s.q, "dq": s.dq, "force": s.force, "normal_force": s.normal_force}
        info.update(extra)
        return info

    def _episode_metrics(self, reason: str | None) -> dict[str, Any]:
        if self._scn is None:
            metrics = episode_metrics(self.task, self._trace.arrays())
        else:
            metrics = episode_metrics(self.task, self._trace.arrays(), surface=self._surface)
        metrics.update({"steps": self._steps, "return": self._return + 0.0,
                        "termination": reason or "time_limit", "scenario": self._scenario_info["name"],
                        "scenario_values": dict(self._scenario_info["values"])})
        return metrics


def _check_action(action: Any) -> tuple[float, float]:
    """The action as two floats clipped to [-1, 1].

    It must be two real numbers (a float or integer array or sequence of shape
    (2,)): booleans, complex numbers, strings, ``None``, dicts and other objects,
    another shape, NaN and ±inf raise ``ValueError`` naming the action.
    """
    if isinstance(action, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in action):
        raise ValueError(f"action must be two real numbers, got booleans in {action!r}")
    try:
        a = np.asarray(action)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"action must be two real numbers of shape (2,), got {action!r}") from exc
    if a.dtype.kind not in "iuf":
        raise ValueError(f"action must be two real numbers (float or int), got {action!r} (dtype {a.dtype})")
    if a.shape != (2,):
        raise ValueError(f"action must have shape (2,), got shape {a.shape}: {action!r}")
    a0, a1 = float(a[0]), float(a[1])
    if not (math.isfinite(a0) and math.isfinite(a1)):
        raise ValueError(f"action must be finite, got {action!r}")
    return min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)


def _resolve_prior(prior: str | Controller | None, task_name: str) -> Controller | None:
    """A controller instance from a registry name (lazy import of ``baselines``) or as given."""
    if prior is None:
        return None
    if isinstance(prior, str):
        baselines = importlib.import_module("baselines")
        try:
            return baselines.make_controller(prior, task=task_name)
        except ValueError as exc:
            raise ValueError(f"ConstrainedArmEnv.prior: {exc}") from None
    if not isinstance(prior, Controller):
        raise ValueError(f"ConstrainedArmEnv.prior must be a controller name or a Controller, got {prior!r:.80}")
    return prior
