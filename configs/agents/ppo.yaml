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

default: &ppo
  n_timesteps: 300000     # SPEC §7: PPO needs >= 300k steps for a fair comparison
  policy: MlpPolicy
  n_envs: 1               # SPEC §7: 1.1k-1.3k steps/s with 1 env, 1.7k with 2 (on 2 cores)
  n_steps: 2048
  batch_size: 64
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
