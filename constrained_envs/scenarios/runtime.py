"""Turning a scenario draw into one episode's plan (what the env applies at reset).

Everything is computed once per reset (disturbance table, the whole episode's
sensor noise, as arrays); the env converts one env step's rows to plain floats
at a time, so its physics-step loop only indexes short lists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from constrained_envs.model.constraints import CircleConstraint, Constraint, PlaneConstraint
from constrained_envs.model.kinematics import tool_position
from constrained_envs.model.params import ERROR_FIELDS
from constrained_envs.scenarios.spec import Scenario
from constrained_envs.sim.contact import ContactModel

#: Default impulse duration (s).
IMPULSE_DURATION = 0.01
START_FIELDS = ("start.q1", "start.q2", "start.dq1", "start.dq2")
#: Points per ranged start offset checked at construction (the ends included).
START_CHECK_POINTS = 33


@dataclass
class EpisodePlan:
    """One episode's perturbations, resolved for the env (all per physics step ``k``)."""

    values: dict[str, Any]
    model_error: dict[str, float]
    contact: ContactModel | None
    surface: Constraint | None
    payload_mass: float | None
    jump_step: int
    jump_mass: float
    torque_scale: float
    disturbance: np.ndarray | None  # (n_phys + 1, joints): torque (N m) during step k → k + 1
    force_noise: np.ndarray | None  # (n_phys + 1, force axes): noise (N) of the reading after step k
    encoder_noise: np.ndarray | None  # (n_phys + 1, joints) rad
    velocity_noise: np.ndarray | None  # (n_phys + 1, joints) rad/s
    bias: tuple[float, ...]  # per force axis (N)
    alpha: float | None  # low-pass gain per physics step, None = no filter
    delay: int
    resolution: float
    q0: np.ndarray  # start joint angles (rad): the task's, with the start section's offsets
    dq0: np.ndarray  # start joint velocities (rad/s)


def _start_step(values: dict[str, Any], prefix: str, duration: float, dt: float,
                default: float = 0.0) -> tuple[int, float]:
    """First physics step at or after the start time ``<prefix>time`` / ``time_fraction``, and that time (s)."""
    if f"{prefix}time_fraction" in values:
        t = values[f"{prefix}time_fraction"] * duration
    else:
        t = values.get(f"{prefix}time", default)
    return int(math.ceil(t / dt - 1e-9)), float(t)


def base_contact(scenario: Scenario, task_contact: dict[str, Any]) -> ContactModel:
    """The contact the simulation is built with: the task's, with the scenario's
    fields at their low ends (fixes hard vs compliant; the draw sets the values)."""
    low = {k.split(".", 1)[1]: (v[0] if isinstance(v, tuple) else v)
           for k, v in scenario.params.items() if k.startswith("contact.")}
    merged = {**task_contact, **low}
    if "stiffness" in low and "damping" not in low:
        merged["damping"] = None
    return ContactModel(**merged)


def true_surface(nominal: Constraint | None, values: dict[str, Any], start_point: np.ndarray) -> Constraint | None:
    """The physical surface after ``surface.offset`` (m) and ``surface.tilt`` (rad)."""
    offset, tilt = values.get("surface.offset", 0.0), values.get("surface.tilt", 0.0)
    if nominal is None or (offset == 0.0 and tilt == 0.0):
        return nominal
    if isinstance(nominal, CircleConstraint):
        if tilt != 0.0:
            raise ValueError("surface.tilt applies to plane surfaces only (the circle task's is a sphere)")
        return CircleConstraint(dependent_joint=nominal.dependent_joint, offset=0.0, radius=nominal.radius - offset)
    if not isinstance(nominal, PlaneConstraint):
        raise ValueError(f"surface perturbations do not support {type(nominal).__name__}")
    n0, n1 = nominal.normal
    c = nominal.distance + offset
    p = np.asarray(start_point, dtype=float)
    pivot = p - (n0 * p[0] + n1 * p[1] - c) * np.array((n0, n1))
    ca, sa = math.cos(tilt), math.sin(tilt)
    m0, m1 = n0 * ca - n1 * sa, n0 * sa + n1 * ca
    return PlaneConstraint(dependent_joint=nominal.dependent_joint, offset=0.0, normal=(m0, m1),
                           distance=m0 * float(pivot[0]) + m1 * float(pivot[1]))


