# PPO (pure RL) -- rl-baselines3-zoo format; see sac.yaml for the file conventions
# (env-ID entries or `default`, no merging, `<<: *ppo` shares the block; harness-only
# keys n_timesteps, n_envs, env_kwargs, normalize; nested YAML, never Python strings).
#
#   python scripts/train.py --algo ppo --env constrained_envs/WallPolish-v0
#   python -m rl_zoo3.train --algo ppo --env constrained_envs/WallPolish-v0 \
#       --gym-packages constrained_envs --conf-file configs/agents/ppo.yaml
#
# scripts/train.py rounds n_timesteps up to a multiple of n_steps * n_envs (SB3
# collects whole rollouts), so the total trained equals the recorded n_timesteps.
#
# Vectorised (issue 19): 32 envs in one process (DummyVecEnv; subprocess envs were
# 20-25 % worse per CPU here) with rollouts of n_steps * n_envs = 128 * 32 = 4096 env
# steps and minibatches of 2048: 3.6x the env steps per CPU-second of the former
# default (1 env, n_steps 2048, batch_size 64) in docs/benchmarks.md, on a loaded
# machine (4.3x in a quieter paired run; target 4x). Per env step that
# is 32x fewer gradient steps (10 epochs * 4096 / 2048 = 20 per 4096 steps, was 320
# per 2048): the study's learning curves show what that costs.

default: &ppo
  n_timesteps: 300000     # SPEC §7: PPO needs >= 300k steps for a fair comparison
  policy: MlpPolicy
  n_envs: 32              # one process, DummyVecEnv (see above); the old default was 1
  n_steps: 128            # per env: rollouts of 128 * 32 = 4096 env steps (was 2048 * 1)
  batch_size: 2048        # was 64: a large minibatch is what makes the vector envs pay
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99             # matches the env's terminal penalty horizon
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  # Zoo accepts a mapping here (exp_manager.py _preprocess_normalization) and adds gamma.
  # Reward normalisation tames the terminal penalty (~ -100) next to per-step costs of ~0.04.
  normalize: {norm_obs: true, norm_reward: true}
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    log_std_init: 0.0     # std 1: full-range torque exploration (SB3 default)

constrained_envs/WallPolish-v0:
  <<: *ppo
constrained_envs/CircleConstraint-v0:
  <<: *ppo
constrained_envs/FineMotion-v0:
  <<: *ppo
constrained_envs/FreeMotion-v0:
  <<: *ppo
constrained_envs/PayloadTracking-v0:
  <<: *ppo
