# Controllers' model error on masses and inertias of both links (fractions of the
# true values), replacing the task's model_error; lengths, centres and friction exact.
# + members over-estimate, minus_ members under-estimate.
description: controllers' mass/inertia error of 10, 25, 50 % (both signs)
scenarios:
  model_error_10:
    model_error: {m1: 0.10, m2: 0.10, I1: 0.10, I2: 0.10}
  model_error_25:
    model_error: {m1: 0.25, m2: 0.25, I1: 0.25, I2: 0.25}
  model_error_50:
    model_error: {m1: 0.50, m2: 0.50, I1: 0.50, I2: 0.50}
  model_error_minus_10:
    model_error: {m1: -0.10, m2: -0.10, I1: -0.10, I2: -0.10}
  model_error_minus_25:
    model_error: {m1: -0.25, m2: -0.25, I1: -0.25, I2: -0.25}
  model_error_minus_50:
    model_error: {m1: -0.50, m2: -0.50, I1: -0.50, I2: -0.50}
