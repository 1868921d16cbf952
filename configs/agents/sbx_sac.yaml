# SAC through SBX (sbx-rl: JAX, the same API and hyperparameters as SB3's SAC), pure RL --
# rl-baselines3-zoo format, conventions as in sac.yaml (env-ID entries or `default`, no
# merging, `<<: *sbx_sac` shares the block; harness-only keys n_timesteps, n_envs,
# env_kwargs, normalize; nested YAML, never Python strings).
#
#   constrained-train --algo sbx_sac --env constrained_envs/WallPolish-v0
#
# Every key below is an argument of both sbx.SAC and stable_baselines3.SAC, so
#   python -m rl_zoo3.train --algo sac --env constrained_envs/WallPolish-v0 \
#       --gym-packages constrained_envs --conf-file configs/agents/sbx_sac.yaml
# runs this file with SB3's SAC; with SBX's own zoo recipe (rl_zoo3.ALGOS["sac"] = sbx.SAC
# in a small launcher, see the sbx README) it runs with SBX, as --algo sbx_sac does here.
#
# Update-to-data ratio (UTD: gradient steps per env step) =
#   gradient_steps / (train_freq * n_envs) = 8 / (8 * 8) = 1/8:
# every 8 steps of the 8 envs (64 env steps) SBX runs 8 gradient steps in one jitted loop.
# Measured on WallPolish (steps per CPU-second, docs/benchmarks.md): SB3's SAC at UTD 1 with
# 1 env is the old default (sac.yaml); SBX with these settings ran 14x its rate. A lower UTD
# learns less per env step: the study's learning curves show what it costs.
# Change it with --set gradient_steps=N (UTD = N/64) or n_envs / train_freq; totals are
# rounded up to whole rollouts of train_freq * n_envs env steps.

default: &sbx_sac
  n_timesteps: 100000     # as sac.yaml: >= 100k for a fair comparison (SPEC §7)
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 3.0e-4
  buffer_size: 200000     # > n_timesteps: nothing is ever overwritten
  learning_starts: 1000   # uniform random warm-up (fine without a prior)
  batch_size: 256
  tau: 0.005
  gamma: 0.99             # the env's terminal penalty is the worst cost over a gamma = 0.99 horizon
  train_freq: 8           # per env: 8 vector steps = 64 env steps per rollout
  gradient_steps: 8       # UTD = 8 / (8 * 8) = 1/8
  ent_coef: auto_0.01     # SPEC §7: the default initial weight 1 dwarfs per-step rewards of ~0.04
  policy_kwargs:
    net_arch: [64, 64]    # as sac.yaml
  normalize: false        # observations are already O(1)-scaled by the env

constrained_envs/WallPolish-v0:
  <<: *sbx_sac
constrained_envs/CircleConstraint-v0:
  <<: *sbx_sac
constrained_envs/FineMotion-v0:
  <<: *sbx_sac
constrained_envs/FreeMotion-v0:
  <<: *sbx_sac
constrained_envs/PayloadTracking-v0:
  <<: *sbx_sac
