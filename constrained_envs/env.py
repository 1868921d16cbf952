"""One Gymnasium environment class for every constrained-motion task.

The env only composes: the task (reference, reward terms, termination), the
simulation (:mod:`constrained_envs.sim`), the episode's scenario
(:mod:`constrained_envs.scenarios.session`), the physics-step loop with its
sensor model (:mod:`constrained_envs.physics_loop`) and the observation
(:mod:`constrained_envs.observation`).
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import logger, spaces
from gymnasium.utils import EzPickle

from constrained_envs.controllers import resolve_prior
from constrained_envs.env_options import (
    DEFAULT_CONTROL_HZ,
    DEFAULT_RENDER_HEIGHT,
    DEFAULT_RENDER_WIDTH,
    DEFAULT_SIM_HZ,
    RENDER_MODES,
    RenderModes,
    check_action,
    check_options,
    episode_steps,
    resolved_residual_scale,
)
from constrained_envs.interfaces import Controller, ControllerContext, Measurement, Reference
from constrained_envs.metrics import episode_metrics
from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.observation import (
    OBS_DIM,
    OBS_SLICES,
    PRIOR_SLICE,
    Kinematics,
    kinematics,
    observation,
    step_info,
)
from constrained_envs.physics_loop import PhysicsLoop, StepStats
from constrained_envs.picture import desired_path, scene_of
from constrained_envs.reference_window import ReferenceWindow
from constrained_envs.scenarios import Scenario
from constrained_envs.scenarios.session import ScenarioSession, ScenarioViews
from constrained_envs.sim import ArmSimulation
from constrained_envs.sim.drawing import Scene, draw_scene
from constrained_envs.sim.render import gui_unavailable_reason
from constrained_envs.tasks import RewardInputs, Task, make_task
from constrained_envs.terminations import TERMINATIONS
from constrained_envs.trace import SENSED_COLUMNS, TRACE_COLUMNS, TRACE_VIEWS, Trace, column_slice

_TAU = column_slice(TRACE_COLUMNS, TRACE_VIEWS["tau"])  # the applied torque of a trace row


class ConstrainedArmEnv(ScenarioViews, gym.Env, EzPickle):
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
    The task's ``reward`` names the variant (:mod:`constrained_envs.tasks.reward`;
    ``gym.make(id, reward="clipped")`` picks the other), computed from the
    *true* state of the env step; each term is in ``info["reward_terms"]`` (with the full
    ``info``) and they sum to the reward. ``dense`` (every task's default, for training):
    with ``L(e; σ) = log(1 + e/σ)`` (strictly increasing, never saturating),
    ``r = −w_p L(|x − x_d|; σ_p) − w_s L(d; σ_s) − w_f L(|f_n − f_d|; σ_f)
    + w_c min(f_n, f_d)/f_d − w_u mean Σ(τ/limit)² − w_col · collision``, where
    ``d`` is the gap to the surface a pressing task presses on (FineMotion: the
    distance off the growth surface; no term on the free-motion tasks), the
    force and contact terms only where contact is desired, ``f_n`` the true
    env-step mean normal force (N). Defaults (``dense_reward`` in the task
    YAML): σ_p = σ_s = 1 mm, σ_f = 0.5 N, every weight 1 but effort 0.05.
    ``clipped`` (the reward of earlier releases; ``clipped_reward``):
    ``r = −(w_p min(|x − x_d|/σ_p, c) + w_f min(|f_n − f_d|/σ_f, c))/c
    − w_u mean Σ(τ/limit)² − w_c · collision`` with σ_p = 1 cm, σ_f = 2 N,
    c = 10: flat wherever both errors exceed 10 units. A termination adds
    ``−W / (1 − γ)``, W the worst per-step cost of a surviving step and γ the
    variant's ``discount`` (0.99 in every task's YAML), so ending an episode
    early never pays (SPEC §7). The task computes the terms
    (:meth:`~constrained_envs.tasks.Task.reward_terms`). Evaluation and
    verdicts use ``episode_metrics``, never the reward.

    ## Starting State
    The task's start (e.g. WallPolish: in contact, 0.2 m behind the reference
    in z), 1e-5 m inside a surface the tool should press on. Deterministic,
    unless a scenario's ``start`` section draws offsets at each reset.

    ## Episode End
    Truncation after ``max_steps = round(duration · control_hz)`` env steps:
    the env is the one owner of the episode length (its tables, sensor noise
    and disturbances are drawn for it, and its last ``info`` carries the
    episode's metrics), so the registered IDs set no ``max_episode_steps``
    (one given to ``gym.make`` adds a ``TimeLimit`` that can only end
    episodes earlier). Termination, decided by the task
    (:meth:`~constrained_envs.tasks.Task.termination`), with the reason in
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
    ``render_mode`` (``"rgb_array"``, ``"human"``, or ``"rgb_array_list"``
    through ``gym.make``), ``render_width`` and ``render_height`` (pixels of an
    ``rgb_array`` frame, 640 × 480), ``record_trace`` (a bool:
    keep the physics-rate trace in the last ``info["trace"]``), ``info``
    (``"full"``, the default: every step's ``info`` holds the privileged state
    above; ``"lean"``, for training: only ``termination``, with
    ``episode_metrics``, ``scenario`` and the trace in the last ``info`` and
    ``scenario`` in the reset info as before, so that a ``VecEnv``'s per-step
    deep copy of the infos stays cheap: the 22 entries and ``reward_terms`` cost
    20–40 µs of a ~200 µs step; the trajectory is the same either way), and any task
    field of ``configs/tasks/<task>.yaml`` (``duration``, ``model_error``,
    ``arm``, ``contact``, ``reward``, ``dense_reward``, …). Every argument is validated
    (:mod:`constrained_envs.env_options`, the task's schema): a bad one is a
    ``ValueError`` naming it; ``duration × sim_hz`` is capped at 3.6e6 physics
    steps (an hour at 1 kHz). ``prior`` names are resolved by
    :mod:`constrained_envs.controllers` (the controller packages' entry points).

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

    The prior's :class:`Measurement` (also :attr:`measurement`, with the
    physics step :attr:`physics_step`, for wrappers) and the observation (q, dq, force, force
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

    Rendering: a frame (:meth:`render_frame`, any size, in any render mode)
    shows the arm at its true state, the episode's surface, the desired path,
    the contact point, the sensed force beside the desired one and a caption
    (time, forces, tool error). One frame per env step, so
    ``metadata["render_fps"]`` is ``control_hz`` and Gymnasium's
    ``RecordVideo`` plays in real time. ``"human"`` opens PyBullet's window; on
    a machine without a display it warns and runs off-screen instead (PyBullet
    would end the process). Pickling re-creates the env from its constructor
    arguments (Gymnasium's ``EzPickle``: reset it after unpickling, in any
    process); ``copy.deepcopy`` gives an env in the same state on its own
    PyBullet client that steps identically.

    ## Version History
    * v0: initial release; ``scenario`` perturbations (the default changes nothing); the
      episode length is the task's duration alone (no registered ``TimeLimit``). Before any
      release the default reward became ``dense``; the earlier reward is ``reward="clipped"``
      (the project has not been released, so the IDs stay at v0); ``info="lean"``
      for training.
    """

    #: ``render_fps`` is the instance's ``control_hz`` (one frame per env step: real time).
    metadata = {"render_modes": RenderModes(RENDER_MODES), "render_fps": DEFAULT_CONTROL_HZ}

    def __init__(
        self,
        task: str | Task = "WallPolish",
        *,
        sim_hz: int = DEFAULT_SIM_HZ,
        control_hz: int = DEFAULT_CONTROL_HZ,
        prior: str | Controller | None = None,
        residual_scale: float | None = None,
        render_mode: str | None = None,
        render_width: int = DEFAULT_RENDER_WIDTH,
        render_height: int = DEFAULT_RENDER_HEIGHT,
        record_trace: bool = False,
        info: str = "full",
        scenario: str | dict | Scenario | list | tuple | None = None,
        **task_overrides: Any,
    ) -> None:
        EzPickle.__init__(self, task, sim_hz=sim_hz, control_hz=control_hz, prior=prior,
                          residual_scale=residual_scale, render_mode=render_mode, render_width=render_width,
                          render_height=render_height, record_trace=record_trace, info=info, scenario=scenario,
                          **task_overrides)
        self.task = task if isinstance(task, Task) else make_task(task, **task_overrides)
        if isinstance(task, Task) and task_overrides:
            raise ValueError(f"task overrides {sorted(task_overrides)} need a task name, not a Task object")
        options = check_options(sim_hz=sim_hz, control_hz=control_hz, residual_scale=residual_scale,
                                render_mode=render_mode, render_width=render_width, render_height=render_height,
                                record_trace=record_trace, info=info)
        self.sim_hz, self.control_hz = options.sim_hz, options.control_hz
        self.substeps = self.sim_hz // self.control_hz
        self.dt = 1.0 / self.sim_hz
        self.render_mode = options.render_mode
        self.render_size = (options.render_width, options.render_height)
        self.metadata = {**type(self).metadata, "render_fps": self.control_hz}
        gui = self.render_mode == "human" and self._gui_opens()
        self.record_trace = options.record_trace
        self.lean_info = options.info == "lean"
        self.prior = resolve_prior(prior, self.task.name)
        self.residual_scale = resolved_residual_scale(options.residual_scale, self.prior is not None)
        self.max_steps = episode_steps(self.task.config.duration, self.sim_hz, self.control_hz)

        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        dim = OBS_DIM + (2 if self.prior is not None else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, (dim,), np.float32)

        n_phys = self.max_steps * self.substeps
        self._scenarios = ScenarioSession(scenario, self.task, sim_hz=self.sim_hz, dt=self.dt, n_phys=n_phys)
        self.sim = ArmSimulation(self.task.arm, self.task.surface, dt=self.dt,
                                 tool_radius=self.task.config.tool_radius, contact=self._scenarios.contact,
                                 gui=gui, payload_position=self._scenarios.payload_position)
        self.reference = ReferenceWindow(self.task, n_phys + 1, self.dt)
        self._trace = Trace(n_phys + 1)
        sensed = Trace(n_phys + 1, SENSED_COLUMNS) if self._scenarios.any_in_loop and self.record_trace else None
        if self.prior is not None:  # a controller that cannot serve this task fails here, not at reset
            try:
                self.prior.reset(self.controller_context())
            except ValueError as exc:
                raise ValueError(f"ConstrainedArmEnv.prior: {exc}") from None
        surface = self.task.surface
        if surface is not None and not self.task.contact_desired and not isinstance(surface, PlaneConstraint):
            raise ValueError("collision checking supports plane surfaces only")
        self._loop = PhysicsLoop(self.sim, self._trace, self.reference, dt=self.dt, substeps=self.substeps,
                                 torque_limit=self.task.torque_limit, l1=self.task.arm.l1, l2=self.task.arm.l2,
                                 prior=self.prior, action_scale=self.residual_scale,
                                 collision_surface=surface is not None and not self.task.contact_desired,
                                 nominal_surface=surface, sensed=sensed)
        self._closed = False
        self._steps, self._return, self._force_error_integral = 0, 0.0, 0.0
        self._done = True  # until reset()
        self._picture: tuple[np.ndarray, float] | None = None  # desired path and force scale, on first render

    @staticmethod
    def _gui_opens() -> bool:
        """Whether PyBullet's GUI can open; without a display ``render_mode="human"`` falls back to an
        off-screen client (with a warning) instead of letting PyBullet end the process."""
        reason = gui_unavailable_reason()
        if reason is not None:
            logger.warn(f"ConstrainedArmEnv: render_mode='human' needs a display, {reason}: running without "
                        "the PyBullet window (render() returns None; use render_mode='rgb_array' for frames)")
        return reason is None

    # --- what wrappers and controllers may read ---------------------------------------------
    @property
    def measurement(self) -> Measurement | None:
        """What the sensors read after the last physics step (what a prior is given); ``None`` before
        the first reset."""
        return self._loop.measurement

    @property
    def physics_step(self) -> int:
        """Physics steps since the last reset: the reference row a controller is given now
        (``reference.at(physics_step)``)."""
        return self._loop.k

    def controller_context(self, dt: float | None = None) -> ControllerContext:
        """The :class:`ControllerContext` of this episode (estimated model, nominal
        constraint) at period ``dt`` (default: the physics step)."""
        return self.task.context(self.dt if dt is None else dt, model=self._scenarios.episode.estimated_arm)

    # --- gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode = self._scenarios.reset(self.np_random, self.sim)
        plan = episode.plan
        q0, dq0 = (plan.q0, plan.dq0) if plan is not None else self.task.initial_state()
        self.sim.reset(q0, dq0)
        self._steps, self._return, self._force_error_integral = 0, 0.0, 0.0
        self._done = False
        if self.prior is not None:
            self.prior.reset(self.controller_context())
        m = self._loop.start(episode)
        ref = self.reference.at(0)
        kin = self._kinematics(m, ref)
        kin_true = self._kinematics(self._loop.true_measurement, ref) if episode.in_loop else kin
        info = {"scenario": self.scenario_info()} if self.lean_info else \
            self._info(kin_true, ref, {"scenario": self.scenario_info()})
        return self._observation((m.fx, m.fz), m.normal_force, kin, ref), info

    def step(self, action):
        if self._done:
            raise RuntimeError("the episode has ended (or never started): call reset() before step()")
        a0, a1 = check_action(action)
        loop, episode = self._loop, self._scenarios.episode
        st = loop.run(a0, a1)
        n = max(st.steps, 1)  # 0 when the first physics step is not finite
        f_n = st.normal_force / n
        self._steps += 1
        if self.prior is not None and st.finite:
            loop.prior_torque = loop.torque_of_prior()
        ref = self.reference.at(loop.k)
        kin = self._kinematics(loop.measurement, ref)
        kin_true = self._kinematics(loop.true_measurement, ref) if episode.in_loop else kin
        error = kin_true.tracking_error
        reason = self.task.termination(st.max_joint_speed, st.collision_steps, f_n, error) if st.finite \
            else "unstable"
        surface = episode.surface
        phi = surface.value_at(kin_true.x, kin_true.z) if surface is not None else None
        terms = self.task.reward_terms(RewardInputs(error, self.task.surface_error(phi), f_n, ref.f_d, st.effort / n,
                                                    st.collision_steps, self.substeps, reason is not None))
        reward = float(sum(terms.values()))
        terminated = reason is not None
        truncated = not terminated and self._steps >= self.max_steps
        if self.lean_info:  # what learners and Monitor read
            info = {"termination": reason}
        else:
            info = self._info(kin_true, ref, {"reward_terms": terms,
                                              "contact_normal_force": st.contact_normal_force / n,
                                              "normal_force_step_mean": f_n})
            info["termination"] = reason
        self._return += reward
        if terminated or truncated:
            self._end_episode(info, reason)
        if reason == "unstable":  # non-finite, or speeds the float32 observation may not hold
            obs = np.zeros(self.observation_space.shape, np.float32)
        else:
            obs = self._observation((st.sensed_force_x / n, st.sensed_force_z / n), st.sensed_normal_force / n,
                                    kin, ref)
        return obs, reward, terminated, truncated, info

    def render(self):
        """``rgb_array``: the frame of :meth:`render_frame` at ``render_width × render_height``; ``human``:
        PyBullet's window draws itself (``None``)."""
        if self.render_mode == "rgb_array":
            return self.render_frame(*self.render_size)
        return None

    def scene(self, title: str | None = None) -> Scene:
        """What a frame shows now (:mod:`constrained_envs.picture`); ``title`` opens its caption."""
        loop = self._loop
        if loop.true_measurement is None:
            raise RuntimeError("call reset() before rendering")
        if self._picture is None:
            self._picture = desired_path(self.task)
        path, force_scale = self._picture
        ref = self.reference.at(min(loop.k, self.reference.rows - 1))
        return scene_of(self.task, self._scenarios.episode.surface, loop.true_measurement, loop.measurement, ref,
                        path, force_scale, title)

    def render_frame(self, width: int = DEFAULT_RENDER_WIDTH, height: int = DEFAULT_RENDER_HEIGHT,
                     title: str | None = None) -> np.ndarray:
        """RGB image (``height``, ``width``, 3) uint8 of the current state, in any render mode: the arm,
        surface, desired path, contact point, sensed and desired force arrows and a caption
        (:func:`constrained_envs.sim.drawing.draw_scene`)."""
        return draw_scene(self.scene(title), width, height)

    def __deepcopy__(self, memo: dict) -> ConstrainedArmEnv:
        """An env in the same state on a new PyBullet client: the same episode, sensor and scenario
        state, prior state and random streams, so it steps identically (bit for bit on one machine)."""
        if self._closed:
            raise ValueError("cannot copy a closed ConstrainedArmEnv")
        clone = type(self).__new__(type(self))
        memo[id(self)] = clone
        for name, value in self.__dict__.items():
            setattr(clone, name, copy.deepcopy(value, memo))
        return clone

    def close(self) -> None:
        if not self._closed:
            self.sim.close()
            self._closed = True

    # --- per-step pieces -----------------------------------------------------------------
    def _kinematics(self, m: Measurement, ref: Reference) -> Kinematics:
        return kinematics(self.task.arm.l1, self.task.arm.l2, m, ref, self.task.controller_constraint)

    def _observation(self, force: tuple[float, float], f_n: float, kin: Kinematics, ref: Reference) -> np.ndarray:
        """The observation vector of the class docstring (sensed step-mean force and normal force, N)."""
        k = self._loop.k
        if k > 0:
            self._force_error_integral += (f_n - ref.f_d) * self.substeps * self.dt
        prior = None
        if self.prior is not None:
            (p0, p1), (lim0, lim1) = self._loop.prior_torque, self._loop.limit
            prior = (p0 / lim0, p1 / lim1)
        return observation(self._loop.measurement, kin, force, f_n, ref.f_d, self._force_error_integral,
                           k * self.dt, self.task.config.duration, prior)

    def _info(self, kin: Kinematics, ref: Reference, extra: dict[str, Any]) -> dict[str, Any]:
        """Privileged state for controllers' logs and metrics: the true values, with ``sensed`` holding
        the readings when a scenario acts in the loop."""
        loop = self._loop
        info = step_info(loop.true_measurement, kin, ref, self._scenarios.episode.surface,
                         self._trace.last(_TAU), self.prior.signals() if self.prior else None,
                         loop.measurement if self._scenarios.episode.in_loop else None)
        info.update(extra)
        return info

    def _end_episode(self, info: dict[str, Any], reason: str | None) -> None:
        """Add the episode's metrics, scenario and (``record_trace``) trace to the last ``info``."""
        episode = self._scenarios.episode
        arrays = self._trace.arrays()
        reference = self.reference.head(self._trace.length)  # the rows the metrics need, when held
        metrics = episode_metrics(self.task, arrays, surface=episode.surface, reference=reference)
        metrics.update({"steps": self._steps, "return": self._return + 0.0,
                        "termination": reason or "time_limit", "scenario": episode.name,
                        "scenario_values": dict(episode.values)})
        info["episode_metrics"] = metrics
        info["scenario"] = episode.info()
        if self.record_trace:
            trace = info["trace"] = {k: v.copy() for k, v in arrays.items()}
            trace.update(self._loop.scenario_trace())
        self._done = True


__all__ = ["OBS_DIM", "OBS_SLICES", "PRIOR_SLICE", "TERMINATIONS", "ConstrainedArmEnv", "StepStats"]
