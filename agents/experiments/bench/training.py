"""Training throughput of each training configuration beside the one it replaced, in the same rounds.

Each :class:`TrainingSetup` is a project config (``configs/agents/<algo>.yaml``)
with overrides, trained on WallPolish with the project's own factories
(:func:`agents.factory.make_training_env`, :func:`agents.factory.make_model`;
one process, torch and JAX on one thread). The figure is env steps per CPU
second of this process (``time.process_time``: every thread of the process
counts) over a timed ``learn`` of whole rollouts, after an untimed warm-up that
covers SAC's ``learning_starts``, JAX's compilation and the first updates, so
it is the steady state of a long run. ``speedup_vs_today`` is the median over
rounds of the setup's rate over its ``baseline``'s, both measured in the same
round: the defaults before issue 19 (SB3 SAC at UTD 1 with one env; PPO with one
env, ``n_steps`` 2048, minibatch 64; both with the full ``info``). Targets
(reported, never asserted): PPO ≥ :data:`PPO_TARGET` ×, SAC ≥ :data:`SAC_TARGET` ×.

Beside them: the ``VecEnv`` alone (random actions, 32 envs) with the full and
the lean ``info``, and ``predict`` per call (plain and inside
:func:`agents.inference.fast_predict`) for SB3's SAC and PPO and SBX's SAC.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from agents.experiments.bench.rows import Row

BENCH_ENV, BENCH_TASK = "constrained_envs/WallPolish-v0", "WallPolish"
PPO_TARGET, SAC_TARGET = 4.0, 7.0
#: The configs' total, overridden by a multiple of every setup's rollout (1, 64, 2048, 4096 env steps): no
#: rounding note; the timed segments are far shorter, and every learning rate here is constant.
BENCH_TOTAL = 2**20
#: PPO as it was before issue 19 (the config's other values are unchanged).
TODAY_PPO = ("n_envs=1", "n_steps=2048", "batch_size=64")
#: SAC as it was: one env, one gradient step per env step.
TODAY_SAC = ("n_envs=1", "train_freq=1", "gradient_steps=1")


@dataclass(frozen=True)
class TrainingSetup:
    """A config to time: ``algo``'s packaged entry for WallPolish with ``overrides`` (``--set`` syntax),
    ``timed_steps`` env steps timed (rounded up to whole rollouts), compared with ``baseline`` (a setup name)."""

    name: str
    algo: str
    overrides: tuple[str, ...]
    timed_steps: int
    lean_info: bool = True
    baseline: str | None = None


SETUPS = (
    TrainingSetup("sac_today", "sac", TODAY_SAC, 1500, lean_info=False),
    TrainingSetup("sbx_sac_utd1_1env", "sbx_sac", TODAY_SAC, 2000, baseline="sac_today"),
    TrainingSetup("sbx_sac", "sbx_sac", (), 12800, baseline="sac_today"),
    TrainingSetup("residual_sac_today", "residual_sac", TODAY_SAC, 1500, lean_info=False),
    TrainingSetup("residual_sbx_sac", "residual_sbx_sac", (), 12800, baseline="residual_sac_today"),
    TrainingSetup("ppo_today", "ppo", TODAY_PPO, 6144, lean_info=False),
    TrainingSetup("ppo", "ppo", (), 20480, baseline="ppo_today"),
    TrainingSetup("residual_ppo_today", "residual_ppo", TODAY_PPO, 6144, lean_info=False),
    TrainingSetup("residual_ppo", "residual_ppo", (), 20480, baseline="residual_ppo_today"),
)


def _whole(steps: int, rollout: int) -> int:
    return max(1, -(-steps // rollout)) * rollout


def training_rate(setup: TrainingSetup, quick: bool) -> tuple[float, dict[str, float]]:
    """(env steps per CPU second of the timed ``learn``, the setup's shape: envs, rollout, UTD)."""
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from agents.config_resolution import RunOptions, resolve_config
    from agents.factory import algo_class, make_model, make_training_env
    from agents.sb3_introspection import rollout_size, update_to_data

    cfg = resolve_config(setup.algo, BENCH_ENV, RunOptions(overrides=list(setup.overrides), n_timesteps=BENCH_TOTAL))
    hyper, cls = cfg.hyperparameters, algo_class(cfg.algo)
    venv = make_training_env(cfg.env_id, cfg.env_kwargs, n_envs=cfg.n_envs, normalize=cfg.normalize,
                             gamma=float(hyper.get("gamma", 0.99)), lean_info=setup.lean_info)
    try:
        model = make_model(cfg.algo, venv, hyper, seed=0)
        rollout = rollout_size(cls, hyper, cfg.n_envs)
        model.learn(_whole(int(hyper.get("learning_starts", 0)) + 2 * rollout, rollout))
        start, t0 = model.num_timesteps, time.process_time()
        model.learn(_whole(setup.timed_steps // (4 if quick else 1), rollout), reset_num_timesteps=False)
        rate = (model.num_timesteps - start) / (time.process_time() - t0)
    finally:
        venv.close()
    shape = {"n_envs": cfg.n_envs, "rollout_env_steps": rollout}
    if not issubclass(cls, OnPolicyAlgorithm):
        shape["update_to_data"] = float(update_to_data(cls, hyper, cfg.n_envs))
    return rate, shape


def bench_training(quick: bool) -> list[Row]:
    """Every :data:`SETUPS` entry once per round (3 rounds; 1 with ``quick``), medians and per-round ratios."""
    reps = 1 if quick else 3
    rates: dict[str, list[float]] = {s.name: [] for s in SETUPS}
    shapes: dict[str, dict[str, float]] = {}
    for _ in range(reps):
        for setup in SETUPS:
            rate, shapes[setup.name] = training_rate(setup, quick)
            rates[setup.name].append(rate)
    rows = []
    for setup in SETUPS:
        rate = statistics.median(rates[setup.name])
        rows += [Row("training", setup.name, BENCH_TASK, "env_steps_per_cpu_s", rate, "1/s", reps),
                 Row("training", setup.name, BENCH_TASK, "env_steps_per_core_hour", rate * 3600, "1/h", reps)]
        if setup.baseline is not None:
            ratios = [a / b for a, b in zip(rates[setup.name], rates[setup.baseline])]
            rows.append(Row("training", setup.name, BENCH_TASK, "speedup_vs_today", statistics.median(ratios), "x",
                            reps))
        rows += [Row("training", setup.name, BENCH_TASK, key, value, "1", 1)
                 for key, value in shapes[setup.name].items()]
    return rows


def vec_env_rate(n_envs: int, lean: bool, vec_steps: int) -> float:
    """Env steps per CPU second of the training ``VecEnv`` (DummyVecEnv, Monitor) under random actions."""
    from agents.factory import make_training_env

    venv = make_training_env(BENCH_ENV, {}, n_envs=n_envs, lean_info=lean)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (vec_steps, n_envs, 2))
    venv.reset()
    t0 = time.process_time()
    for a in actions:
        venv.step(a)
    rate = vec_steps * n_envs / (time.process_time() - t0)
    venv.close()
    return rate


def bench_vec_env(quick: bool, n_envs: int = 32) -> list[Row]:
    """The VecEnv with the full and the lean ``info``, alternating in each of 5 rounds (2 with ``quick``)."""
    reps, steps = (2, 50) if quick else (5, 200)
    rounds = [(vec_env_rate(n_envs, False, steps), vec_env_rate(n_envs, True, steps)) for _ in range(reps)]
    name = f"dummy_{n_envs}envs"
    return [Row("vec_env", name, BENCH_TASK, "env_steps_per_cpu_s_full_info", statistics.median(f for f, _ in rounds),
                "1/s", reps),
            Row("vec_env", name, BENCH_TASK, "env_steps_per_cpu_s_lean_info", statistics.median(x for _, x in rounds),
                "1/s", reps),
            Row("vec_env", name, BENCH_TASK, "lean_over_full", statistics.median(x / f for f, x in rounds), "x", reps)]


def predict_us(model, observations: np.ndarray, fast: bool) -> float:
    """CPU microseconds per deterministic ``predict`` of one observation (inside ``fast_predict`` if ``fast``)."""
    from contextlib import nullcontext

    from agents.inference import fast_predict

    with fast_predict(model) if fast else nullcontext():
        model.predict(observations[0], deterministic=True)
        t0 = time.process_time()
        for obs in observations:
            model.predict(obs, deterministic=True)
        return (time.process_time() - t0) / len(observations) * 1e6


def bench_inference(quick: bool) -> list[Row]:
    """``predict`` per call of a fresh SB3 SAC, SBX SAC and SB3 PPO ([64, 64]), plain and fast, 5 rounds."""
    from agents.factory import make_model, make_training_env

    reps, calls = (2, 300) if quick else (5, 2000)
    venv = make_training_env(BENCH_ENV, {}, eval_env=True)
    space = venv.observation_space
    space.seed(0)
    observations = np.array([space.sample() for _ in range(calls)])
    rows = []
    for algo in ("sac", "sbx_sac", "ppo"):
        arch = [64, 64] if "sac" in algo else {"pi": [64, 64], "vf": [64, 64]}
        model = make_model(algo, venv, {"policy_kwargs": {"net_arch": arch}})
        for fast in (False, True):
            us = statistics.median(predict_us(model, observations, fast) for _ in range(reps))
            rows.append(Row("inference", algo, BENCH_TASK, "fast_predict_us" if fast else "predict_us", us, "us",
                            reps))
    venv.close()
    return rows


__all__ = ["BENCH_ENV", "PPO_TARGET", "SAC_TARGET", "SETUPS", "TODAY_PPO", "TODAY_SAC", "TrainingSetup",
           "bench_inference", "bench_training", "bench_vec_env", "predict_us", "training_rate", "vec_env_rate"]
