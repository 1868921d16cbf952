# Gains of `parra_vega_free` on the 7-joint Panda tasks (baselines/ndof/parra_vega_free.py, SPEC §3.3):
#   S = Δdq + α Δq, S_d = S(t0) e^{-κt}, S_q = S - S_d, dq_r = dq_d - α Δq + S_d - γ ∫sat(S_q)
#   u = Y_r θ̂ - K_D S_r,  dθ̂/dt = -Γ Y_rᵀ S_r   (physical: θ = D p, p = the bodies' masses and the frictions)
default:
  alpha: 4.0               # 1/s, seed 002 §4.1
  kappa: 2.0               # 1/s, seed 002 §4.1 (printed β)
  gamma: 10.0              # rad/s², seed 002 §4.1
  K_D: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # N m s/rad: the Panda's damping at 1 kHz (see pd.yaml)
  Gamma: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # 7 masses (kg), 7 frictions
  delta: 0.05              # rad/s: dt γ / δ = 0.2 at 1 kHz (SPEC §3.3)
  P: 0.01                  # Theorem 2 weight (estimator enhanced only)
  estimator: gradient      # Theorem 1
  initial_estimate: model  # from the estimated arm (from zero the unloaded arm falls before gravity is learnt)
  parametrization: physical
  adapt: true
