# Residual PPO: PPO on the env with a prior controller (env_kwargs.prior); zoo format,
# conventions as in sac.yaml / ppo.yaml; priors as in residual_sac.yaml.
#
# scripts/train.py --algo residual_ppo zeroes the action_net (mean) layer and sets
# log_std = policy_kwargs.log_std_init (-2: std 0.14 of residual_scale * limit),
# so a fresh agent's deterministic policy is exactly the prior (agents/residual.py).
#
# rl-baselines3-zoo has no residual algorithm: run this file with `--algo ppo`.
# Zoo then trains the residual env with plain SB3 init: log_std_init (-2) is
# honoured by SB3's PPO policy, but the mean layer keeps SB3's orthogonal init
# (gain 0.01: small, not zero), so the zoo agent starts near, not at, the prior.
# `-params callback:"'agents.callbacks.ResidualInitCallback'"` zeroes it too.
#
# Vectorised like ppo.yaml (32 envs in one process, rollouts of 128 * 32 = 4096 env
# steps, minibatches of 2048; the old default was 1 env, n_steps 2048, batch_size 64).

default: &residual_ppo
  n_timesteps: 100000     # SPEC §7 measured 30k (force RMS 6.65 -> 4.1 N); PPO runs ~10x faster than SAC
  policy: MlpPolicy
  n_envs: 32              # one process, DummyVecEnv (see ppo.yaml)
  n_steps: 128            # rollouts of 4096 env steps
  batch_size: 2048
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize: {norm_obs: true, norm_reward: true}  # the mean layer is zero, so the start is the prior either way
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    log_std_init: -2.0
  env_kwargs: {prior: pd, residual_scale: 0.2}    # generic prior (joint PD + gravity compensation)

constrained_envs/WallPolish-v0:
  <<: *residual_ppo
  env_kwargs: {prior: parra_vega_force, residual_scale: 0.2}
constrained_envs/FineMotion-v0:
  <<: *residual_ppo
  env_kwargs: {prior: parra_vega_fine, residual_scale: 0.2}
constrained_envs/CircleConstraint-v0:
  <<: *residual_ppo
  env_kwargs: {prior: su_stepanenko, residual_scale: 0.2}
constrained_envs/FreeMotion-v0:
  <<: *residual_ppo
  env_kwargs: {prior: parra_vega_free, residual_scale: 0.2}
constrained_envs/PayloadTracking-v0:
  <<: *residual_ppo
  env_kwargs: {prior: slotine_li, residual_scale: 0.2}
