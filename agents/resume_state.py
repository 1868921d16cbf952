"""What a checkpoint needs beyond SB3's files for an exact resume: the envs' mid-episode state and the RNGs.

SB3's model file already holds the policy, the optimisers, the counters, the
last observation and the model's action space (with its RNG); the replay
buffer and the normaliser statistics are their own files. What is missing is
the state of the training envs (mid-episode: the arm, the prior's integrals
and estimates, the scenario's draws, the reference) and of the random streams.
Both are restored here:

* **the envs**, by replay: every training env is wrapped in
  :class:`EpisodeReplay`, which records the env's RNG state (or seed) at each
  reset and the actions since; on resume a fresh env is reset from that state
  and stepped through the same actions, which rebuilds the same state bit for
  bit on the same machine (the env is deterministic given its RNG and the
  actions: ``tests/test_env.py``). At most one episode per env is replayed.
* **the random streams**: Python's ``random``, NumPy's global RNG (SB3's PPO
  shuffles minibatches with it), torch's CPU RNG (action sampling), the JAX key
  of an SBX model (``model.key``), the model's action space (SAC's uniform
  warm-up; SB3's ``load`` reseeds it), and VecNormalize's running return. The
  model is loaded with ``force_reset=False``, so it keeps its last observation.

The state is one pickle per checkpoint (``rl_model_state_<n>_steps.pkl``): like
the replay buffer it is code, not data (see :mod:`agents.run_dir`). A
checkpoint without it (made before this file existed) resumes as before:
exactly for the model, not for the envs and random streams.
"""

from __future__ import annotations

import copy
import pickle
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.atomic import atomic_write_bytes


class EpisodeReplay(gym.Wrapper):
    """Records how the current episode was reached (reset RNG state or seed, then the actions) and
    can rebuild it in a fresh copy of the env (:meth:`replay`)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._record: dict[str, Any] | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        rng_state = None if seed is not None else copy.deepcopy(self.unwrapped.np_random.bit_generator.state)
        self._record = {"seed": seed, "options": copy.deepcopy(options), "rng_state": rng_state, "actions": []}
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        if self._record is not None:
            self._record["actions"].append(np.array(action, copy=True))
        return self.env.step(action)

    @property
    def record(self) -> dict[str, Any] | None:
        """How the current episode was reached (``None`` before the first reset)."""
        return copy.deepcopy(self._record)

    def replay(self, record: dict[str, Any] | None) -> None:
        """Rebuild the episode of ``record`` in this env: the same reset, the same actions."""
        if record is None:
            return
        if record["seed"] is None:
            self.unwrapped.np_random.bit_generator.state = copy.deepcopy(record["rng_state"])
        self.reset(seed=record["seed"], options=record["options"])
        for action in record["actions"]:
            self.step(action)


def replayable(venv: Any) -> bool:
    """True if every env of ``venv`` can be replayed (a DummyVecEnv of :class:`EpisodeReplay` envs)."""
    try:
        _replay_wrappers(venv)
    except ValueError:
        return False
    return True


def _replay_wrappers(venv: Any) -> list[EpisodeReplay]:
    """The :class:`EpisodeReplay` wrapper of each env of a (possibly normalised) DummyVecEnv."""
    inner = venv
    while hasattr(inner, "venv"):
        inner = inner.venv
    envs = getattr(inner, "envs", None)
    if envs is None:
        raise ValueError(f"exact resume needs a DummyVecEnv, got {type(inner).__name__}")
    out = []
    for env in envs:
        e = env
        while not isinstance(e, EpisodeReplay):
            if not hasattr(e, "env"):
                raise ValueError("exact resume needs every training env wrapped in EpisodeReplay "
                                 "(agents.factory.make_training_env does it)")
            e = e.env
        out.append(e)
    return out


@dataclass
class TrainingState:
    """The state of :mod:`agents.resume_state` (module docstring) at one checkpoint."""

    python_rng: Any
    numpy_rng: Any
    torch_rng: Any
    jax_key: Any
    action_space_rng: Any
    vecnormalize_returns: Any
    episodes: list[dict[str, Any] | None]

    @classmethod
    def capture(cls, model: Any) -> TrainingState:
        import torch

        venv = model.get_env()
        vec_normalize = model.get_vec_normalize_env()
        key = getattr(model, "key", None)
        return cls(random.getstate(), np.random.get_state(), torch.get_rng_state(),
                   None if key is None else np.asarray(key),
                   copy.deepcopy(model.action_space.np_random.bit_generator.state),
                   None if vec_normalize is None else np.array(vec_normalize.returns, copy=True),
                   [w.record for w in _replay_wrappers(venv)])

    def restore(self, model: Any) -> None:
        """Replay the envs and set the random streams (after the model, buffer and normaliser are loaded)."""
        import torch

        venv = model.get_env()
        wrappers = _replay_wrappers(venv)
        if len(wrappers) != len(self.episodes):
            raise ValueError(f"the checkpoint has {len(self.episodes)} envs, the run {len(wrappers)}")
        for wrapper, record in zip(wrappers, self.episodes, strict=True):
            wrapper.replay(record)
        vec_normalize = model.get_vec_normalize_env()
        if vec_normalize is not None and self.vecnormalize_returns is not None:
            vec_normalize.returns = np.array(self.vecnormalize_returns, copy=True)
        if self.jax_key is not None:
            import jax.numpy as jnp

            model.key = jnp.asarray(self.jax_key)
        model.action_space.np_random.bit_generator.state = copy.deepcopy(self.action_space_rng)
        random.setstate(self.python_rng)
        np.random.set_state(self.numpy_rng)
        torch.set_rng_state(self.torch_rng)

    def save(self, path: str | Path) -> None:
        atomic_write_bytes(path, pickle.dumps(self))

    @staticmethod
    def load(path: str | Path) -> TrainingState:
        """The state of a checkpoint you made or trust (a pickle); ``ValueError`` if it does not load."""
        try:
            state = pickle.loads(Path(path).read_bytes())
        except Exception as exc:  # a truncated pickle: EOFError, UnpicklingError, …
            raise ValueError(f"{Path(path).name} does not load: {type(exc).__name__}: {exc}") from None
        if not isinstance(state, TrainingState):
            raise ValueError(f"{Path(path).name} holds a {type(state).__name__}, not a TrainingState")
        return state


__all__ = ["EpisodeReplay", "TrainingState", "replayable"]