def start_state(task: Any, values: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The episode's start ``(q0, dq0)``: the task's, with the ``start.*`` offsets of ``values``.

    Without a surface both offsets are added. With one, the independent joint
    takes its offsets and the dependent joint is re-solved (Newton from the
    nominal angle) so that φ keeps its nominal start value, and its velocity so
    that ``J_φ dq`` keeps the nominal ``dφ/dt``. ``ValueError`` naming the
    ``start`` field when no such state lies near the nominal one."""
    q0, dq0 = task.initial_state()
    if not any(k in values for k in START_FIELDS):
        return q0, dq0
    dq_off = np.array([values.get("start.q1", 0.0), values.get("start.q2", 0.0)])
    dv_off = np.array([values.get("start.dq1", 0.0), values.get("start.dq2", 0.0)])
    surface, arm = task.surface, task.arm
    if surface is None:
        return q0 + dq_off, dq0 + dv_off
    dep, ind = surface.dependent_joint, surface.independent_joint
    phi0, rate0 = surface.phi(arm, q0), float(surface.J_phi(arm, q0) @ dq0)
    q = q0.copy()
    q[ind] += dq_off[ind]
    for _ in range(50):  # Newton on the dependent joint: φ(q) = φ(q0)
        residual = surface.phi(arm, q) - phi0
        J = surface.J_phi(arm, q)
        if abs(residual) <= 1e-15 or not abs(J[dep]) > 1e-6:
            break
        q[dep] -= residual / J[dep]
    J = surface.J_phi(arm, q)
    solved = (np.isfinite(q).all() and abs(surface.phi(arm, q) - phi0) <= 1e-12 and abs(J[dep]) > 1e-6
              and abs(q[dep] - q0[dep]) < math.pi / 2 and math.sin(q[1]) * math.sin(q0[1]) > 0)
    if not solved:
        raise ValueError(
            f"start.q{ind + 1} = {dq_off[ind]:g} rad puts {task.name}'s start out of reach of its surface: no "
            f"angle of the dependent joint q{dep + 1} near the nominal start keeps the tool on it; use a smaller "
            f"start.q{ind + 1} offset")
    dq = dq0.copy()
    dq[ind] += dv_off[ind]
    dq[dep] = (rate0 - J[ind] * dq[ind]) / J[dep]  # J_φ dq = the nominal dφ/dt
    return q, dq


def check_start(scenario: Scenario, task: Any) -> None:
    """``ValueError`` if a value of the scenario's ``start`` section (range ends and
    :data:`START_CHECK_POINTS` points between them) puts the task's start out of reach."""
    if not scenario.has("start") or task.surface is None:
        return
    ind = task.surface.independent_joint
    key = f"start.q{ind + 1}"
    value = scenario.params.get(key, 0.0)
    points = np.linspace(value[0], value[1], START_CHECK_POINTS) if isinstance(value, tuple) else [value]
    for v in points:
        try:
            start_state(task, {key: float(v)})
        except ValueError as exc:
            raise ValueError(f"scenario {scenario.name!r}: {exc} (the range is {value})"
                             if isinstance(value, tuple) else f"scenario {scenario.name!r}: {exc}") from None


def _model_error(scenario: Scenario, values: dict[str, Any], task: Any) -> dict[str, float]:
    """The episode's model error (replacing or extending the task's); ``values`` get its resolved entries."""
    own = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("model_error.")}
    model_error = dict(own) if scenario.model_error_base == "none" else {**task.config.model_error, **own}
    for name in ERROR_FIELDS:
        values.pop(f"model_error.{name}", None)
    values.update({f"model_error.{k}": float(v) for k, v in sorted(model_error.items())})
    return model_error


def _contact(scenario: Scenario, values: dict[str, Any], contact: ContactModel) -> ContactModel | None:
    """The scenario's contact (the built ``contact`` with the scenario's fields), None without a contact section."""
    if not scenario.has("contact"):
        return None
    fields = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("contact.")}
    return ContactModel(**{"friction": contact.friction, "stiffness": contact.stiffness,
                           "damping": contact.damping if "stiffness" not in fields else None,
                           "effective_mass": contact.effective_mass, **fields})


def payload_plan(scenario: Scenario, values: dict[str, Any], duration: float, dt: float
             ) -> tuple[float | None, int, float]:
    """(payload mass at the start or None, the physics step of its jump or −1, the mass after the jump)."""
    if not scenario.has("payload"):
        return None, -1, 0.0
    if "payload.jump_mass" not in values:
        return float(values.get("payload.mass", 0.0)), -1, 0.0
    jump_step, t = _start_step(values, "payload.jump_", duration, dt)
    values["payload.jump_time"] = t
    return float(values.get("payload.mass", 0.0)), jump_step, float(values["payload.jump_mass"])


