# Gain search spaces of the fair study's tuning (agents/experiments/study/search_space.py).
# One rule for every controller: each listed gain is its task's default value times a factor drawn
# log-uniformly in [1/factor, factor] (a vector gain takes one common factor); the first trial is the
# default set (factors 1). Listed are the gains each control and adaptation law uses with the default
# options (a gain an option switches off, e.g. Baumgarte's a, b under the sliding stabiliser, is left out).
pd:
  gains: [K_P, K_D]
  factor: 4.0
pd_ff:
  gains: [K_P, K_D]
  factor: 4.0
computed_torque:
  gains: [K_P, K_V]
  factor: 4.0
slotine_li:
  gains: [Lambda, K_D, Gamma]
  factor: 4.0
parra_vega_free:
  gains: [alpha, kappa, gamma, K_D, Gamma, delta]
  factor: 4.0
parra_vega_force:
  gains: [gamma1, gamma2, K_d, beta, Gamma, alpha, kappa, eta, delta]
  factor: 4.0
parra_vega_fine:
  gains: [Gamma, K_s, alpha, gamma, rho, boundary]
  factor: 4.0
su_stepanenko:
  gains: [K_d, K_lambda, eta, epsilon, Lambda]
  factor: 4.0
