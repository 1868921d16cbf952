"""What a training run sets beside its zoo entry (:class:`RunOptions`), importable without torch.

:func:`agents.config_resolution.resolve_config` turns a zoo entry and these
options into a :class:`~agents.run_config.RunConfig`; ``constrained-train``
shows their defaults in ``--help`` before anything heavy is imported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

#: Evaluations and checkpoints happen at least this often (env steps) unless a frequency is given.
EVAL_FREQ_CAP, CHECKPOINT_FREQ_CAP = 5000, 10000


@dataclass(frozen=True)
class RunOptions:
    """What a run sets beside its zoo entry; each default below is the harness's only one.

    ``config``: the zoo file (``None``: the packaged ``configs/agents/<algo>.yaml``); ``overrides``:
    ``key=value`` strings (``--set``); ``n_timesteps``, ``n_envs``: ``None`` takes the entry's;
    ``eval_freq``, ``checkpoint_freq`` (env steps): ``None`` takes ``min(EVAL_FREQ_CAP, total)`` and
    ``min(CHECKPOINT_FREQ_CAP, total)``; ``scenario`` (names) sets ``env_kwargs.scenario`` (one name as a
    string, several as a list), ``eval_scenario`` the config's ``eval_scenario``; giving one and the
    entry's own value is a ``ValueError``. ``torch_threads``: ``torch.set_num_threads`` (one
    process per core with one torch thread each is the measured best on 2 cores); ``vec_env``: the VecEnv
    class for ``n_envs > 1``.
    """

    config: str | Path | None = None
    overrides: Sequence[str] = ()
    seed: int = 0
    n_timesteps: int | None = None
    n_envs: int | None = None
    eval_freq: int | None = None
    n_eval_episodes: int = 1
    checkpoint_freq: int | None = None
    torch_threads: int = 1
    vec_env: str = "dummy"
    scenario: Sequence[str] | None = None
    eval_scenario: Sequence[str] | None = None


__all__ = ["CHECKPOINT_FREQ_CAP", "EVAL_FREQ_CAP", "RunOptions"]
