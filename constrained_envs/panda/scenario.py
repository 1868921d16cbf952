"""The scenarios of ``configs/scenarios/*.yaml`` on the Panda tasks: the planar arm's fields in n joints.

:class:`PandaScenarioSession` is the Panda's counterpart of
:class:`~constrained_envs.scenarios.session.ScenarioSession`: the same
scenarios (:func:`~constrained_envs.scenarios.load_scenarios`), the same draw
(:meth:`Scenario.draw` with the env's ``np_random``), the same episode pieces
(:mod:`constrained_envs.scenarios.runtime`: payload, disturbance table, sensor
plan) and the same checks (:func:`check_sensor_and_joints`). What each section
means on a 7-joint arm (base frame, SI units):

``model_error``
    The planar arm's per-link pairs stand for one fraction of every body and
    joint: ``m1, m2`` the masses, ``lc1, lc2`` the centres of mass (in the joint
    frames), ``I1, I2`` the inertia tensors about the centres, ``b1, b2`` the
    viscous frictions (:func:`~constrained_envs.robots.pinocchio_robot.scaled_theta`
    gives the controllers' θ̂). Both fields of a pair must be given alike (the
    same number or the same range; the first one's draw applies and is
    reported for both): a ``ValueError`` otherwise. The section replaces the
    task's ``model_error`` (``{bodies, friction}`` = mass and inertia by
    ``bodies``, friction by ``friction``) unless ``base: task``.
``payload``
    ``mass`` (kg) at the tool centre replaces the task's ``payload_mass``;
    ``jump_mass`` from ``jump_time`` / ``jump_time_fraction``; the wrist
    sensor's weight compensation counts it (it reads the contact force, as
    the planar sensor does not read its payload). ``position`` is the planar
    arm's distance along link 2: a ``ValueError`` on the Panda.
``contact``
    ``friction``: the Coulomb μ of tool on surface. ``stiffness`` and
    ``damping``: a ``ValueError`` (the Panda's contact is hard).
``surface``
    A ``ValueError``: the Panda's wall is built once at construction.
``sensor``
    The planar sensor model on the 3-axis wrist force (base frame): low-pass,
    delay, bias ``force_bias_x`` / ``force_bias_z`` on base x / z, noise,
    quantisation per axis; ``encoder_noise`` / ``velocity_noise`` on all joints.
``disturbance``
    ``torque<j>`` (N m) at joint j (j = 1…7), added after the clip.
``actuator``, ``start``
    As on the planar arm (``start.q<j>``, ``start.dq<j>``, j = 1…7); on a plane
    task the dependent joint (the task's ``dependent_joint``) is re-solved so
    that the tool keeps the start's φ, and its velocity the start's dφ/dt.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from constrained_envs.panda.scenario_fields import ERROR_PAIRS, check_panda_fields
from constrained_envs.robots.pinocchio_robot import PinocchioRobot, scaled_theta
from constrained_envs.scenarios import load_scenarios
from constrained_envs.scenarios.runtime import EpisodePlan, disturbance_table, needs_loop, payload_plan, sensor_plan
from constrained_envs.scenarios.session import check_sensor_and_joints
from constrained_envs.scenarios.spec import Scenario

if TYPE_CHECKING:  # a session is handed the simulation; importing this module loads no simulator
    from constrained_envs.sim.panda_sim import PandaSimulation

@dataclass(frozen=True)
class PandaEpisode:
    """One Panda episode's scenario: ``name`` and the drawn ``values`` (``info["scenario"]``), the
    controllers' ``estimated_robot``, the applied (clip) ``torque_limit`` (n,, N m), ``in_loop``
    whether it acts in the physics-step loop, ``plan`` (``None`` in the nominal world)."""

    name: str
    values: dict[str, Any]
    estimated_robot: PinocchioRobot
    torque_limit: np.ndarray
    in_loop: bool
    plan: EpisodePlan | None

    def info(self) -> dict[str, Any]:
        return {"name": self.name, "values": dict(self.values)}


def check_panda_scenario(scn: Scenario, task: Any, n_phys: int, sim_hz: int) -> None:
    """``ValueError`` naming the scenario and the field when ``scn`` cannot apply to the Panda ``task``."""
    check_panda_fields(scn, task.name)
    check_sensor_and_joints(scn, task.name, task.n, n_phys, sim_hz)
    starts = {k: v for k, v in scn.params.items() if k.startswith("start.")}
    for end in (0, 1):  # the ends of the ranges (each field's low ends together, then its high ends)
        try:
            start_state(task, {k: (v[end] if isinstance(v, tuple) else v) for k, v in starts.items()})
        except ValueError as exc:
            raise ValueError(f"scenario {scn.name!r}: {exc}") from None


def model_error(scn: Scenario, values: dict[str, Any], task: Any) -> dict[str, float]:
    """The episode's error by kind (the task's replaced or extended); ``values`` report it for both fields."""
    own = {kind: float(values[f"model_error.{a}"]) for kind, (a, _) in ERROR_PAIRS.items()
           if f"model_error.{a}" in values}
    error = {**({"mass": 0.0, "com": 0.0, "inertia": 0.0, "friction": 0.0} if scn.model_error_base == "none"
                else task.model_error), **own}
    for kind, pair in ERROR_PAIRS.items():
        values.update({f"model_error.{f}": error[kind] for f in pair})
    return error


def start_state(task: Any, values: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The task's start with the ``start.q<j>`` / ``start.dq<j>`` offsets; on a plane task the dependent
    joint re-solved (Newton) to keep φ and its velocity to keep dφ/dt (``ValueError`` naming the field)."""
    q0, dq0 = task.initial_state()
    dq_off = np.array([values.get(f"start.q{j}", 0.0) for j in range(1, task.n + 1)])
    dv_off = np.array([values.get(f"start.dq{j}", 0.0) for j in range(1, task.n + 1)])
    if not (dq_off.any() or dv_off.any()):
        return q0, dq0
    plane, robot = task.surface, task.robot
    if plane is None:
        return q0 + dq_off, dq0 + dv_off
    dep = plane.dependent_joint
    phi0, rate0 = plane.value_at(robot.tool_position(q0)), float(plane.J_phi(robot, q0) @ dq0)
    q = q0 + dq_off
    q[dep] = q0[dep]
    for _ in range(50):
        residual = plane.value_at(robot.tool_position(q)) - phi0
        J = plane.J_phi(robot, q)
        if abs(residual) <= 1e-13 or not abs(J[dep]) > 1e-6:
            break
        q[dep] -= residual / J[dep]
    J = plane.J_phi(robot, q)
    if not (np.all(np.isfinite(q)) and abs(plane.value_at(robot.tool_position(q)) - phi0) <= 1e-12
            and abs(J[dep]) > 1e-6 and abs(q[dep] - q0[dep]) < np.pi / 2):
        raise ValueError(f"start offsets {dict((k, v) for k, v in values.items() if k.startswith('start.'))} put "
                         f"{task.name}'s start out of reach of its plane (joint {dep + 1} cannot keep φ)")
    dq = dq0 + dv_off
    dq[dep] = 0.0
    dq[dep] = (rate0 - J @ dq) / J[dep]
    return q, dq


