# Gains of the Parra-Vega & Arimoto free-motion controller `parra_vega_free`
# (baselines/parra_vega_free.py, SPEC §3.3, seed 002 §2):
#   S = Δdq + α Δq, S_d = S(t0) e^{-κ(t-t0)}, S_q = S - S_d, S_r = S_q + γ ∫ sat(S_q),
#   u = Y_r θ̂ - K_D S_r,  dθ̂/dt = -Γ Y_rᵀ S_r (gradient) [- Γ Y_wᵀ P (K_D S_r + Y_c θ̂) (enhanced)]
# alpha, kappa in 1/s; gamma in rad/s²; K_D in N m s/rad; delta (sat boundary layer) in rad/s;
# Gamma: the gain itself (the paper lists Γ⁻¹ = 6), 4 entries (m1, m2, b1, b2) for
# parametrization physical, 7 (THETA_NAMES) for base.

default:
  alpha: 4.0                 # seed 002 §4.1 (SPEC §4.4)
  kappa: 2.0                 # seed 002 §4.1, printed β (SPEC §4.4)
  gamma: 10.0                # seed 002 §4.1 (SPEC §4.4)
  K_D: 10.0                  # seed 002 §4.1 (SPEC §4.4)
  Gamma: 6.0                 # seed 002 §4.1: Γ⁻¹ = 6 -> gain 6 I (SPEC §3.3)
  delta: 0.05                # seed 002 §4.1 gain list (0.01 in its text); SPEC §3.3: 0.01 is marginal at 1 kHz
  P: 0.01                    # SPEC §3.3: P not given, 0.01 I is safe (used by estimator: enhanced only)
  estimator: gradient        # SPEC §3.3 Theorem 1
  initial_estimate: model    # SPEC §3: start from the task's estimated model
  parametrization: physical  # SPEC §3.3/§4.4: adapting (m1, m2, b1, b2) keeps Ĥ well-conditioned
  adapt: true                # integrate the estimates

FreeMotion:
  alpha: 4.0                 # SPEC §4.4 / seed 002 §4.1: α = 4
  kappa: 2.0                 # SPEC §4.4 / seed 002 §4.1: κ = 2 (printed β)
  gamma: 10.0                # SPEC §4.4 / seed 002 §4.1: γ = 10
  K_D: 10.0                  # SPEC §4.4 / seed 002 §4.1: K_d = 10
  Gamma: 6.0                 # SPEC §4.4 / seed 002 §4.1: Γ⁻¹ = 6 -> gain 6 I
  delta: 0.05                # SPEC §4.4 / seed 002 §4.1 gain list δ = 0.05 (0.01 in the text, SPEC §3.3)
  P: 0.01                    # SPEC §3.3 (estimator: enhanced only)
  estimator: gradient        # SPEC §3.3 Theorem 1 (Theorem 2 = estimator: enhanced)
  initial_estimate: zero     # SPEC §4.4 / seed 002 §4.1: masses and friction estimated from zero
  parametrization: physical  # SPEC §4.4: adapt p = (m1, m2, b1, b2), θ = D p with known lengths
  adapt: true                # integrate the estimates
