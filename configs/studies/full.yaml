# The full RL-vs-adaptive study: about 18 core-hours, scaled from the CPU time per env step that the
# committed standard study measured in one run (results/study/standard/trials.csv: SAC ~6.5 ms, PPO ~1.2 ms,
# residual SAC ~7.0 ms, residual PPO ~1.7 ms per step incl. learning curves) plus its evaluation share:
# ~9 h on 2 cores, or well under an hour on a cluster of a few dozen cores:
#   constrained-study full --address <ray address>   (--out on a file system every node sees)
# Pure agents get 10x the residual budget; 10 training seeds per residual agent, 5 per pure agent.
name: full
description: >-
  Do SAC, PPO and residual RL on top of the papers' controllers beat the adaptive controllers on
  WallPolish, CircleConstraint and FineMotion, where, and at what sample cost? Agents train under
  domain randomisation (`randomised`: varied start, ±25 % mass/inertia error, friction up to 0.3,
  force noise up to 0.5 N) and are evaluated on it and on held-out conditions they never saw.
algorithms:
  residual_sac: {timesteps: 30000, seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], curve_interval: 3000}
  residual_ppo: {timesteps: 102400, seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], curve_interval: 10240}
  sac: {timesteps: 300000, seeds: [0, 1, 2, 3, 4], curve_interval: 15000}
  ppo: {timesteps: 1026048, seeds: [0, 1, 2, 3, 4], curve_interval: 51200}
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
evaluation: {seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], episodes: 2}
curves: {seed: 900, episodes: 2}
bootstrap_reps: 2000