class PandaScenarioSession:
    """The scenarios of one Panda env (``scenario`` as :func:`load_scenarios` takes it) for ``task`` with
    ``n_phys`` physics steps of ``dt`` (s) an episode (module docstring; checks at construction)."""

    def __init__(self, scenario: Any, task: Any, *, sim_hz: int, dt: float, n_phys: int) -> None:
        self.task, self.dt, self.n_phys = task, dt, n_phys
        self.scenarios: tuple[Scenario, ...] = load_scenarios(scenario)
        self.current = self.scenarios[0]
        for scn in self.scenarios:
            if not scn.is_nominal:
                check_panda_scenario(scn, task, n_phys, sim_hz)
        self.any_in_loop = any(not m.is_nominal and needs_loop(m) for m in self.scenarios)
        self.episode = PandaEpisode(self.current.name, {}, task.estimated_robot, task.torque_limit.copy(), False,
                                    None)

    def reset(self, rng: np.random.Generator, sim: PandaSimulation) -> PandaEpisode:
        """Choose this episode's member (a list: uniformly with ``rng``), draw it and apply it to ``sim``
        (before ``sim.reset``); the new :attr:`episode`. A nominal scenario changes nothing."""
        member = len(self.scenarios) > 1
        if member:
            self.current = self.scenarios[int(rng.integers(len(self.scenarios)))]
        scn = self.current
        if scn.is_nominal and not member:
            return self.episode
        task = self.task
        values = scn.draw(rng) if not scn.is_nominal else {}
        error = model_error(scn, values, task) if not scn.is_nominal else task.model_error
        duration = task.config.duration
        payload_mass, jump_step, jump_mass = payload_plan(scn, values, duration, self.dt)
        n = task.n
        q0, dq0 = start_state(task, values)
        plan = EpisodePlan(
            values=values, model_error=error, contact=None, surface=None, payload_mass=payload_mass,
            jump_step=jump_step, jump_mass=jump_mass, torque_scale=float(values.get("actuator.torque_scale", 1.0)),
            disturbance=disturbance_table(scn, values, duration, self.dt, self.n_phys, joints=n),
            bias=(float(values.get("sensor.force_bias_x", 0.0)), 0.0, float(values.get("sensor.force_bias_z", 0.0))),
            q0=q0, dq0=dq0, **sensor_plan(values, self.dt, self.n_phys, rng, force_axes=3, joints=n))
        sim.set_contact_friction(values.get("contact.friction", task.config.contact.friction))
        sim.set_payload_mass(task.config.payload_mass if payload_mass is None else payload_mass)
        robot = task.estimated_robot if error == task.model_error else \
            task.robot.with_theta(scaled_theta(task.robot.theta(), **error))
        self.episode = PandaEpisode(scn.name, dict(values), robot, task.torque_limit * plan.torque_scale,
                                    not scn.is_nominal and needs_loop(scn), plan)
        return self.episode


__all__ = ["PandaEpisode", "PandaScenarioSession", "check_panda_scenario",
           "model_error", "start_state"]