def disturbance_table(scenario: Scenario, values: dict[str, Any], duration: float, dt: float, n_phys: int,
                      joints: int = 2) -> np.ndarray | None:
    """Joint torques (N m) per physics step (``n_phys + 1`` rows, ``joints`` columns: ``torque<j>`` at
    joint j) of the step, impulse and sinusoid sections."""
    if not scenario.has("disturbance"):
        return None
    table = np.zeros((n_phys + 1, joints))
    t = np.arange(n_phys + 1) * dt
    for kind in ("step", "impulse", "sinusoid"):
        if not scenario.has(f"disturbance.{kind}"):
            continue
        prefix = f"disturbance.{kind}."
        k0, t0 = _start_step(values, prefix, duration, dt)
        values[prefix + "time"] = t0
        amp = np.array([values.get(f"{prefix}torque{j}", 0.0) for j in range(1, joints + 1)])
        if kind == "sinusoid":
            w, ph = 2 * math.pi * values.get(prefix + "frequency", 0.0), values.get(prefix + "phase", 0.0)
            table[k0:] += amp * np.sin(w * (t[k0:, None] - t0) + ph)
            continue
        dur = values.get(prefix + "duration", IMPULSE_DURATION if kind == "impulse" else None)
        k1 = n_phys + 1 if dur is None else k0 + max(1, int(round(dur / dt)))
        table[k0:k1] += amp
    return table


def plan_episode(scenario: Scenario, values: dict[str, Any], *, task: Any, dt: float, n_phys: int,
                 contact: ContactModel, rng: np.random.Generator) -> EpisodePlan:
    """Resolve one draw ``values`` of ``scenario`` for ``task`` (physics step ``dt`` s, ``n_phys``
    steps) and draw the episode's sensor noise with ``rng``. ``contact`` is the simulation's
    built contact (the kind of contact is fixed)."""
    values = dict(values)
    duration = task.config.duration
    model_error = _model_error(scenario, values, task)
    new_contact = _contact(scenario, values, contact)
    if scenario.has("surface"):
        surface = true_surface(task.surface, values, tool_position(task.arm, task.initial_state()[0]))
    else:
        surface = task.surface
    payload_mass, jump_step, jump_mass = payload_plan(scenario, values, duration, dt)
    disturbance = disturbance_table(scenario, values, duration, dt, n_phys)
    sensor = sensor_plan(values, dt, n_phys, rng, force_axes=2, joints=2)
    q0, dq0 = start_state(task, values)
    return EpisodePlan(
        values=values, model_error=model_error, contact=new_contact, surface=surface,
        payload_mass=payload_mass, jump_step=jump_step, jump_mass=jump_mass,
        torque_scale=float(values.get("actuator.torque_scale", 1.0)), disturbance=disturbance,
        bias=(float(values.get("sensor.force_bias_x", 0.0)), float(values.get("sensor.force_bias_z", 0.0))),
        q0=q0, dq0=dq0, **sensor,
    )


def sensor_plan(values: dict[str, Any], dt: float, n_phys: int, rng: np.random.Generator, *, force_axes: int,
                joints: int) -> dict[str, Any]:
    """The sensor fields of an :class:`EpisodePlan` but the bias: the whole episode's noise tables
    (``n_phys + 1`` rows; ``force_axes`` columns of force noise, ``joints`` of encoder and velocity noise,
    drawn after the ranges, in that order), the low-pass gain, the delay and the resolution."""
    def noise(key: str, width: int) -> np.ndarray | None:
        std = values.get(key, 0.0)
        return rng.normal(0.0, std, (n_phys + 1, width)) if std > 0 else None

    tables = {"force_noise": noise("sensor.force_noise", force_axes),
              "encoder_noise": noise("sensor.encoder_noise", joints),
              "velocity_noise": noise("sensor.velocity_noise", joints)}
    cutoff = values.get("sensor.force_cutoff")
    delay = int(values.get("sensor.force_delay", 0))
    if delay > n_phys:
        raise ValueError(f"sensor.force_delay ({delay} physics steps) is longer than the episode ({n_phys} steps)")
    return {**tables, "alpha": None if cutoff is None else 1.0 - math.exp(-2.0 * math.pi * cutoff * dt),
            "delay": delay, "resolution": float(values.get("sensor.force_resolution", 0.0))}


def needs_loop(scenario: Scenario) -> bool:
    """True when the scenario acts inside the physics-step loop (sensors, disturbances,
    actuator limits, a payload change, a tilted surface): it then acts inside ``PhysicsLoop``."""
    return any(scenario.has(s) for s in ("sensor", "disturbance", "actuator", "surface")) \
        or "payload.jump_mass" in scenario.params
