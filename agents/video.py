"""Videos of evaluation episodes: baselines and trained agents, alone or side by side on the same episode.

A policy is a :class:`~agents.specs.PolicySpec` (a baseline name or a run
directory, as ``constrained-evaluate`` takes them). Episode ``e`` of seed
``s`` is the one the evaluation ran (``reset(seed=s·1000 + e)``, the same
scenario draw), so a video shows the row of ``episodes.csv`` it is named
after. Baselines run as the env's prior at ``sim_hz`` (action 0); agents act
deterministically on their evaluation env (:func:`agents.loading.make_eval_env`).
The frames and the file are :mod:`constrained_envs.sim.video`'s.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation import episode_seed
from agents.specs import BASELINE, PolicySpec, env_id_of
from constrained_envs.sim.video import DEFAULT_FPS, Player, VideoReport, record_episodes


def _baseline_player(spec: PolicySpec, task: str, scenario: str) -> Player | None:
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from baselines import make_controller

    try:
        controller = make_controller(spec.controller, task=task, gain_set=spec.gain_set)
        env = gym.make(env_id_of(task), prior=controller, residual_scale=0.0, scenario=scenario,
                       disable_env_checker=True)
    except ValueError:  # a controller that cannot serve the task (as the evaluation skips it)
        return None
    zero = np.zeros(env.action_space.shape)
    return Player(env, lambda _obs: zero, spec.label)


def _agent_player(spec: PolicySpec, task: str, scenario: str, stack: ExitStack) -> Player | None:
    from agents.inference import fast_predict
    from agents.loading import load_agent, make_eval_env

    if spec.env_id != env_id_of(task):
        return None
    loaded = load_agent(spec.run_dir)
    env = make_eval_env(loaded, scenario=scenario)
    policy = loaded.policy
    stack.enter_context(fast_predict(policy))

    def act(obs: Any) -> Any:
        return policy.predict(obs, deterministic=True)[0]

    return Player(env, act, spec.label)


def players_for(specs: Sequence[PolicySpec], task: str, scenario: str, stack: ExitStack) -> list[Player]:
    """A player per policy that can run ``task`` (baselines that cannot serve it and agents trained on
    another task are left out); their envs are closed when ``stack`` closes."""
    players = []
    for spec in specs:
        player = _baseline_player(spec, task, scenario) if spec.kind == BASELINE \
            else _agent_player(spec, task, scenario, stack)
        if player is not None:
            stack.callback(player.env.close)
            players.append(player)
    return players


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.@-]+", "-", text).strip("-")


def video_name(labels: Sequence[str], task: str, scenario: str, seed: int, episode: int, suffix: str) -> str:
    """``<Task>_<scenario>_seed<s>_ep<e>_<policy>.<suffix>``; several policies: ``..._side_by_side``."""
    who = _slug(labels[0]) if len(labels) == 1 else "side_by_side"
    return f"{task}_{_slug(scenario)}_seed{seed}_ep{episode}_{who}.{suffix}"


def record_videos(specs: Sequence[PolicySpec], task: str, seed: int, episode: int, out_dir: str | Path, *,
                  scenario: str = "nominal", side_by_side: bool = False, fps: float = DEFAULT_FPS,
                  width: int = 640, height: int = 480, suffix: str = "mp4") -> list[VideoReport]:
    """Videos of episode ``episode`` of seed ``seed`` on ``task`` and ``scenario`` into ``out_dir``: one per
    policy, or one with the policies side by side (left to right, in the order given)."""
    out_dir = Path(out_dir)
    reports = []
    with ExitStack() as stack:
        players = players_for(specs, task, scenario, stack)
        groups = [players] if side_by_side and players else [[p] for p in players]
        for group in groups:
            name = video_name([p.title for p in group], task, scenario, seed, episode, suffix)
            reports.append(record_episodes(group, out_dir / name, seed=episode_seed(seed, episode), fps=fps,
                                           width=width, height=height))
    return reports


#: The controller each task's picture shows: the paper's controller of the task.
TASK_PRIORS = {"WallPolish": "parra_vega_force", "CircleConstraint": "su_stepanenko", "FineMotion": "parra_vega_fine",
               "FreeMotion": "parra_vega_free", "PayloadTracking": "slotine_li",
               "PandaWallPolish": "parra_vega_force", "PandaFineMotion": "parra_vega_fine",
               "PandaFreeMotion": "parra_vega_free"}


def pictured_tasks() -> tuple[str, ...]:
    """The tasks the site pictures: the planar ones, and the Panda's where the ``panda`` extra (pinocchio)
    is installed."""
    import importlib.util

    from agents.specs import known_task_names, task_names

    return known_task_names() if importlib.util.find_spec("pinocchio") is not None else task_names()


def task_gifs(out_dir: str | Path, *, fps: float = 10.0, width: int = 320, height: int = 240) -> list[VideoReport]:
    """One looping GIF per task of :func:`pictured_tasks` (``<Task>.gif``): its prior on the nominal task,
    episode 0 of seed 0 (the pictures of the documentation site and the README)."""
    from agents.specs import parse_policy

    reports = []
    for task in pictured_tasks():
        with ExitStack() as stack:
            (player,) = players_for([parse_policy(TASK_PRIORS[task])], task, "nominal", stack)
            reports.append(record_episodes([player], Path(out_dir) / f"{task}.gif", seed=episode_seed(0, 0),
                                           fps=fps, width=width, height=height))
    return reports


__all__ = ["TASK_PRIORS", "players_for", "record_videos", "task_gifs", "video_name"]
