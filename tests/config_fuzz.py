"""Seeded fuzzer of ``gym.make`` configurations (issue 9): generation and classification.

Each case perturbs one to three keys of one task's ``gym.make`` keyword
arguments: a task field (common, task-specific, or a key of ``arm``,
``model_error``, ``contact``, ``dense_reward``, ``clipped_reward``), an env argument (``sim_hz``,
``control_hz``, ``prior``, ``residual_scale``, ``render_mode``,
``record_trace``) or a scenario field (every section, ``start`` included).
Values are valid (drawn inside a plausible range) or invalid (NaN, inf, a
bool, a string, a wrong-length list, a dict where a number goes, ``None``,
huge or negative numbers, unknown keys). The ground truth here is written
from the documentation, independently of the code under test.

``python tests/config_fuzz.py [N]`` builds every case with ``gym.make``, runs
20 steps of the accepted ones and prints the outcome classes of the issue.
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

TASKS = ("WallPolish", "CircleConstraint", "FineMotion", "FreeMotion", "PayloadTracking")
PRIORS = ("pd", "pd_ff", "computed_torque", "slotine_li", "parra_vega_free", "parra_vega_force",
          "parra_vega_fine", "su_stepanenko")


@dataclass(frozen=True)
class Slot:
    """One key a case may set: ``kind`` is real, int, bool, choice, pair, mapping.

    ``low, high``: the range valid values are drawn from; ``positive``: 0 is
    invalid; ``nullable``: ``None`` is valid; ``choices`` for choice and int slots."""

    path: str
    kind: str
    low: float = 0.0
    high: float = 1.0
    positive: bool = False
    nullable: bool = False
    choices: tuple = ()


def _reals(prefix: str, spec: dict[str, tuple]) -> list[Slot]:
    return [Slot(f"{prefix}{k}", "real", *v) for k, v in spec.items()]


COMMON = [
    Slot("duration", "real", 0.05, 2.0, True),
    Slot("torque_limit", "pair", 50.0, 400.0, True),
    Slot("force_limit", "real", 50.0, 400.0, True),
    Slot("max_tracking_error", "real", 0.1, 3.0, True),
    Slot("max_joint_velocity", "real", 5.0, 60.0, True),
    Slot("transient_time", "real", 0.0, 2.0),
    Slot("tool_radius", "real", 0.005, 0.03, True),
    *_reals("arm.", {"l1": (0.8, 1.2, True), "l2": (0.6, 1.0, True), "lc1": (0.2, 0.8), "lc2": (0.2, 0.8),
                     "m1": (1.0, 15.0, True), "m2": (1.0, 10.0, True), "I1": (0.0, 0.5), "I2": (0.0, 0.5),
                     "b1": (0.0, 2.0), "b2": (0.0, 2.0), "g": (0.0, 9.81)}),
    # null removes that parameter's error from the merged model_error
    *[Slot(f"model_error.{k}", "real", -0.5, 0.5, nullable=True) for k in ("m1", "m2", "lc1", "lc2", "I1", "I2",
                                                                           "b1", "b2")],
    Slot("contact.friction", "real", 0.0, 1.0),
    Slot("contact.stiffness", "real", 3e4, 1e5, True, True),
    Slot("reward", "choice", choices=("dense", "clipped")),
    *_reals("dense_reward.", {"position": (0.0, 2.0), "position_scale": (0.0005, 0.05, True),
                              "surface": (0.0, 2.0), "surface_scale": (0.0005, 0.05, True),
                              "force": (0.0, 2.0), "force_scale": (0.1, 5.0, True), "contact": (0.0, 2.0),
                              "effort": (0.0, 0.2), "collision": (0.0, 2.0), "discount": (0.9, 0.999)}),
    *_reals("clipped_reward.", {"position": (0.0, 2.0), "force": (0.0, 2.0), "effort": (0.0, 0.2),
                                "collision": (0.0, 2.0), "position_scale": (0.005, 0.05, True),
                                "force_scale": (0.5, 5.0, True), "clip": (2.0, 20.0, True),
                                "discount": (0.9, 0.999)}),
]
SPECIFIC = {
    "WallPolish": [*_reals("", {"wall_x": (1.1, 1.3), "path_start_z": (-0.4, -0.2), "path_speed": (0.0, 0.3),
                                "start_offset_z": (-0.2, 0.0), "force_mean": (15.0, 30.0, True),
                                "force_amplitude": (0.0, 5.0), "force_frequency": (0.0, 2.0)}),
                   Slot("dependent_joint", "int", choices=(1,)), Slot("elbow", "int", choices=(1,))],
    "CircleConstraint": _reals("", {"q1_start_deg": (-100.0, -80.0), "q2_deg": (70.0, 90.0),
                                    "amplitude_deg": (0.0, 50.0), "frequency": (0.5, 1.5),
                                    "desired_force": (10.0, 40.0, True)}),
    "FineMotion": [*_reals("", {"mirror_x": (1.1, 1.3), "growth_offset": (0.0005, 0.005, True),
                                "path_start_z": (-0.1, 0.1), "path_speed": (0.0, 0.2),
                                "start_offset_z": (-0.1, 0.0)}),
                   Slot("dependent_joint", "int", choices=(1,)), Slot("elbow", "int", choices=(1,)),
                   Slot("terminate_on_collision", "bool")],
    "FreeMotion": [Slot("offset", "pair", -0.5, 0.5), Slot("amplitude", "pair", 0.0, 1.2),
                   Slot("frequency", "pair", 0.2, 2.0), Slot("phase", "pair", -3.0, 3.0),
                   Slot("initial_q", "pair", -1.0, 1.0)],
    "PayloadTracking": [Slot("reference", "choice", choices=("point_to_point", "sum_of_sines", "line")),
                        Slot("q_start_deg", "pair", -20.0, 20.0), Slot("q_goal_deg", "pair", 40.0, 90.0),
                        Slot("move_time", "real", 0.1, 0.5, True), Slot("line_start", "pair", 1.4, 1.5),
                        Slot("line_goal", "pair", 0.5, 0.6)],
}
ENV = [
    Slot("sim_hz", "int", choices=(1000, 2000)),
    Slot("control_hz", "int", choices=(50, 100, 200)),
    Slot("prior", "choice", nullable=True, choices=PRIORS),
    Slot("residual_scale", "real", 0.0, 0.5, nullable=True),
    Slot("scenario", "choice", nullable=True, choices=("stress", "sensor", "nominal", ("friction", "sensor_noise"))),
    Slot("render_mode", "choice", nullable=True, choices=("rgb_array",)),
    Slot("record_trace", "bool"),
]
SCENARIO = [
    *_reals("scenario.model_error.", {"m1": (-0.5, 0.5), "I2": (-0.5, 0.5), "b1": (-0.5, 0.5)}),
    Slot("scenario.payload.mass", "real", 0.0, 2.0),
    Slot("scenario.contact.friction", "real", 0.0, 1.0),
    Slot("scenario.contact.stiffness", "real", 3e4, 1e5, True),
    Slot("scenario.contact.damping", "real", 0.0, 500.0),
    Slot("scenario.surface.offset", "real", -0.005, 0.005),
    *_reals("scenario.sensor.", {"force_noise": (0.0, 1.0), "force_bias_x": (-2.0, 2.0),
                                 "force_cutoff": (20.0, 200.0, True), "force_resolution": (0.0, 0.5),
                                 "encoder_noise": (0.0, 1e-3), "velocity_noise": (0.0, 0.01)}),
    Slot("scenario.sensor.force_delay", "int", choices=(0, 1, 3)),
    *_reals("scenario.disturbance.step.", {"torque1": (-5.0, 5.0), "time": (0.0, 0.05)}),
    *_reals("scenario.disturbance.sinusoid.", {"torque2": (-3.0, 3.0), "frequency": (0.0, 5.0)}),
    Slot("scenario.actuator.torque_scale", "real", 0.5, 1.5, True),
    *_reals("scenario.start.", {"q1": (-0.05, 0.05), "q2": (-0.05, 0.05), "dq1": (-0.3, 0.3),
                                "dq2": (-0.3, 0.3)}),
]
#: Invalid values for a real slot (any real field rejects all of them).
BAD_REALS = (math.nan, math.inf, -math.inf, True, False, "abc", "1.0", [1.0, 2.0, 3.0], {"x": 1.0}, 1e300, -1e6)


@dataclass
class Case:
    """One ``gym.make`` configuration: ``kwargs``, the perturbed ``paths`` and whether it is ``invalid``."""

    index: int
    task: str
    kwargs: dict[str, Any]
    paths: list[str] = field(default_factory=list)
    invalid: bool = False

    @property
    def leaves(self) -> list[str]:
        """The perturbed key names an error should name (the last part of each path)."""
        return [p.rsplit(".", 1)[-1] for p in self.paths]


def _valid(slot: Slot, rng: np.random.Generator) -> Any:
    if slot.path.startswith("scenario.") and slot.kind in ("real", "int") and rng.random() < 0.3:
        if slot.kind == "int":  # a range drawn at reset
            return sorted(int(v) for v in rng.choice(slot.choices, 2))
        return sorted(float(v) for v in rng.uniform(slot.low, slot.high, 2))
    if slot.kind == "real":
        if slot.nullable and rng.random() < 0.2:
            return None
        return float(rng.uniform(slot.low, slot.high))
    if slot.kind in ("int", "choice"):
        if slot.nullable and rng.random() < 0.3:
            return None
        return slot.choices[int(rng.integers(len(slot.choices)))]
    if slot.kind == "bool":
        return bool(rng.random() < 0.5)
    if slot.kind == "pair":
        return [float(v) for v in rng.uniform(slot.low, slot.high, 2)]
    raise AssertionError(slot.kind)


def _invalid(slot: Slot, rng: np.random.Generator) -> Any:
    if slot.path.startswith("scenario."):  # a number or a [low, high] range
        hi = slot.high if slot.kind == "real" else max(slot.choices)
        lo = slot.low if slot.kind == "real" else min(slot.choices)
        bad = [math.nan, math.inf, True, "abc", [lo], [lo, lo, hi], [hi + 1.0, lo] if hi > lo else [1, 0],
               {"x": 1.0}, 1e300, -1e6, [math.nan, hi]]
        if slot.kind == "int":
            bad += [1.5, [0.5, 2]]
        if slot.positive:
            bad += [0.0]
        return bad[int(rng.integers(len(bad)))]
    if slot.path == "scenario":
        bad = ["no_such_scenario", 3, [], {"sensor": 3}, {"sensr": {}}, ["stress", 4], True]
        return bad[int(rng.integers(len(bad)))]
    if slot.kind == "real":
        bad = list(BAD_REALS) + ([0.0, -1.0] if slot.positive else [-1e6]) + ([] if slot.nullable else [None])
    elif slot.kind == "int":
        bad = [1.5, math.nan, True, "1", [1, 2], 10**9, -7, None]
    elif slot.kind == "choice":
        bad = ["nope", 3, True, ["pd"], {"x": 1}] + ([] if slot.nullable else [None])
    elif slot.kind == "bool":
        bad = [1, 0, "yes", [1, 2, 3], 1.0, None]
    else:  # pair
        bad = [[1.0], [1.0, 2.0, 3.0], [math.nan, 1.0], [1.0, math.inf], ["a", "b"], 5.0, {"x": 1.0},
               [True, False], [1e300, 1.0], None]
    return bad[int(rng.integers(len(bad)))]


def _put(kwargs: dict[str, Any], path: str, value: Any) -> bool:
    """Set ``path`` in ``kwargs``; ``False`` (nothing set) when another case key is in the way."""
    node = kwargs
    parts = path.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            return False
    if parts[-1] in node:
        return False
    node[parts[-1]] = value
    return True


def generate(n: int, seed: int = 0) -> list[Case]:
    """``n`` seeded cases; about half perturb with an invalid value or an unknown key."""
    rng = np.random.default_rng(seed)
    cases = []
    for i in range(n):
        task = TASKS[i % len(TASKS)]
        slots = COMMON + SPECIFIC[task] + ENV + SCENARIO
        case = Case(i, task, {})
        for _ in range(int(rng.integers(1, 4))):
            r = rng.random()
            if r < 0.06:  # an unknown key somewhere
                where = ("", "arm.", "dense_reward.", "contact.", "model_error.", "scenario.", "scenario.sensor.",
                         "scenario.start.")[int(rng.integers(8))]
                path = f"{where}bogus_key"
                if _put(case.kwargs, path, 1.0):
                    case.paths.append(path)
                    case.invalid = True
                continue
            slot = slots[int(rng.integers(len(slots)))]
            if slot.path in case.paths:
                continue
            bad = r < 0.5
            value = _invalid(slot, rng) if bad else _valid(slot, rng)
            if not _put(case.kwargs, slot.path, value):
                continue
            if not bad and slot.path == "residual_scale" and value is not None and _put(case.kwargs, "prior", "pd"):
                case.paths.append("prior")
            case.paths.append(slot.path)
            case.invalid |= bad
        cases.append(case)
    return cases


def classify_error(case: Case, exc: BaseException) -> str:
    """The issue's class of a rejection: ``clean`` (a ValueError naming a perturbed key) or the error type."""
    if isinstance(exc, ValueError):
        message = str(exc)
        return "clean" if any(leaf in message for leaf in case.leaves) else "generic ValueError"
    return type(exc).__name__


