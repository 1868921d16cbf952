# Nominal: no perturbation; identical to the env without a scenario (the task's
# own model_error, contact and sensors).
description: no perturbation (the task's own model error, contact and ideal sensors)
scenarios:
  nominal: {}
