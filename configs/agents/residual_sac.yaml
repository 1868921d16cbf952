# Residual SAC: the env adds residual_scale * torque_limit * action to a prior
# controller's torque (env_kwargs.prior); rl-baselines3-zoo format, conventions
# as in sac.yaml (env-ID entries or `default`, no merging; harness-only keys
# n_timesteps, n_envs, env_kwargs, normalize).
#
# scripts/train.py --algo residual_sac starts the agent AT the prior (SPEC §7,
# agents/residual.py): actor mean layer zeroed, log-std bias =
# policy_kwargs.log_std_init (-3; SB3's non-gSDE SAC actor ignores that key, we
# use it), and the learning_starts warm-up samples that near-zero policy instead
# of uniform random actions. A fresh agent's first deterministic episode
# reproduces the prior's return exactly. The same agent through SBX (JAX), 11.5x the
# env steps per CPU-second here: residual_sbx_sac.yaml (--algo residual_sbx_sac).
#
# rl-baselines3-zoo has no residual algorithm: run this file with `--algo sac`
#   python -m rl_zoo3.train --algo sac --env constrained_envs/WallPolish-v0 \
#       --gym-packages constrained_envs --conf-file configs/agents/residual_sac.yaml
# and zoo trains the residual env (the prior is built from env_kwargs) with
# PLAIN SB3 init: random mean layer, std ~1, uniform warm-up -- it starts worse
# than the prior and needed 20-25k steps to recover on the prototype (SPEC §7).
# Closer to our init from zoo: add
#   -params learning_starts:0 callback:"'agents.callbacks.ResidualInitCallback'"
# (zero mean layer and log-std -3 at the first step; no policy-sampled warm-up).

default: &residual_sac
  n_timesteps: 30000      # SPEC §7: force RMS 6.65 -> 0.5-0.63 N after 30k (near it after 5k)
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 1000   # warm-up from the near-zero policy (ResidualSAC), not uniform
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01     # SPEC §7
  policy_kwargs:
    net_arch: [64, 64]    # SPEC §7
    log_std_init: -3.0    # SPEC §7: log-std bias -3 (std 0.05 of residual_scale * limit)
  normalize: false
  # Generic prior for an env without its own entry: joint PD with gravity compensation.
  env_kwargs: {prior: pd, residual_scale: 0.2}

constrained_envs/WallPolish-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_force, residual_scale: 0.2}  # the task's controller (seed 001, SPEC §3.4)
constrained_envs/FineMotion-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_fine, residual_scale: 0.2}   # the task's controller (seed 000, SPEC §3.5)
constrained_envs/CircleConstraint-v0:
  <<: *residual_sac
  env_kwargs: {prior: su_stepanenko, residual_scale: 0.2}     # the task's controller (seed 003, SPEC §3.6)
constrained_envs/FreeMotion-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_free, residual_scale: 0.2}   # the task's controller (seed 002, SPEC §3.3)
constrained_envs/PayloadTracking-v0:
  <<: *residual_sac
  env_kwargs: {prior: slotine_li, residual_scale: 0.2}        # the adaptive controller of seed 004 (SPEC §3.2)
constrained_envs/PandaWallPolish-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_force, residual_scale: 0.2}  # the 7-joint Panda (configs/panda_baselines)
constrained_envs/PandaFineMotion-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_fine, residual_scale: 0.2}
constrained_envs/PandaFreeMotion-v0:
  <<: *residual_sac
  env_kwargs: {prior: parra_vega_free, residual_scale: 0.2}
