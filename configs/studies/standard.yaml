# The committed RL-vs-adaptive study (results/study/standard/): 116 min on 2 cores in one run (222 core-minutes)
# with an embedded local Ray (the runner resumes, so it may run in pieces). Pure agents get 3x (SAC) and
# 5x (PPO) the residual budget; residual agents 5 training seeds, pure agents 3.
name: standard
description: >-
  Do SAC, PPO and residual RL on top of the papers' controllers beat the adaptive controllers on
  WallPolish, CircleConstraint and FineMotion, where, and at what sample cost? Agents train under
  domain randomisation (`randomised`: varied start, ±25 % mass/inertia error, friction up to 0.3,
  force noise up to 0.5 N) and are evaluated on it and on held-out conditions they never saw.
algorithms:
  residual_sac: {timesteps: 20000, seeds: [0, 1, 2, 3, 4], curve_interval: 2000}
  residual_ppo: {timesteps: 51200, seeds: [0, 1, 2, 3, 4], curve_interval: 6144}
  sac: {timesteps: 60000, seeds: [0, 1, 2], curve_interval: 6000}
  ppo: {timesteps: 251904, seeds: [0, 1, 2], curve_interval: 24576}
tasks:
  WallPolish:
    priors: [parra_vega_force]          # the task's paper controller (seed 001)
    headline: force_err_rms_post
    failure_value: 25.0                 # N: max f_d, the error of not pressing at all
    train_scenario: randomised
    in_distribution: [randomised]
    held_out: [held_out_delay, held_out_payload_jump, held_out_friction_0.6]
  CircleConstraint:
    priors: [su_stepanenko, parra_vega_force]   # the paper's controller (seed 003) and the better baseline
    headline: force_err_rms_post
    failure_value: 27.7                 # N: f_d, the error of not pressing at all
    train_scenario: randomised
    in_distribution: [randomised]
    held_out: [held_out_delay, held_out_payload_jump, held_out_friction_0.6]
  FineMotion:
    priors: [parra_vega_fine]           # the task's paper controller (seed 000)
    headline: task_err_rms_post
    failure_value: 0.5                  # m: max_tracking_error, the env's own limit
    train_scenario: randomised
    in_distribution: [randomised]
    held_out: [held_out_payload_jump, held_out_push]
baselines: all
evaluation: {seeds: [0, 1, 2, 3, 4], episodes: 2}
curves: {seed: 900, episodes: 2}
bootstrap_reps: 2000
