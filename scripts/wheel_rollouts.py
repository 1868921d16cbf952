"""Record seeded rollouts of every environment, or compare two recordings bit for bit.

    python scripts/wheel_rollouts.py record OUT.npz
    python scripts/wheel_rollouts.py compare A.npz B.npz

Used by ``scripts/check_wheel.sh`` to show that an installed wheel behaves
exactly like the editable clone: it imports only the installed packages
(``constrained_envs``, ``baselines``; no torch), so run it from a directory
outside the repository. Per env ID it records one full episode each of
``plain`` (seeded random actions), ``prior`` (the task's residual prior of
``configs/agents/residual_sac.yaml``, residual 0.2), and with that prior
``scenario`` (the packaged ``stress`` scenario), ``ranges`` (a dict scenario
with ranges drawn at reset) and ``domain`` (two episodes drawing from the
``sensor`` and ``model_error`` suites): every observation, reward and flag, the episode
metrics and the drawn scenario values. It also records what the packaged
configs resolve to: the scenario and suite names, every task's configuration
and every controller's gains per task. ``compare`` exits 1 naming the first
difference.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from typing import Any

import gymnasium as gym
import numpy as np

import constrained_envs
from baselines import controller_names, make_controller
from constrained_envs.scenarios import scenario_names, suite_names
from constrained_envs.sim import ContactModel
from constrained_envs.tasks import TASK_NAMES, make_task

#: The prior of each task (as in configs/agents/residual_sac.yaml).
PRIORS = {"WallPolish": "parra_vega_force", "FineMotion": "parra_vega_fine", "CircleConstraint": "su_stepanenko",
          "FreeMotion": "parra_vega_free", "PayloadTracking": "slotine_li"}
RANGES = {"sensor": {"force_noise": [0.1, 0.5], "encoder_noise": [0.0, 1.0e-4]},
          "payload": {"mass": [0.0, 1.0]},
          "disturbance": {"step": {"torque1": [-2.0, 2.0], "time": 0.1}}}
#: Variant name -> (gym.make keyword arguments, episode seeds).
VARIANTS = {
    "plain": ({}, (0,)),
    "prior": ({"prior": None, "residual_scale": 0.2}, (0,)),
    "scenario": ({"scenario": "stress", "prior": None}, (0,)),
    "ranges": ({"scenario": RANGES, "prior": None}, (1,)),
    "domain": ({"scenario": ["sensor", "model_error"], "prior": None}, (2, 3)),
}


def _canonical(value: Any) -> Any:
    """JSON-able value with every number as ``float.hex`` (exact), mappings sorted."""
    if hasattr(value, "model_dump"):
        value = value.model_dump()
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_canonical(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value).hex()
    return repr(value)


def _rollout(env_id: str, kwargs: dict, seed: int) -> dict[str, Any]:
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(1000 + seed)
    obs, info = env.reset(seed=seed)
    observations, rewards, flags = [obs], [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-0.5, 0.5, 2).astype(np.float32))
        observations.append(obs)
        rewards.append(reward)
        flags.append((terminated, truncated))
        done = terminated or truncated
    env.close()
    meta = {"termination": info["termination"], "metrics": _canonical(info["episode_metrics"]),
            "scenario": _canonical(info["scenario"])}
    return {"obs": np.array(observations), "reward": np.array(rewards), "flags": np.array(flags),
            "meta": np.array(json.dumps(meta, sort_keys=True))}


def _configs() -> dict[str, Any]:
    gains = {}
    for name in controller_names():
        for task in TASK_NAMES:
            gains[f"{name}/{task}"] = _canonical(make_controller(name, task=task).gains)
    tasks = {}
    for name in TASK_NAMES:
        config = make_task(name).config
        tasks[name] = {**_canonical(config), "contact": _canonical(ContactModel(**config.contact))}
    return {"scenarios": list(scenario_names()), "suites": list(suite_names()), "tasks": tasks, "gains": gains}


def record(path: str) -> None:
    """Every rollout of :data:`VARIANTS` on every env ID, and the resolved configs, into ``path`` (npz)."""
    arrays: dict[str, np.ndarray] = {"configs": np.array(json.dumps(_configs(), sort_keys=True))}
    for env_id, task in zip(constrained_envs.ENV_IDS, TASK_NAMES):
        for variant, (kwargs, seeds) in VARIANTS.items():
            kw = {k: (PRIORS[task] if k == "prior" else v) for k, v in kwargs.items()}
            for seed in seeds:
                for key, value in _rollout(env_id, kw, seed).items():
                    arrays[f"{task}/{variant}/{seed}/{key}"] = value
    np.savez(path, **arrays)
    print(f"recorded {len(arrays)} arrays to {path}")


def first_difference(a_path: str, b_path: str) -> str | None:
    """The first array (in sorted name order) that differs between two recordings, or ``None``."""
    with np.load(a_path) as a, np.load(b_path) as b:
        names = sorted(set(a.files) | set(b.files))
        for name in names:
            if name not in a.files or name not in b.files:
                return f"{name}: only in {b_path if name in b.files else a_path}"
            x, y = a[name], b[name]
            if x.dtype.kind == "U" and y.dtype.kind == "U":  # JSON text
                sx, sy = str(x), str(y)
                if sx != sy:
                    k = next((i for i, (cx, cy) in enumerate(zip(sx, sy)) if cx != cy), min(len(sx), len(sy)))
                    return f"{name}: at character {k}: ...{sx[max(0, k - 80):k + 40]} vs ...{sy[max(0, k - 80):k + 40]}"
                continue
            if x.dtype != y.dtype or x.shape != y.shape:
                return f"{name}: dtype/shape {x.dtype}{x.shape} vs {y.dtype}{y.shape}"
            if x.tobytes() != y.tobytes():
                k = int(np.flatnonzero(x.reshape(-1).view(np.uint8) != y.reshape(-1).view(np.uint8))[0]) \
                    // x.dtype.itemsize
                index = tuple(int(i) for i in np.unravel_index(k, x.shape))
                return f"{name}: first differing element {index}: {x.flat[k]!r} vs {y.flat[k]!r}"
    return None


def main(argv: list[str]) -> int:
    if len(argv) == 2 and argv[0] == "record":
        record(argv[1])
        return 0
    if len(argv) == 3 and argv[0] == "compare":
        diff = first_difference(argv[1], argv[2])
        if diff is not None:
            print(f"rollouts differ: {diff}", file=sys.stderr)
            return 1
        with np.load(argv[1]) as a:
            print(f"identical: {len(a.files)} arrays")
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
