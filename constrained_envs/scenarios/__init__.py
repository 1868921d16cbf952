"""Scenario perturbations: what differs between the real arm and the controllers' view.

A scenario is applied by :class:`~constrained_envs.env.ConstrainedArmEnv` (and, in n
joints, by :class:`~constrained_envs.panda.env.PandaEnv`: :mod:`constrained_envs.panda.scenario`)
(``scenario=<name | dict | path | Scenario>``) at every ``reset``: each field
holds a number or a ``[low, high]`` range drawn uniformly with the env's
``np_random`` (so ``reset(seed=s)`` gives the same draw). The drawn values are
reported, never given to a controller: ``info["scenario"] = {"name": ...,
"values": {"sensor.force_noise": 0.5, ...}}`` in the reset info and in the last
info of an episode, and ``episode_metrics["scenario"]`` /
``episode_metrics["scenario_values"]`` hold the same.

Sections and fields (SI units; frames: motion plane ``(x, z)``, joints as SPEC §1):

``model_error`` (fractions)
    ``m1, m2, lc1, lc2, I1, I2, b1, b2``: the controllers' estimated model is
    ``true · (1 + e)`` (``ControllerContext.model``); the simulated arm is never
    changed. The section *replaces* the task's ``model_error`` unless it holds
    ``base: task`` (then it extends it, scenario keys win). Applied at reset.
``payload``
    ``mass`` (kg): a point mass on link 2 at ``position`` (m from joint 2 along
    link 2; default ``l2``, the tool centre; a fixed number, because it is a
    joint origin of the URDF), mounted *before* the force sensor (the sensor
    does not read its weight). ``jump_mass`` (kg) from ``jump_time`` (s) or
    ``jump_time_fraction`` (of the task duration) on: the mass is changed
    (``changeDynamics``) before the first physics step at or after that time.
    Controllers are not told (their model is the task's link 2).
``contact``
    ``friction`` μ ∈ [0, 10], ``stiffness`` (N/m, > 0: compliant contact),
    ``damping`` (N s/m, default critical ``2 sqrt(k m_eff)``); unset fields keep
    the task's ``contact``. Set with ``changeDynamics`` at reset.
``surface``
    ``offset`` (m, |·| ≤ 0.2): the physical surface moves along its normal away
    from the robot (wall: ``x_w + offset``; circle: radius ``r − offset``);
    ``tilt`` (rad, planes only): the wall turns (about −y, the sense of q) about
    the point of the offset wall nearest the tool's start. The env's collision
    check, clearance, true normal force and metrics use this true surface; the
    controllers' constraint and the observation's φ keep the nominal one.
``sensor``
    Force reading (per axis, motion-plane frame), in this order: first-order
    low-pass ``force_cutoff`` (Hz; ``y += α (f − y)``, ``α = 1 − exp(−2π f_c dt)``),
    delay ``force_delay`` (physics steps, ≤ the episode's steps), bias
    ``force_bias_x``/``force_bias_z`` (N), Gaussian ``force_noise`` (std, N),
    quantisation ``force_resolution`` (N, round to the nearest multiple). The
    sensed normal force is ``−∇φ·f`` with the *nominal* surface at the sensed q.
    ``encoder_noise`` (rad, std) on q; ``velocity_noise`` (rad/s, std, default 0:
    dq is the simulator's joint velocity, i.e. a clean tachometer) on dq. The
    noise of the whole episode is drawn at reset, after the ranges.
``disturbance`` (joint torques, N m, added to the applied torque inside the
physics loop, after the clip; not seen by controllers, not counted as control
effort; ``info["trace"]["tau_disturbance"]`` with ``record_trace``)
    ``step``: ``torque1, torque2`` (``torque<j>`` at joint j, up to the Panda's 7;
    an arm rejects the joints it does not have) from ``time``/``time_fraction`` for
    ``duration`` (default: to the end); ``impulse``: the same with ``duration``
    default 0.01 s; ``sinusoid``: ``torque1, torque2`` amplitudes,
    ``frequency`` (Hz), ``phase`` (rad) from ``time`` (default 0):
    ``τ_d = A sin(2π f (t − t0) + phase)``. The three add up.
``actuator``
    ``torque_scale`` (> 0): the applied torque is clipped at
    ``torque_scale · torque_limit`` (weaker actuators for < 1); the action
    scaling, the reward's effort term and the controllers' ``torque_limit`` stay
    nominal; ``saturated`` is judged against the scaled limit.
``start`` (the start state, at every reset)
    ``q1, q2`` (rad) are added to the task's start joint angles, ``dq1, dq2``
    (rad/s) to its start joint velocities (``q<j>``, ``dq<j>`` up to joint 7 on the
    Panda). On a task with a surface
    (WallPolish, CircleConstraint, FineMotion) the offset of the independent
    joint is applied and the dependent joint (``constraint.dependent_joint``,
    q2 in all three) is re-solved so that the tool keeps the nominal start's
    surface value φ (pressing tasks stay 1e-5 m inside the surface, FineMotion
    keeps its clearance): an offset given for the dependent joint has no effect.
    The velocity offset is applied to the independent joint and the dependent
    joint's velocity keeps ``dφ/dt = J_φ dq`` at its nominal value. FreeMotion and
    PayloadTracking take both offsets as given. A range that puts the start out
    of reach of the surface is a ``ValueError`` at construction (its ends and
    points between them are checked) or at the reset that draws it.

What controllers and policies see: the :class:`~constrained_envs.interfaces.Measurement`
passed to a prior (and ``env.measurement``) and the observation are built from
the *sensed* q, dq and force; ``ControllerContext`` holds the estimated model and
the nominal constraint. The trace, ``episode_metrics``, the reward, the
terminations and ``info`` (``q``, ``force``, ``normal_force``, ``clearance``…)
use the *true* state. With a scenario, ``info["sensed"]`` holds the sensed
``q, dq, force, normal_force`` for logs.

Files: ``configs/scenarios/<suite>.yaml`` (package data, read with
:mod:`constrained_envs.config_files`) holds ``description`` and
``scenarios: {name: body}``; a body is nested sections as above plus optional
``include: [other, ...]`` (named scenarios, merged in order, then the body's own
keys override, section by section and key by key). The file stem is the suite
name; :func:`suite_members` lists its scenarios, :func:`scenario_names` all of
them. Unknown names, sections or fields, values outside their range (every
field has one: :data:`FIELDS`), delays longer than the episode, a YAML file
that is missing or not valid YAML: ``ValueError`` naming the field or the file.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

from constrained_envs.config_files import packaged_names, packaged_path, read_mapping
from constrained_envs.scenarios.spec import FIELDS, SECTIONS, Field, Scenario, ScenarioBody


def _suite_members(doc: dict[str, Any], label: str) -> dict[str, dict]:
    """The ``scenarios`` mapping of a suite file (``description`` and ``scenarios`` only)."""
    unknown = sorted(set(doc) - {"description", "scenarios"})
    if unknown:
        raise ValueError(f"{label}: unknown top-level key(s) {unknown}; a suite file holds description and scenarios")
    if not isinstance(doc.get("description"), str) or not doc["description"]:
        raise ValueError(f"{label}: description must be a non-empty string, got {doc.get('description')!r}")
    members = doc.get("scenarios")
    if not isinstance(members, Mapping) or not members:
        raise ValueError(f"{label}: expected a non-empty 'scenarios:' mapping of name -> body")
    out = {}
    for name, body in members.items():
        if not isinstance(name, str) or not name or not (body is None or isinstance(body, Mapping)):
            raise ValueError(f"{label}: scenario {name!r} must be a name mapped to a body (a mapping), got {body!r}")
        out[name] = dict(body or {})
    return out


@cache
def _registry() -> tuple[dict[str, tuple[str, dict]], dict[str, tuple[str, ...]]]:
    """(name -> (suite, body), suite -> member names) from the packaged ``configs/scenarios/*.yaml``."""
    scenarios: dict[str, tuple[str, dict]] = {}
    suites: dict[str, tuple[str, ...]] = {}
    for suite in packaged_names("scenarios"):
        label = f"configs/scenarios/{suite}.yaml"
        members = _suite_members(read_mapping(packaged_path("scenarios", suite), label), label)
        for name, body in members.items():
            if name in scenarios:
                raise ValueError(f"{label}: scenario {name!r} is also defined in suite {scenarios[name][0]!r}")
            scenarios[name] = (suite, body)
        suites[suite] = tuple(members)
    return scenarios, suites


def scenario_names() -> tuple[str, ...]:
    """Every named scenario of the packaged ``configs/scenarios/*.yaml`` (suite order, then file order)."""
    return tuple(_registry()[0])


def suite_names() -> tuple[str, ...]:
    """The suites (file stems of ``configs/scenarios/*.yaml``)."""
    return tuple(_registry()[1])


def suite_members(suite: str) -> tuple[str, ...]:
    """The scenario names of ``suite`` (``ValueError`` for an unknown suite)."""
    suites = _registry()[1]
    if suite not in suites:
        raise ValueError(f"unknown scenario suite {suite!r}; known: {list(suites)}")
    return suites[suite]


def _merge(base: dict, over: Mapping) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _resolve(name: str, body: Mapping[str, Any], stack: tuple[str, ...]) -> dict:
    """``body`` with its ``include`` list merged in (recursively)."""
    if name in stack:
        raise ValueError(f"scenario include cycle: {' -> '.join((*stack, name))}")
    body = dict(body)
    include = body.pop("include", None) or []
    if isinstance(include, str):
        include = [include]
    if not isinstance(include, (list, tuple)) or not all(isinstance(i, str) for i in include):
        raise ValueError(f"scenario {name!r}: include must be a scenario name or a list of them, got {include!r}")
    merged: dict = {}
    known = _registry()[0]
    for other in include:
        if other not in known:
            raise ValueError(f"scenario {name!r} includes unknown scenario {other!r}; known: {list(known)}")
        merged = _merge(merged, _resolve(other, known[other][1], (*stack, name)))
    merged.pop("description", None)
    return _merge(merged, body)


def load_scenario(scenario: str | Path | Mapping[str, Any] | Scenario | None) -> Scenario:
    """A :class:`Scenario` from a name of :func:`scenario_names`, a YAML path, a dict or itself.

    ``None`` is ``nominal``. A dict may hold ``name`` (default ``"custom"``),
    ``description``, ``include`` and the sections. A YAML path may be a suite
    file with one scenario or a single scenario body (named after the file).
    A suite name with several members is a ``ValueError`` listing them.
    """
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        name = str(scenario.get("name", "custom"))
        return Scenario.from_dict(name, _resolve(name, scenario, ()))
    if not isinstance(scenario, (str, Path)):
        raise ValueError(f"scenario must be a name, a path, a dict or a Scenario, got {type(scenario).__name__}")
    known, suites = _registry()
    text = str(scenario)
    if text in known:
        suite, body = known[text]
        return Scenario.from_dict(text, _resolve(text, body, ()))
    if text in suites:
        raise ValueError(f"{text!r} is a scenario suite, not a scenario: its members are {list(suites[text])}")
    path = Path(text)
    if path.suffix in (".yaml", ".yml"):
        doc = read_mapping(path)
        if "scenarios" not in doc:
            return Scenario.from_dict(path.stem, _resolve(path.stem, doc, ()))
        members = _suite_members(doc, str(path))
        if len(members) != 1:
            raise ValueError(f"{path} holds the scenarios {list(members)}: load one of them by name")
        (name, body), = members.items()
        return Scenario.from_dict(name, _resolve(name, body, ()))
    raise ValueError(f"unknown scenario {text!r}; known scenarios: {list(known)}; suites: {list(suites)}")


__all__ = ["FIELDS", "SECTIONS", "Field", "Scenario", "ScenarioBody", "load_scenario", "load_scenarios",
           "scenario_names", "suite_members", "suite_names"]


def load_scenarios(scenario: Any) -> tuple[Scenario, ...]:
    """The env's scenarios (``scenario=`` of :class:`ConstrainedArmEnv`): one for a single scenario,
    the members of a suite name, or the expanded entries of a list (``ValueError`` for unknown names)."""
    def expand(item: Any) -> list[Scenario]:
        if isinstance(item, str) and item not in scenario_names() and item in suite_names():
            return [load_scenario(m) for m in suite_members(item)]
        return [load_scenario(item)]

    if isinstance(scenario, (list, tuple)):
        if not scenario:
            raise ValueError("scenario list is empty")
        members = [m for item in scenario for m in expand(item)]
    else:
        members = expand(scenario)
    return tuple(members)
