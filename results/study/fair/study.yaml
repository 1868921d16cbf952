name: fair
description: "Does residual RL on the papers' controllers beat the best tuned analytical\
  \ controller on WallPolish, CircleConstraint and FineMotion, by how much, with what\
  \ probability, at what sample and safety cost, and does pure RL, given 10x the samples\
  \ and the same tuning, ever match them? Every agent family and every controller\
  \ is tuned with Optuna (24 trials, the same objective on training-distribution episodes\
  \ disjoint from every evaluation episode); agents train under domain randomisation\
  \ (`randomised`: varied start, \xB125 % mass/inertia error, friction up to 0.3,\
  \ force noise up to 0.5 N) on the dense reward, and are evaluated on it, on a no-fault\
  \ control and on held-out faults that each change the prior's error."
agents:
  residual_sac:
    algo: residual_sbx_sac
    reward: dense
    timesteps: 30720
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    - 5
    - 6
    - 7
    - 8
    - 9
    curve_interval: 5120
    tuning: own
    overrides: []
  residual_ppo:
    algo: residual_ppo
    reward: dense
    timesteps: 32768
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    - 5
    - 6
    - 7
    - 8
    - 9
    curve_interval: 8192
    tuning: own
    overrides: []
  sac:
    algo: sbx_sac
    reward: dense
    timesteps: 307200
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    curve_interval: 51200
    tuning: own
    overrides: []
  ppo:
    algo: ppo
    reward: dense
    timesteps: 327680
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    curve_interval: 40960
    tuning: own
    overrides: []
  sac_clipped:
    algo: sbx_sac
    reward: clipped
    timesteps: 307200
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    curve_interval: 51200
    tuning: sac
    overrides: []
  ppo_clipped:
    algo: ppo
    reward: clipped
    timesteps: 327680
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    curve_interval: 40960
    tuning: ppo
    overrides: []
  residual_sac_utd1:
    algo: residual_sbx_sac
    reward: dense
    timesteps: 30720
    seeds:
    - 0
    - 1
    - 2
    - 3
    - 4
    curve_interval: 5120
    tuning: residual_sac
    overrides:
    - gradient_steps=64
tasks:
  WallPolish:
    priors:
    - parra_vega_force
    headline: force_err_rms_post
    failure_value: 200.0
    train_scenario: randomised
    in_distribution:
    - randomised
    control: control
    held_out:
    - fault_delay_2ms
    - fault_payload_jump
    - fault_push
    - fault_surface_tilt
  CircleConstraint:
    priors:
    - su_stepanenko
    - parra_vega_force
    headline: force_err_rms_post
    failure_value: 150.0
    train_scenario: randomised
    in_distribution:
    - randomised
    control: control
    held_out:
    - fault_force_bias
    - fault_payload_jump
    - fault_friction_0.6
    - fault_push_strong
  FineMotion:
    priors:
    - parra_vega_fine
    headline: task_err_rms_post
    failure_value: 0.5
    train_scenario: randomised
    in_distribution:
    - randomised
    control: control
    held_out:
    - fault_payload_jump
    - fault_payload_heavy
    - fault_push_strong
    - fault_impulse
baselines:
  controllers: all
  gain_sets:
  - paper
  - default
  - tuned
tuning:
  trials: 24
  batch: 4
  budget_share: 0.25
  episodes: 8
  seed: 7000
  reports: 2
  startup_trials: 6
  sampler_seed: 0
evaluation:
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  episodes: 4
curves:
  seed: 900
  episodes: 10
bootstrap_reps: 10000
