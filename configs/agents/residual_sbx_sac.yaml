# Residual SAC through SBX (JAX): residual_sac.yaml's agent on sbx.SAC, with the throughput
# settings of sbx_sac.yaml; zoo format, conventions as in sac.yaml; priors as in
# residual_sac.yaml.
#
#   constrained-train --algo residual_sbx_sac --env constrained_envs/WallPolish-v0
#
# starts the agent AT the prior exactly as residual_sac does (agents/residual.py,
# agents/sbx_agents.py): actor mean layer zeroed, log-std layer bias =
# policy_kwargs.log_std_init (-3; sbx.SAC's actor itself ignores that key, we use it),
# and the learning_starts warm-up samples that near-zero policy instead of uniform
# random actions. A fresh agent's deterministic action is exactly 0: the prior.
#
# rl-baselines3-zoo has no residual algorithm: run this file with `--algo sac` (SB3's SAC,
# or SBX's with SBX's zoo recipe, see sbx_sac.yaml); zoo then trains the residual env with
# PLAIN initialisation (see residual_sac.yaml for what that costs and for
# -params callback:"'agents.callbacks.ResidualInitCallback'", which works for both).
#
# Update-to-data ratio = gradient_steps / (train_freq * n_envs) = 8 / (8 * 8) = 1/8
# (residual_sac.yaml: 1 with 1 env); see sbx_sac.yaml.

default: &residual_sbx_sac
  n_timesteps: 30000      # as residual_sac.yaml
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 3.0e-4
  buffer_size: 100000
  learning_starts: 1000   # warm-up from the near-zero policy (ResidualSbxSAC), not uniform
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 8           # per env: 64 env steps per rollout
  gradient_steps: 8       # UTD 1/8
  ent_coef: auto_0.01     # SPEC §7
  policy_kwargs:
    net_arch: [64, 64]    # SPEC §7
    log_std_init: -3.0    # SPEC §7: log-std bias -3 (std 0.05 of residual_scale * limit)
  normalize: false
  # Generic prior for an env without its own entry: joint PD with gravity compensation.
  env_kwargs: {prior: pd, residual_scale: 0.2}

constrained_envs/WallPolish-v0:
  <<: *residual_sbx_sac
  env_kwargs: {prior: parra_vega_force, residual_scale: 0.2}  # the task's controller (seed 001, SPEC §3.4)
constrained_envs/FineMotion-v0:
  <<: *residual_sbx_sac
  env_kwargs: {prior: parra_vega_fine, residual_scale: 0.2}   # the task's controller (seed 000, SPEC §3.5)
constrained_envs/CircleConstraint-v0:
  <<: *residual_sbx_sac
  env_kwargs: {prior: su_stepanenko, residual_scale: 0.2}     # the task's controller (seed 003, SPEC §3.6)
constrained_envs/FreeMotion-v0:
  <<: *residual_sbx_sac
  env_kwargs: {prior: parra_vega_free, residual_scale: 0.2}   # the task's controller (seed 002, SPEC §3.3)
constrained_envs/PayloadTracking-v0:
  <<: *residual_sbx_sac
  env_kwargs: {prior: slotine_li, residual_scale: 0.2}        # the adaptive controller of seed 004 (SPEC §3.2)
