# A seconds-long study that checks the plumbing (tests/test_study.py runs it through local Ray):
# tuning (2 trials per method), two short trials on one task, two baselines. Its numbers mean nothing.
name: tiny
description: Plumbing check of the study runner (tuning and two short trials on FineMotion); the numbers mean nothing.
agents:
  residual_sac: {algo: residual_sac, reward: dense, timesteps: 300, seeds: [0], curve_interval: 150,
                 tuning: own, overrides: []}
  sac: {algo: sac, reward: dense, timesteps: 300, seeds: [0], curve_interval: 150, tuning: none, overrides: []}
tasks:
  FineMotion:
    priors: [parra_vega_fine]
    headline: task_err_rms_post
    failure_value: 0.5          # m: max_tracking_error of the task (the env's own limit)
    train_scenario: randomised
    in_distribution: [randomised]
    control: control
    held_out: [fault_push]
baselines: {controllers: [parra_vega_fine, pd], gain_sets: [default, tuned]}
tuning: {trials: 2, batch: 2, budget_share: 0.5, episodes: 1, seed: 7000, reports: 2, startup_trials: 1,
         sampler_seed: 0}
evaluation: {seeds: [0], episodes: 2}
curves: {seed: 900, episodes: 1}
bootstrap_reps: 200