def run_case(case: Case, steps: int = 20) -> tuple[str, str]:
    """Build, reset and step ``case``; returns ``(class, message)``: ``accepted``, ``accepted-bad``
    (an invalid value accepted, finite results), ``accepted NaN`` or a rejection class."""
    import gymnasium as gym

    import constrained_envs  # noqa: F401

    env = None
    try:
        env = gym.make(f"constrained_envs/{case.task}-v0", **case.kwargs)
        obs, _ = env.reset(seed=case.index)
        rng = np.random.default_rng(case.index)
        finite = bool(np.all(np.isfinite(obs)))
        for _ in range(steps):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-0.3, 0.3, 2).astype(np.float32))
            finite &= bool(np.all(np.isfinite(obs))) and math.isfinite(reward)
            if terminated or truncated:
                break
    except Exception as exc:  # noqa: BLE001 -- classifying every exception is the point
        return classify_error(case, exc), f"{type(exc).__name__}: {exc}"
    finally:
        if env is not None:
            env.close()
    if not finite:
        return "accepted NaN", ""
    return ("accepted-bad" if case.invalid else "accepted"), ""


def main(argv: list[str]) -> int:
    n = int(argv[0]) if argv else 1000
    counts: Counter[str] = Counter()
    examples: dict[str, list[str]] = {}
    for case in generate(n):
        kind, message = run_case(case)
        counts[kind] += 1
        if kind not in ("clean", "accepted") and len(examples.setdefault(kind, [])) < 4:
            examples[kind].append(f"{case.task} {case.kwargs} -> {message[:160]}")
    for kind, count in counts.most_common():
        print(f"{count:5d}  {kind}")
    for kind, lines in examples.items():
        print(f"\n{kind}:")
        for line in lines:
            print("  ", line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
