"""Gymnasium environment of the 7-joint Franka Panda in constrained motion (PyBullet, 3-D).

## Description
The Panda (``configs/robots/panda.yaml``: Gaz et al. 2019's identified
parameters) with a rigid sphere tool under joint-torque control at
``sim_hz``; the task (``PandaWallPolish``, ``PandaFineMotion``,
``PandaFreeMotion``, :mod:`constrained_envs.panda.tasks`) gives a vertical
plane, a reference (joint rows from inverse kinematics at task construction,
with a posture reference for the redundancy) and a desired normal force. One
:meth:`~PandaEnv.step` holds the action for ``sim_hz / control_hz`` physics steps.

## Action Space
``Box(-1, 1, (7,), float32)``: joint torques as fractions of the task's
``torque_limit``; with a ``prior`` the applied torque at every physics step is
``clip(prior + residual_scale · limit · action, ±limit)`` (action 0 = the prior).

## Observation Space
``float32``: cos q (7), sin q (7), dq / 5 rad/s (7), tool-centre error (3) /
0.1 m, its rate (3) / 0.5 m/s, sensed force on the tool (env-step mean, 3) /
50 N, f_d / 50 N, force error (f_n − f_d) / 50 N, its integral / 10 N s, φ' of the
controllers' plane / 0.01 m (0 without one), phase sin, cos of 2π t/T and t/T;
with a prior its torque / limit (7). 37 floats (44 with a prior).

## Rewards
The planar tasks' reward in the variant the task's ``reward`` names
(:mod:`constrained_envs.tasks.reward`: ``dense`` log kernels on the distance
to the reference, the surface error and the force error, a contact bonus,
effort, collision and a termination penalty; or ``clipped``), from the true
state of the env step; each term in ``info["reward_terms"]``.

## Starting State
The task's start at rest (PandaWallPolish: on the wall 1e-5 m inside, 5 cm
below the reference; PandaFineMotion: on the growth plane, 3 cm below;
PandaFreeMotion: the posture plus a wrong offset). Deterministic.

## Episode End
Truncation after ``duration · control_hz`` steps. Termination
(``info["termination"]``): ``joint_limit`` (a joint left the datasheet limits:
PyBullet does not enforce them under torque control), ``unstable``
(non-finite state or prior torque, or a joint faster than
``max_joint_velocity``), ``collision`` (PandaFineMotion touches the mirror),
``force_limit`` (env-step mean normal force), ``workspace`` (tool farther than
``max_tracking_error`` from the reference). The last ``info`` holds
``episode_metrics`` (:mod:`constrained_envs.metrics`, the planar tasks' columns).

## Arguments
``task``, ``sim_hz`` (1000), ``control_hz`` (100), ``prior`` (a controller
name or object), ``residual_scale`` (0.2 with a prior), ``render_mode``
(``"rgb_array"``), ``render_width`` and ``render_height`` (pixels, as the
planar env's), ``record_trace``, ``info`` (``"full"``, or ``"lean"``: each step's info holds only
``termination`` — what training envs use), and any field of
``configs/tasks/<task>.yaml``. ``scenario`` (default ``None`` = nominal, the env
bit for bit as without it): the planar env's scenarios (a name of
``configs/scenarios/*.yaml``, a path, a dict, a :class:`~constrained_envs.scenarios.Scenario`
or a list for domain randomisation), drawn at every reset with ``np_random``
and applied in n joints (:mod:`constrained_envs.panda.scenario`: model error
on θ̂, a payload at the tool, tool–surface friction, the wrist-force sensor
model, joint-torque disturbances, actuator limits, start offsets; moved
surfaces and compliant contact are a ``ValueError`` naming the field). The
prior and the observation read the sensed state; reward, terminations,
metrics and ``info`` the true one (``info["sensed"]`` the readings);
``info["scenario"]`` (reset and last info) and ``episode_metrics["scenario"]``,
``["scenario_values"]`` report the draw.

## Version History
* v0: initial release; the planar scenarios (the default changes nothing).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from constrained_envs.controllers import resolve_prior
from constrained_envs.env_options import (
    DEFAULT_CONTROL_HZ,
    DEFAULT_RENDER_HEIGHT,
    DEFAULT_RENDER_WIDTH,
    DEFAULT_SIM_HZ,
    check_options,
    episode_steps,
    resolved_residual_scale,
)
from constrained_envs.interfaces import Controller
from constrained_envs.metrics import episode_metrics
from constrained_envs.panda.context import JointMeasurement, JointReference, PandaContext
from constrained_envs.panda.loop import PandaLoop
from constrained_envs.panda.scenario import PandaScenarioSession
from constrained_envs.panda.tasks import PandaTask, make_panda_task
from constrained_envs.scenarios import Scenario
from constrained_envs.scenarios.session import ScenarioViews
from constrained_envs.sim.drawing import draw_caption
from constrained_envs.sim.panda_sim import PandaSimulation
from constrained_envs.tasks.reward import RewardInputs

OBS_BASE = 37


class PandaEnv(ScenarioViews, gym.Env):
    """The 7-joint Franka Panda in constrained motion: the sections of this module's docstring (Description,
    Action Space, Observation Space, Rewards, Starting State, Episode End, Arguments, Version History)."""
    #: ``render_fps`` is the instance's ``control_hz``: one frame per env step, so that Gymnasium's
    #: ``RecordVideo`` plays in real time.
    metadata = {"render_modes": ["rgb_array"], "render_fps": DEFAULT_CONTROL_HZ}

    def __init__(self, task: str | PandaTask = "PandaWallPolish", *, sim_hz: int = DEFAULT_SIM_HZ,
                 control_hz: int = DEFAULT_CONTROL_HZ, prior: str | Controller | None = None,
                 residual_scale: float | None = None, render_mode: str | None = None,
                 render_width: int = DEFAULT_RENDER_WIDTH, render_height: int = DEFAULT_RENDER_HEIGHT,
                 record_trace: bool = False, info: str = "full",
                 scenario: str | dict | Scenario | list | tuple | None = None,
                 **task_overrides: Any) -> None:
        if render_mode == "human":
            raise ValueError("PandaEnv.render_mode must be 'rgb_array' or None, got 'human'")
        self.task = task if isinstance(task, PandaTask) else make_panda_task(task, **task_overrides)
        options = check_options(sim_hz=sim_hz, control_hz=control_hz, residual_scale=residual_scale,
                                render_mode=render_mode, render_width=render_width, render_height=render_height,
                                record_trace=record_trace, info=info)
        self.lean_info = options.info == "lean"
        self.render_size = (options.render_width, options.render_height)
        self.sim_hz, self.control_hz = options.sim_hz, options.control_hz
        self.metadata = {**type(self).metadata, "render_fps": self.control_hz}
        self.substeps = self.sim_hz // self.control_hz
        self.dt = 1.0 / self.sim_hz
        self.render_mode, self.record_trace = options.render_mode, options.record_trace
        self.prior = resolve_prior(prior, self.task.name)
        self.residual_scale = resolved_residual_scale(options.residual_scale, self.prior is not None)
        self.max_steps = episode_steps(self.task.config.duration, self.sim_hz, self.control_hz)
        n = self.task.n
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_BASE + (n if self.prior else 0),), np.float32)
        surface = self.task.surface
        self.sim = PandaSimulation(self.task.description, surface, dt=self.dt, friction=np.array(
            self.task.config.friction), contact_friction=self.task.config.contact.friction)
        self.sim.set_payload_mass(self.task.config.payload_mass)
        n_phys = self.max_steps * self.substeps
        self._scenarios = PandaScenarioSession(scenario, self.task, sim_hz=self.sim_hz, dt=self.dt, n_phys=n_phys)
        table = self.task.reference_table(np.arange(n_phys + 1) * self.dt)
        constraint = self.task.controller_constraint
        self._constraint = constraint
        avoid = surface if surface is not None and not self.task.contact_desired else None
        self._loop = PandaLoop(self.sim, table, dt=self.dt, substeps=self.substeps, limit=self.task.torque_limit,
                               action_scale=self.residual_scale, prior=self.prior,
                               normal=None if surface is None else surface.unit_normal, avoid=avoid,
                               robot_fk=self.task.robot.tool_position, lower=self.task.lower, upper=self.task.upper,
                               rows=n_phys + 1)
        if self.prior is not None:
            try:
                self.prior.reset(self.controller_context())
            except ValueError as exc:
                raise ValueError(f"PandaEnv.prior: {exc}") from None
        self._done = True
        self._steps, self._return, self._force_error_integral = 0, 0.0, 0.0

    # --- what wrappers and controllers may read ------------------------------------------
    @property
    def measurement(self) -> JointMeasurement | None:
        """What the sensors read after the last physics step (what a prior is given)."""
        return self._loop.measurement

    @property
    def physics_step(self) -> int:
        return self._loop.k

    def controller_context(self, dt: float | None = None) -> PandaContext:
        """The context of this episode (the scenario's estimated robot) at period ``dt`` (s)."""
        return self.task.context(self.dt if dt is None else dt, robot=self._scenarios.episode.estimated_robot)

    # --- gymnasium API ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode = self._scenarios.reset(self.np_random, self.sim)
        q0, dq0 = (episode.plan.q0, episode.plan.dq0) if episode.plan is not None else self.task.initial_state()
        self.sim.reset(q0, dq0)
        self._steps, self._return, self._force_error_integral = 0, 0.0, 0.0
        self._done = False
        if self.prior is not None:
            self.prior.reset(self.controller_context())
        m = self._loop.start(episode)
        ref = self._loop.reference(0)
        tool = self.task.robot.tool_kinematics(m.q, m.dq)
        info = self._info(ref)
        info["scenario"] = self.scenario_info()
        return self._observation(m.force, m.normal_force, m, ref, tool), info

    def step(self, action):
        if self._done:
            raise RuntimeError("the episode has ended (or never started): call reset() before step()")
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be {self.task.n} finite numbers, got {action!r:.80}")
        loop = self._loop
        st = loop.run(np.clip(a, -1.0, 1.0))
        steps = max(st.steps, 1)
        f_n = st.normal_force / steps
        self._steps += 1
        if self.prior is not None and st.finite:
            loop.prior_torque = loop.torque_of_prior()
        m, ref = loop.measurement, loop.reference(loop.k)
        tool = self.task.robot.tool_kinematics(m.q, m.dq)
        true = loop.true_measurement
        tool_true = tool if true is m else self.task.robot.tool_kinematics(true.q, true.dq)
        error = float(np.linalg.norm(tool_true[0] - ref.x))
        reason = self.task.termination(st.max_joint_speed, st.collision_steps, f_n, error, st.joint_limit) \
            if st.finite else "unstable"
        surface = self.task.surface
        phi = surface.value_at(tool_true[0]) if surface is not None else None
        terms = self.task.reward_terms(RewardInputs(error, self.task.surface_error(phi), f_n, ref.f_d,
                                                    st.effort / steps, st.collision_steps, self.substeps,
                                                    reason is not None))
        reward = float(sum(terms.values()))
        terminated = reason is not None
        truncated = not terminated and self._steps >= self.max_steps
        if self.lean_info:  # what learners read (the planar env's info="lean")
            info = {"termination": reason}
        else:
            info = self._info(ref)
            info.update({"reward_terms": terms, "termination": reason, "normal_force_step_mean": f_n})
        self._return += reward
        if terminated or truncated:
            self._end_episode(info, reason)
        obs = np.zeros(self.observation_space.shape, np.float32) if reason == "unstable" else \
            self._observation(np.array(st.sensed_force) / steps, st.sensed_normal_force / steps, m, ref, tool)
        return obs, reward, terminated, truncated, info

    def render(self):
        """``rgb_array``: the frame of :meth:`render_frame` at ``render_width × render_height``."""
        if self.render_mode == "rgb_array":
            return self.render_frame(*self.render_size)
        return None

    def render_frame(self, width: int = DEFAULT_RENDER_WIDTH, height: int = DEFAULT_RENDER_HEIGHT,
                     title: str | None = None) -> np.ndarray:
        """RGB image (``height``, ``width``, 3) uint8 of the current state, in any render mode: the arm, the
        wall, the tool and the desired tool point (an orange marker; PyBullet's TinyRenderer, headless) under
        a caption: ``title``, the time (s), on the pressing task the sensed normal force beside the desired
        one (N), and the distance of the true tool centre from the desired point (mm)."""
        loop = self._loop
        true = loop.true_measurement
        if true is None:
            raise RuntimeError("call reset() before rendering")
        ref = loop.reference(loop.k)
        frame = self.sim.render(width, height, target=ref.x)
        error = float(np.linalg.norm(self.task.robot.tool_position(true.q) - ref.x))
        lines = [title] if title else []
        lines.append(f"t = {loop.k * self.dt:5.2f} s")
        if self.task.contact_desired:
            lines.append(f"force {loop.measurement.normal_force:6.1f} N (desired {ref.f_d:5.1f} N)")
        lines.append(f"tool error {error * 1e3:6.1f} mm")
        return draw_caption(frame, lines)

    def close(self) -> None:
        self.sim.close()

    # --- pieces -------------------------------------------------------------------------------
    def _observation(self, force: np.ndarray, f_n: float, m: JointMeasurement, ref: JointReference,
                     tool: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        """The observation of the module docstring; ``tool`` is ``(p, J, J̇ dq)`` at the measurement."""
        k = self._loop.k
        p, J, _ = tool
        if k > 0:
            self._force_error_integral += (f_n - ref.f_d) * self.substeps * self.dt
        phi = 0.0 if self._constraint is None else self._constraint.value_at(p) + self._constraint.offset
        frac = k * self.dt / self.task.config.duration
        parts = [np.cos(m.q), np.sin(m.q), m.dq / 5.0, (p - ref.x) / 0.1, (J @ m.dq - ref.dx) / 0.5,
                 np.asarray(force) / 50.0, [ref.f_d / 50.0, (f_n - ref.f_d) / 50.0, self._force_error_integral / 10.0,
                                            phi / 0.01, math.sin(2 * math.pi * frac), math.cos(2 * math.pi * frac),
                                            frac]]
        if self.prior is not None:
            parts.append(np.where(np.isfinite(self._loop.prior_torque), self._loop.prior_torque, 0.0)
                         / self.task.torque_limit)
        return np.concatenate(parts).astype(np.float32)

    def _info(self, ref: JointReference) -> dict[str, Any]:
        """The true state (``sensed``: the readings, when the scenario acts in the loop)."""
        m = self._loop.true_measurement
        info = {"t": m.t, "q": m.q.copy(), "dq": m.dq.copy(), "q_d": ref.q.copy(), "x_d": ref.x.copy(),
                "normal_force": m.normal_force, "f_d": ref.f_d}
        if self.prior is not None:
            info["controller"] = self.prior.signals()
        if self._scenarios.episode.in_loop:
            s = self._loop.measurement
            info["sensed"] = {"q": s.q.copy(), "dq": s.dq.copy(), "force": s.force.copy(),
                              "normal_force": s.normal_force}
        return info

    def _end_episode(self, info: dict[str, Any], reason: str | None) -> None:
        arrays = self._loop.arrays()
        metrics = episode_metrics(self.task, arrays, reference=self.task.reference_table(arrays["t"]))
        episode = self._scenarios.episode
        metrics.update({"steps": self._steps, "return": self._return + 0.0, "termination": reason or "time_limit",
                        "scenario": episode.name, "scenario_values": dict(episode.values)})
        info["episode_metrics"] = metrics
        info["scenario"] = episode.info()
        if self.record_trace:
            info["trace"] = {k: v.copy() for k, v in arrays.items()}
        self._done = True


__all__ = ["PandaEnv"]
