# Several perturbations at once.
description: 25 % model error + friction 0.3 + force noise 0.5 N + 3 N m sinusoidal disturbance
scenarios:
  stress:
    include: [model_error_25, friction_0.3, sensor_noise, disturbance_sinusoid]
