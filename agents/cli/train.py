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
described in :mod:`agents.run_dir`. ``--resume`` continues from the newest
intact checkpoint (it says which on stderr, and skips damaged newer ones) to
the same total number of env steps. The training itself is
:func:`agents.training.train`. Exit codes: 0 done, 2 bad input (message on
stderr, nothing written), 1 training failed.

Domain randomisation: ``--scenario NAME [NAME ...]`` (scenario or suite names
of ``configs/scenarios``) sets ``env_kwargs.scenario`` (recorded in
``config.yaml``; the same as ``--set env_kwargs.scenario=friction`` or
``--set 'env_kwargs.scenario=[friction, sensor_noise]'``): every training env
then draws one member uniformly at each reset. The evaluation env of the
training run (``eval/evaluations.npz``) stays nominal unless
``--eval-scenario`` is given, so learning curves compare across runs with and
without randomisation (see :mod:`agents.config_resolution`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from agents.cli.errors import EXIT_BAD_INPUT, Parser, at_least, check_not_committed, exits_on_bad_input, one_line
from agents.run_options import CHECKPOINT_FREQ_CAP, EVAL_FREQ_CAP, RunOptions

#: The algorithms of :data:`agents.factory.ALGOS` (named here so that ``--help`` imports no torch;
#: tests/test_train.py checks that they agree).
ALGO_NAMES = ("sac", "ppo", "residual_sac", "residual_ppo", "sbx_sac", "residual_sbx_sac")

#: The run options' defaults (shown in --help; an option not given keeps its default).
DEFAULTS = RunOptions()
#: Command-line option (argparse dest) -> RunOptions field.
OPTION_FIELDS = {"config": "config", "overrides": "overrides", "seed": "seed", "timesteps": "n_timesteps",
                 "n_envs": "n_envs", "eval_freq": "eval_freq", "eval_episodes": "n_eval_episodes",
                 "checkpoint_freq": "checkpoint_freq", "torch_threads": "torch_threads", "vec_env": "vec_env",
                 "scenario": "scenario", "eval_scenario": "eval_scenario"}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = Parser(prog="constrained-train", description=__doc__.split("\n\n")[0],
               formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--algo", required=True, help=f"one of {sorted(ALGO_NAMES)}")
    p.add_argument("--env", required=True, help="env ID, e.g. constrained_envs/WallPolish-v0")
    p.add_argument("--config", help="zoo-format hyperparameter YAML (default configs/agents/<algo>.yaml)")
    p.add_argument("--timesteps", type=at_least(1), help="total env steps (overrides n_timesteps)")
    p.add_argument("--seed", type=at_least(0), help=f"random seed (default {DEFAULTS.seed})")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key; YAML value, dotted keys nest (repeatable):\n"
                        "  --set policy_kwargs.net_arch=[64,64] --set env_kwargs.residual_scale=0.1")
    p.add_argument("--scenario", nargs="+", metavar="NAME",
                   help="domain randomisation: scenario or suite names drawn uniformly at every reset\n"
                        "(sets env_kwargs.scenario; a suite expands to its members)")
    p.add_argument("--eval-scenario", nargs="+", metavar="NAME",
                   help="scenario(s) of the training evaluation env (default: nominal)")
    p.add_argument("--run-dir", type=Path, help="run directory (default runs/<algo>/<EnvName>_<seed>, relative to\n"
                                                "the current directory)")
    p.add_argument("--runs-root", type=Path, default=Path("runs"), help="root of the default run directory")
    p.add_argument("--resume", action="store_true", help="continue from the newest intact checkpoint to the same total")
    p.add_argument("--overwrite", action="store_true", help="delete an existing run directory first")
    p.add_argument("--n-envs", type=at_least(1), help="parallel envs (overrides n_envs)")
    p.add_argument("--vec-env", choices=("dummy", "subproc"),
                   help=f"VecEnv class for n_envs > 1 (default {DEFAULTS.vec_env})")
    p.add_argument("--eval-freq", type=at_least(1),
                   help=f"evaluate every N env steps (default min({EVAL_FREQ_CAP}, total))")
    p.add_argument("--eval-episodes", type=at_least(1),
                   help=f"episodes per evaluation (default {DEFAULTS.n_eval_episodes}: env and deterministic policy "
                        "are deterministic)")
    p.add_argument("--checkpoint-freq", type=at_least(1),
                   help=f"checkpoint every N env steps (default min({CHECKPOINT_FREQ_CAP}, total))")
    p.add_argument("--torch-threads", type=at_least(1),
                   help=f"torch.set_num_threads (default {DEFAULTS.torch_threads}: one process per core)")
    p.add_argument("--verbose", type=at_least(0), default=0, help="SB3 verbosity (1 prints the training tables)")
    p.add_argument("--no-progress-bar", action="store_true", help="disable the tqdm/rich progress bar")
    return p.parse_args(argv)


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    for flag, path in (("--run-dir", args.run_dir), ("--runs-root", args.runs_root)):
        if path is not None:
            check_not_committed(path, flag)
    from agents.run_dir import MODEL_FILE
    from agents.training import TrainingFailed

    command = [sys.executable, *sys.argv] if argv is None else ["scripts/train.py", *argv]
    try:
        result = _resume(args, command) if args.resume else _train_new(args, command)
    except FileExistsError as exc:
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except TrainingFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if result.already_complete:
        print(f"{result.run_dir} is complete ({result.num_timesteps} steps): nothing to resume")
        return 0
    steps = result.num_timesteps - result.start
    print(f"trained {steps} steps in {result.seconds:.1f} s ({result.steps_per_second:.0f} env steps/s); "
          f"total {result.num_timesteps}; model saved to {result.run_dir / MODEL_FILE}")
    return 0


def _train_new(args: argparse.Namespace, command: list[str]) -> Any:
    from agents.config_resolution import resolve_config
    from agents.run_dir import default_run_dir
    from agents.training import train

    given = {field: getattr(args, dest) for dest, field in OPTION_FIELDS.items() if getattr(args, dest) is not None}
    config = resolve_config(args.algo, args.env, RunOptions(**given))
    run_dir = args.run_dir or default_run_dir(config.algo, config.env_id, config.seed, args.runs_root)
    return train(config, run_dir, overwrite=args.overwrite, command=command, verbose=args.verbose,
                 progress_bar=not args.no_progress_bar)


def _resume(args: argparse.Namespace, command: list[str]) -> Any:
    from agents.factory import algo_class
    from agents.run_dir import default_run_dir, load_config
    from agents.training import train

    if args.overrides or args.config or args.timesteps is not None or args.n_envs is not None or args.overwrite \
            or args.scenario or args.eval_scenario:
        raise ValueError("--resume uses the run's config.yaml: --config, --set, --timesteps, --n-envs, --scenario, "
                         "--eval-scenario and --overwrite are not allowed with it")
    algo_class(args.algo)
    run_dir = args.run_dir or default_run_dir(args.algo, args.env, DEFAULTS.seed if args.seed is None else args.seed,
                                              args.runs_root)
    if not run_dir.is_dir():
        raise ValueError(f"nothing to resume: {run_dir} does not exist")
    config = load_config(run_dir)
    for name, given, stored in (("--algo", args.algo, config.algo), ("--env", args.env, config.env_id),
                                ("--seed", args.seed, config.seed)):
        if given is not None and given != stored:
            raise ValueError(f"{name} {given!r} does not match the run's {stored!r} ({run_dir})")
    return train(config, run_dir, resume=True, command=command, verbose=args.verbose,
                 progress_bar=not args.no_progress_bar)


if __name__ == "__main__":
    sys.exit(main())
