"""Train an SB3 agent on a constrained-motion env into a run directory.

    python scripts/train.py --algo residual_sac --env constrained_envs/WallPolish-v0
    python scripts/train.py --algo sac --env constrained_envs/WallPolish-v0 --timesteps 5000 \
        --set policy_kwargs.net_arch=[64,64] --set learning_rate=1e-3
    python scripts/train.py --algo sac --env constrained_envs/WallPolish-v0 --resume
    python scripts/train.py --algo sac --env constrained_envs/WallPolish-v0 --scenario friction sensor_noise

Hyperparameters come from ``configs/agents/<algo>.yaml`` (rl-baselines3-zoo
format: the env's entry, else ``default``), then ``--set key=value``
overrides (YAML values, dotted keys for nesting). Everything is validated
(algorithm, env, prior, config keys, env construction) before the run
directory ``runs/<algo>/<EnvName>_<seed>/`` is created; its layout is
described in :mod:`agents.run_dir`. ``--resume`` continues from the latest
checkpoint to the same total number of env steps. Exit codes: 0 done,
2 bad input (message on stderr, nothing written), 1 training failed.

Domain randomisation: ``--scenario NAME [NAME ...]`` (scenario or suite names
of ``configs/scenarios``) sets ``env_kwargs.scenario`` (recorded in
``config.yaml``; the same as ``--set env_kwargs.scenario=friction`` or
``--set 'env_kwargs.scenario=[friction, sensor_noise]'``): every training env
then draws one member uniformly at each reset. The evaluation env of the
training run (``eval/evaluations.npz``) stays nominal unless
``--eval-scenario`` is given, so learning curves compare across runs with and
without randomisation (see :mod:`agents.run_dir`).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import torch  # noqa: E402
import yaml  # noqa: E402
from stable_baselines3.common.utils import set_random_seed  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from agents.callbacks import ResumableEvalCallback, RolloutCheckpointCallback, latest_checkpoint  # noqa: E402
from agents.factory import ALGOS, algo_class, make_model, make_training_env  # noqa: E402
from agents.run_dir import (  # noqa: E402
    CHECKPOINT_DIR,
    CONFIG_FILE,
    EVAL_DIR,
    MODEL_FILE,
    SUMMARY_FILE,
    TENSORBOARD_DIR,
    VECNORMALIZE_FILE,
    RunConfig,
    append_command,
    config_yaml,
    default_run_dir,
    eval_env_kwargs,
    load_config,
    resolve_config,
)

EVAL_SEED_OFFSET = 10_000  # the eval env's seed: seed + offset (the envs are deterministic today)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--algo", required=True, help=f"one of {sorted(ALGOS)}")
    p.add_argument("--env", required=True, help="env ID, e.g. constrained_envs/WallPolish-v0")
    p.add_argument("--config", help="zoo-format hyperparameter YAML (default configs/agents/<algo>.yaml)")
    p.add_argument("--timesteps", type=int, help="total env steps (overrides n_timesteps)")
    p.add_argument("--seed", type=int, help="random seed (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key; YAML value, dotted keys nest (repeatable):\n"
                        "  --set policy_kwargs.net_arch=[64,64] --set env_kwargs.residual_scale=0.1")
    p.add_argument("--scenario", nargs="+", metavar="NAME",
                   help="domain randomisation: scenario or suite names drawn uniformly at every reset\n"
                        "(sets env_kwargs.scenario; a suite expands to its members)")
    p.add_argument("--eval-scenario", nargs="+", metavar="NAME",
                   help="scenario(s) of the training evaluation env (default: nominal)")
    p.add_argument("--run-dir", type=Path, help="run directory (default runs/<algo>/<EnvName>_<seed>)")
    p.add_argument("--runs-root", type=Path, default=Path("runs"), help="root of the default run directory")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint to the same total")
    p.add_argument("--overwrite", action="store_true", help="delete an existing run directory first")
    p.add_argument("--n-envs", type=int, help="parallel envs (overrides n_envs)")
    p.add_argument("--vec-env", choices=("dummy", "subproc"), default="dummy", help="VecEnv class for n_envs > 1")
    p.add_argument("--eval-freq", type=int, help="evaluate every N env steps (default min(5000, total))")
    p.add_argument("--eval-episodes", type=int, default=1,
                   help="episodes per evaluation (default 1: env and deterministic policy are deterministic)")
    p.add_argument("--checkpoint-freq", type=int, help="checkpoint every N env steps (default min(10000, total))")
    p.add_argument("--torch-threads", type=int, default=1, help="torch.set_num_threads (default 1, SPEC §7)")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (1 prints the training tables)")
    p.add_argument("--no-progress-bar", action="store_true", help="disable the tqdm/rich progress bar")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = [sys.executable, *sys.argv] if argv is None else ["scripts/train.py", *argv]
    try:
        if args.resume:
            return _resume(args, command)
        return _train_new(args, command)
    except (ValueError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _train_new(args: argparse.Namespace, command: list[str]) -> int:
    seed = 0 if args.seed is None else args.seed
    config = resolve_config(
        args.algo, args.env, config=args.config, overrides=args.overrides, seed=seed,
        n_timesteps=args.timesteps, n_envs=args.n_envs, eval_freq=args.eval_freq,
        n_eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq,
        torch_threads=args.torch_threads, vec_env=args.vec_env, scenario=args.scenario,
        eval_scenario=args.eval_scenario,
    )
    run_dir = args.run_dir or default_run_dir(config.algo, config.env_id, config.seed, args.runs_root)
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"run directory {run_dir} is a file")
    if run_dir.exists() and any(run_dir.iterdir()) and not args.overwrite:
        raise FileExistsError(f"run directory {run_dir} exists: continue it with --resume or replace it with "
                              "--overwrite")
    set_random_seed(config.seed)
    # Building the envs and the model checks the env kwargs, the prior and every value before writing.
    env, eval_env = _make_envs(config)
    try:
        model = make_model(config.algo, env, config.hyperparameters, seed=config.seed,
                           tensorboard_log=str(run_dir / TENSORBOARD_DIR), verbose=args.verbose,
                           torch_threads=config.torch_threads)
    except (TypeError, ValueError, AssertionError) as exc:  # SB3's own checks of the values
        env.close()
        eval_env.close()
        raise ValueError(f"cannot build {config.algo} from hyperparameters {config.hyperparameters}: {exc}") from exc
    config_text = config_yaml(config)
    if run_dir.exists() and args.overwrite:
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / CONFIG_FILE).write_text(config_text)
    append_command(run_dir, command)
    scenario = config.env_kwargs.get("scenario")
    print(f"training {config.algo} on {config.env_id} for {config.n_timesteps} steps into {run_dir}"
          + (f" (scenarios {scenario!r} drawn at every reset)" if scenario is not None else ""))
    return _learn(model, config, run_dir, env, eval_env, args, fresh=True)


def _resume(args: argparse.Namespace, command: list[str]) -> int:
    if args.overrides or args.config or args.timesteps is not None or args.n_envs is not None or args.overwrite \
            or args.scenario or args.eval_scenario:
        raise ValueError("--resume uses the run's config.yaml: --config, --set, --timesteps, --n-envs, --scenario, "
                         "--eval-scenario and --overwrite are not allowed with it")
    algo_class(args.algo)
    run_dir = args.run_dir or default_run_dir(args.algo, args.env, 0 if args.seed is None else args.seed,
                                              args.runs_root)
    if not run_dir.is_dir():
        raise ValueError(f"nothing to resume: {run_dir} does not exist")
    config = load_config(run_dir)
    for name, given, stored in (("--algo", args.algo, config.algo), ("--env", args.env, config.env_id),
                                ("--seed", args.seed, config.seed)):
        if given is not None and given != stored:
            raise ValueError(f"{name} {given!r} does not match the run's {stored!r} ({run_dir})")
    if (run_dir / MODEL_FILE).is_file():  # written only when training reached n_timesteps
        print(f"{run_dir} is complete ({config.n_timesteps} steps): nothing to resume")
        return 0
    found = latest_checkpoint(run_dir / CHECKPOINT_DIR)
    if found is None:
        raise ValueError(f"nothing to resume: no checkpoint in {run_dir / CHECKPOINT_DIR}")
    steps, path = found
    set_random_seed(config.seed + steps)
    torch.set_num_threads(config.torch_threads)
    env, eval_env = _make_envs(config, wrap_normalize=False)
    stem = path.with_name(path.name.replace(f"_{steps}_steps.zip", ""))
    if config.normalize is not None:
        vn_path = Path(f"{stem}_vecnormalize_{steps}_steps.pkl")
        if not vn_path.is_file():
            raise ValueError(f"checkpoint {path.name} lacks {vn_path.name}")
        env = VecNormalize.load(str(vn_path), env)
        env.training = True
    model = algo_class(config.algo).load(path, env=env, device="cpu", tensorboard_log=str(run_dir / TENSORBOARD_DIR),
                                         verbose=args.verbose)
    if hasattr(model, "replay_buffer"):
        rb_path = Path(f"{stem}_replay_buffer_{steps}_steps.pkl")
        if not rb_path.is_file():
            raise ValueError(f"checkpoint {path.name} lacks {rb_path.name}")
        model.load_replay_buffer(rb_path)
    append_command(run_dir, command)
    print(f"resuming {run_dir} at {model.num_timesteps} of {config.n_timesteps} steps")
    return _learn(model, config, run_dir, env, eval_env, args, fresh=False)


def _make_envs(config: RunConfig, wrap_normalize: bool = True):
    gamma = float(config.hyperparameters.get("gamma", 0.99))
    normalize = config.normalize if wrap_normalize else None
    try:
        env = make_training_env(config.env_id, config.env_kwargs, n_envs=config.n_envs, seed=config.seed,
                                normalize=normalize, gamma=gamma, vec_env=config.vec_env)
    except TypeError as exc:  # e.g. an env keyword the env does not take
        raise ValueError(f"cannot make {config.env_id} with env_kwargs {config.env_kwargs}: {exc}") from exc
    # the evaluation env is nominal unless eval_scenario is set (agents.run_dir.eval_env_kwargs)
    eval_env = make_training_env(config.env_id, eval_env_kwargs(config), n_envs=1,
                                 seed=config.seed + EVAL_SEED_OFFSET, normalize=config.normalize, gamma=gamma,
                                 eval_env=True)
    return env, eval_env


def _learn(model, config: RunConfig, run_dir: Path, env, eval_env, args: argparse.Namespace, fresh: bool) -> int:
    n_envs = config.n_envs
    checkpoints = RolloutCheckpointCallback(config.checkpoint_freq, run_dir / CHECKPOINT_DIR)
    evaluation = ResumableEvalCallback(eval_env, n_eval_episodes=config.n_eval_episodes,
                                       eval_freq=max(config.eval_freq // n_envs, 1),
                                       log_path=str(run_dir / EVAL_DIR), deterministic=True, verbose=0)
    evaluation.n_calls = model.num_timesteps // n_envs  # keep the evaluation schedule across a resume
    start = model.num_timesteps
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=config.n_timesteps - start, callback=[checkpoints, evaluation],
                    reset_num_timesteps=fresh, tb_log_name=config.algo, progress_bar=not args.no_progress_bar)
    except BaseException as exc:
        if fresh and latest_checkpoint(run_dir / CHECKPOINT_DIR) is None:
            shutil.rmtree(run_dir, ignore_errors=True)  # nothing to resume from: leave nothing behind
            print(f"error: training failed before the first checkpoint, removed {run_dir}: {exc!r}",
                  file=sys.stderr)
        else:
            print(f"error: training stopped ({exc!r}); continue with --resume", file=sys.stderr)
        if isinstance(exc, Exception):
            return 1
        raise
    finally:
        env.close()
        eval_env.close()
    seconds = time.perf_counter() - t0
    model.save(run_dir / MODEL_FILE)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        vec_normalize.save(str(run_dir / VECNORMALIZE_FILE))
    steps = model.num_timesteps - start
    _append_summary(run_dir, {"start": start, "end": model.num_timesteps, "seconds": round(seconds, 2),
                              "steps_per_second": round(steps / max(seconds, 1e-9), 1)})
    print(f"trained {steps} steps in {seconds:.1f} s ({steps / max(seconds, 1e-9):.0f} env steps/s); "
          f"total {model.num_timesteps}; model saved to {run_dir / MODEL_FILE}")
    return 0


def _append_summary(run_dir: Path, segment: dict) -> None:
    path = run_dir / SUMMARY_FILE
    summary = yaml.safe_load(path.read_text()) if path.is_file() else {"segments": []}
    summary["segments"].append(segment)
    summary["num_timesteps"] = segment["end"]
    path.write_text(yaml.safe_dump(summary, sort_keys=False))


if __name__ == "__main__":
    sys.exit(main())
