# External joint torques (N m) on both joints, added to the applied torque.
# Every task lasts >= 2 s, so the 1 s start times fit all of them.
description: joint torque disturbances - step, impulse, sinusoid
scenarios:
  disturbance_step:
    disturbance: {step: {torque1: 5.0, torque2: 5.0, time: 1.0}}
  disturbance_impulse:
    disturbance: {impulse: {torque1: 20.0, torque2: 20.0, time: 1.0, duration: 0.01}}
  disturbance_sinusoid:
    disturbance: {sinusoid: {torque1: 3.0, torque2: 3.0, frequency: 2.0}}
