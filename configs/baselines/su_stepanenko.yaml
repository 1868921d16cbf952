# su_stepanenko: Su & Stepanenko adaptive variable structure control on the
# reduced dynamics (seed 003; SPEC §3.6). Gain fields:
# baselines/gains.py::SuStepanenkoGains. One set: stable with an
# algebraic and with a one-step-old force (f_k ~ -K_lambda f_{k-1}: K_lambda
# must stay well below 1, SPEC §3.6).
CircleConstraint: &circle
  K_d: 5.0                # seed 003 §V: K_d = 5
  K_lambda: 0.8           # seed 003 §V: K_lambda = 0.8
  eta: [4.5, 4.5, 4.5]    # seed 003 §V: eta_1 = eta_2 = eta_3 = 4.5
  rho0: [2.0, 1.0, 1.0]   # seed 003 §V: rho_hat(0) = (2, 1, 1)
  epsilon: 0.05           # seed 003 §V: boundary layer 0.05 (eq. 29)
  Lambda: 10.0            # not given in seed 003; SPEC §4.2 reference uses 10
default: *circle
