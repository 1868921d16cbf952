# Hyperparameter search spaces of the fair study's tuning (agents/experiments/study/search_space.py):
# dotted keys of the zoo entry (configs/agents/<algo>.yaml), each with one distribution. The first
# trial of every method is its zoo default, which must lie in its space.
sac: &sac
  learning_rate: {log: [1.0e-4, 3.0e-3]}
  gamma: {uniform: [0.95, 0.995]}
  batch_size: {choice: [128, 256, 512]}
  tau: {log: [0.002, 0.02]}
  ent_coef: {choice: [auto_0.01, auto_0.1, auto_1.0]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], large: [256, 256]}}
residual_sac: &residual_sac
  <<: *sac
  env_kwargs.residual_scale: {log: [0.05, 0.5]}
  policy_kwargs.log_std_init: {uniform: [-4.0, -2.0]}
# SBX SAC: 8 envs, train_freq 8, so the update-to-data ratio is gradient_steps / 64 (1/16, 1/8, 1/4)
sbx_sac:
  <<: *sac
  gradient_steps: {choice: [4, 8, 16]}
residual_sbx_sac:
  <<: *residual_sac
  gradient_steps: {choice: [4, 8, 16]}
ppo: &ppo
  learning_rate: {log: [1.0e-4, 1.0e-3]}
  gamma: {uniform: [0.95, 0.995]}
  gae_lambda: {uniform: [0.9, 0.99]}
  n_steps: {choice: [64, 128, 256]}        # per env, 32 envs: rollouts of 2048, 4096 or 8192 env steps
  batch_size: {choice: [512, 1024, 2048]}  # divides every rollout size
  n_epochs: {choice: [5, 10, 20]}
  ent_coef: {choice: [0.0, 1.0e-4, 1.0e-3, 1.0e-2]}
  clip_range: {uniform: [0.1, 0.3]}
  policy_kwargs.net_arch: {choice: {small: {pi: [64, 64], vf: [64, 64]}, large: {pi: [256, 256], vf: [256, 256]}}}
  policy_kwargs.log_std_init: {uniform: [-1.0, 0.5]}
residual_ppo:
  <<: *ppo
  env_kwargs.residual_scale: {log: [0.05, 0.5]}
  policy_kwargs.log_std_init: {uniform: [-3.0, -1.0]}
