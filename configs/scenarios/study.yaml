# The worlds of the RL-vs-adaptive study (configs/studies/*.yaml). Every one perturbs the start
# state, so evaluation seeds give different episodes; `randomised` is the training distribution
# (domain randomisation); the fault_* conditions are never seen in training.
description: study worlds - varied start, the training randomisation, the no-fault control and held-out faults
scenarios:
  varied_start:
    # rad and rad/s offsets to the task's start; on a surface the dependent joint is re-solved (start section)
    start: {q1: [-0.03, 0.03], dq1: [-0.05, 0.05], dq2: [-0.05, 0.05]}
  randomised:
    include: [varied_start]
    model_error: {m1: [-0.25, 0.25], m2: [-0.25, 0.25], I1: [-0.25, 0.25], I2: [-0.25, 0.25]}
    contact: {friction: [0.0, 0.3]}
    sensor: {force_noise: [0.0, 0.5]}
  # --- the fair study (configs/studies/fair.yaml): a no-fault control and held-out faults, each
  # set so that it measurably changes the prior's error against the control (the study checks it)
  control:
    include: [varied_start]
  fault_delay_2ms:
    include: [varied_start]
    sensor: {force_delay: 2}
  fault_force_bias:
    include: [varied_start]
    sensor: {force_bias_x: 2.0, force_bias_z: 2.0}
  fault_payload_jump:
    include: [varied_start]
    payload: {mass: 0.5, jump_mass: 2.0, jump_time_fraction: 0.5}
  fault_payload_heavy:
    include: [varied_start]
    payload: {mass: 3.0}
  fault_friction_0.6:
    include: [varied_start]
    contact: {friction: 0.6}
  fault_push:
    include: [varied_start]
    disturbance: {step: {torque1: 5.0, torque2: 5.0, time_fraction: 0.5}}
  fault_push_strong:
    include: [varied_start]
    disturbance: {step: {torque1: 20.0, torque2: 20.0, time_fraction: 0.5}}
  fault_impulse:
    include: [varied_start]
    disturbance: {impulse: {torque1: 200.0, torque2: 100.0, time_fraction: 0.5, duration: 0.02}}
  fault_surface_tilt:
    include: [varied_start]
    surface: {tilt: 0.05}
