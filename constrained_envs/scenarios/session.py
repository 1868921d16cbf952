"""An env's scenarios and what the current episode's draw changes (the env holds one session).

:class:`ScenarioSession` is built with the env: it loads the scenarios, runs
the checks that need the task and the episode length, and fixes what the one
simulation is built with (hard or compliant contact, the payload link). At
every reset it chooses a member (domain randomisation), draws and plans the
episode (:func:`~constrained_envs.scenarios.runtime.plan_episode`), applies
the plan to the simulation (contact, surface, payload) and returns the
episode's :class:`EpisodeScenario`, which the env and its physics-step loop
read. A nominal scenario changes nothing: its episodes keep the task's model,
surface, limits and start, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from constrained_envs.model.constraints import Constraint, PlaneConstraint
from constrained_envs.model.params import ArmParams
from constrained_envs.scenarios import load_scenarios
from constrained_envs.scenarios.runtime import EpisodePlan, base_contact, check_start, needs_loop, plan_episode
from constrained_envs.scenarios.spec import Scenario, joint_fields_beyond
from constrained_envs.sim.contact import ContactModel

if TYPE_CHECKING:  # a session is handed the simulation; importing this module loads no simulator
    from constrained_envs.sim.arm_sim import ArmSimulation


@dataclass(frozen=True)
class EpisodeScenario:
    """One episode's scenario as the env uses it.

    ``name`` and ``values`` (the flat drawn values, ``info["scenario"]``);
    ``estimated_arm`` the controllers' model; ``surface`` the true physical
    surface; ``torque_limit`` the applied (clip) limit per joint (N m);
    ``in_loop`` whether the scenario acts inside the physics-step loop
    (sensors, disturbances, actuator, surface, payload change); ``plan`` the
    episode plan (``None`` in the nominal world).
    """

    name: str
    values: dict[str, Any]
    estimated_arm: ArmParams
    surface: Constraint | None
    torque_limit: tuple[float, float]
    in_loop: bool
    plan: EpisodePlan | None

    def info(self) -> dict[str, Any]:
        """``{"name": scenario name, "values": {flat drawn values}}`` (a copy)."""
        return {"name": self.name, "values": dict(self.values)}


def check_sensor_and_joints(scn: Scenario, task_name: str, n_joints: int, n_phys: int, sim_hz: int) -> None:
    """The checks every arm shares (``ValueError`` naming the scenario and field): the force delay fits
    the episode of ``n_phys`` physics steps, the low-pass cutoff is below the Nyquist frequency of
    ``sim_hz``, and no field names a joint the arm of ``n_joints`` joints does not have."""
    beyond = joint_fields_beyond(scn.params, n_joints)
    if beyond:
        raise ValueError(f"scenario {scn.name!r}: {beyond} name joints beyond {task_name}'s {n_joints} joints")
    delay = scn.params.get("sensor.force_delay", 0)
    high = delay[1] if isinstance(delay, tuple) else delay
    if high > n_phys:
        raise ValueError(f"scenario {scn.name!r}: sensor.force_delay ({high} physics steps) is longer than "
                         f"the episode ({n_phys} physics steps)")
    cutoff = scn.params.get("sensor.force_cutoff")
    if cutoff is not None and (cutoff[1] if isinstance(cutoff, tuple) else cutoff) >= sim_hz / 2:
        raise ValueError(f"scenario {scn.name!r}: sensor.force_cutoff must be below the Nyquist "
                         f"frequency {sim_hz / 2} Hz")


def check_for_task(scn: Scenario, task: Any, n_phys: int, sim_hz: int) -> float | None:
    """Task-dependent checks of a scenario (``ValueError`` naming it); its payload position (m) or None."""
    check_sensor_and_joints(scn, task.name, 2, n_phys, sim_hz)
    if scn.has("surface") and "surface.tilt" in scn.params and task.surface is not None \
            and not isinstance(task.surface, PlaneConstraint):
        raise ValueError(f"scenario {scn.name!r}: surface.tilt applies to plane surfaces only, "
                         f"not to {task.name}'s {type(task.surface).__name__}")
    check_start(scn, task)
    if not scn.has("payload"):
        return None
    position = scn.params.get("payload.position", task.arm.l2)
    if position > task.arm.l2:
        raise ValueError(f"scenario {scn.name!r}: payload.position {position} m is beyond link 2 "
                         f"(l2 = {task.arm.l2} m)")
    return float(position)


def model_error_values(error: dict[str, float]) -> dict[str, float]:
    """``{"model_error.<name>": fraction}`` of a model error, sorted by name."""
    return {f"model_error.{k}": float(v) for k, v in sorted(error.items())}


class ScenarioSession:
    """The scenarios of one env (``scenario`` as :func:`~constrained_envs.scenarios.load_scenarios`
    takes it) for ``task`` at physics step ``dt`` (s) with ``n_phys`` physics steps an episode.

    ``contact`` and ``payload_position`` are what the simulation must be built
    with; the members of a list share that simulation, so they must agree on
    hard vs compliant contact and on the payload position (``ValueError``
    otherwise; members without a payload then run with a zero payload mass).
    """

    def __init__(self, scenario: Any, task: Any, *, sim_hz: int, dt: float, n_phys: int) -> None:
        self.task, self.dt, self.n_phys = task, dt, n_phys
        #: Every scenario (one, or the members drawn from at each reset).
        self.scenarios: tuple[Scenario, ...] = load_scenarios(scenario)
        #: The scenario of the current episode (the first member until the first reset).
        self.current = self.scenarios[0]
        task_contact = ContactModel(**task.config.contact)
        if len(self.scenarios) > 1:
            self._contacts = tuple(base_contact(m, task.config.contact) if m.has("contact") else task_contact
                                   for m in self.scenarios)
            if len({c.compliant for c in self._contacts}) > 1:
                raise ValueError("the scenarios of a list must agree on hard vs compliant contact (one "
                                 "simulation): " + ", ".join(f"{m.name}: {'compliant' if c.compliant else 'hard'}"
                                                             for m, c in zip(self.scenarios, self._contacts)))
        elif not self.current.is_nominal:
            self._contacts = (base_contact(self.current, task.config.contact),)
        else:
            self._contacts = (task_contact,)
        positions = {m.name: check_for_task(m, task, n_phys, sim_hz) for m in self.scenarios if not m.is_nominal}
        payload = {p for p in positions.values() if p is not None}
        if len(payload) > 1:
            raise ValueError(f"the scenarios of a list must share one payload.position (m): "
                             f"{ {k: v for k, v in positions.items() if v is not None} }")
        self.contact = self._contacts[0]
        self.payload_position = payload.pop() if payload else None
        #: True when some member acts inside the physics-step loop.
        self.any_in_loop = any(not m.is_nominal and needs_loop(m) for m in self.scenarios)
        self.episode = self._nominal(self.current)

    def _nominal(self, scn: Scenario) -> EpisodeScenario:
        lim = self.task.torque_limit
        return EpisodeScenario(scn.name, model_error_values(self.task.config.model_error), self.task.estimated_arm,
                               self.task.surface, (float(lim[0]), float(lim[1])), False, None)

    def reset(self, rng: np.random.Generator, sim: ArmSimulation) -> EpisodeScenario:
        """Choose this episode's member (a list: uniformly with ``rng``, before its values are
        drawn), draw and apply it to ``sim`` (before ``sim.reset``); the new :attr:`episode`."""
        if len(self.scenarios) > 1:
            i = int(rng.integers(len(self.scenarios)))
            self.current = self.scenarios[i]
            self.episode = self._apply(self.current, self._contacts[i], rng, sim, member=True)
        elif not self.current.is_nominal:
            self.episode = self._apply(self.current, self.contact, rng, sim, member=False)
        return self.episode

    def _apply(self, scn: Scenario, contact: ContactModel, rng: np.random.Generator, sim: ArmSimulation,
               member: bool) -> EpisodeScenario:
        """Draw ``scn`` and apply it to ``sim``; a list ``member`` restores the contact and payload
        that a previous member may have changed where it sets none."""
        task = self.task
        plan = plan_episode(scn, scn.draw(rng), task=task, dt=self.dt, n_phys=self.n_phys, contact=contact, rng=rng)
        if plan.contact is not None:
            sim.set_contact(plan.contact)
        elif member:
            sim.set_contact(contact)
        if plan.surface is not None and plan.surface is not task.surface:
            sim.set_surface(plan.surface)
        elif task.surface is not None:
            sim.set_surface(task.surface)
        if plan.payload_mass is not None:
            sim.set_payload_mass(plan.payload_mass)
        elif member and sim.payload_position is not None:
            sim.set_payload_mass(0.0)
        lim = task.torque_limit * plan.torque_scale
        if plan.contact is not None and plan.contact.compliant and "contact.damping" not in plan.values:
            m_eff = plan.contact.effective_mass or sim.normal_effective_mass(task.initial_state()[0])
            plan.values["contact.damping"] = plan.contact.resolved_damping(m_eff)
        return EpisodeScenario(scn.name, dict(plan.values), task.arm.with_error(plan.model_error), plan.surface,
                               (float(lim[0]), float(lim[1])), not scn.is_nominal and needs_loop(scn), plan)


class ScenarioViews:
    """What an env shows of its scenarios, for an env holding a session (:class:`ScenarioSession` or the
    Panda's) in ``self._scenarios``: the planar and the Panda env share these."""

    _scenarios: Any

    @property
    def scenarios(self) -> tuple[Scenario, ...]:
        """Every scenario of this env (one, or the members drawn from at each reset)."""
        return self._scenarios.scenarios

    @property
    def scenario(self) -> Scenario:
        """The scenario of the current episode (the first member until the first reset)."""
        return self._scenarios.current

    def scenario_info(self) -> dict[str, Any]:
        """``{"name": scenario name, "values": {flat drawn values}}`` of the current episode (a copy)."""
        return self._scenarios.episode.info()


__all__ = ["EpisodeScenario", "ScenarioSession", "ScenarioViews", "check_for_task", "check_sensor_and_joints",
           "model_error_values"]
