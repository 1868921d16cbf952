# A seconds-long study that checks the plumbing (tests/test_study.py runs it through local Ray):
# two trials of a few hundred env steps, one task, two baselines. Its numbers mean nothing.
name: tiny
description: Plumbing check of the study runner (two short trials on FineMotion); the numbers mean nothing.
algorithms:
  residual_sac: {timesteps: 300, seeds: [0], curve_interval: 150}
  sac: {timesteps: 300, seeds: [0], curve_interval: 150}
tasks:
  FineMotion:
    priors: [parra_vega_fine]
    headline: task_err_rms_post
    failure_value: 0.5          # m: max_tracking_error of the task (the env's own limit)
    train_scenario: randomised
    in_distribution: [randomised]
    held_out: [held_out_push]
baselines: [parra_vega_fine, pd]
evaluation: {seeds: [0], episodes: 2}
curves: {seed: 900, episodes: 1}
bootstrap_reps: 200
