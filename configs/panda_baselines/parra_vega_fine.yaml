# Gains of `parra_vega_fine` on the 7-joint Panda tasks (baselines/ndof/parra_vega_fine.py, SPEC §3.5):
#   dq_r = Q (dq_d,ind - α Δq_ind),  S = dq - dq_r,  u = Y_r θ̂ - K_s S + J_φᵀ λ_c,  dθ̂/dt = -Γ Y_rᵀ S
# with λ_c making the estimated arm's normal acceleration follow the stabiliser u_cs on the growth plane.
default:
  # Γ = 0.1 on every body's ten inertial parameters (the task's model error is on all bodies);
  # measured stable at 1 kHz (0.01 leaves a 5 mm offset on PandaFineMotion)
  Gamma: [
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 1: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 2: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 3: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 4: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 5: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 6: m, mc (3), I (6)
           0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 7: m, mc (3), I (6)
           0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]                  # frictions: known (0) on this task
  K_s: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # N m s/rad, as pd's damping (K_s dt / M_ii < 1 at 1 kHz)
  alpha: 10.0              # 1/s, seed 000 §6
  stabilizer: sliding      # seed 000 eq. (29)
  a: 10.0                  # 1/s, Baumgarte (eq. 27; stabilizer baumgarte only)
  b: 50.0
  gamma: 10.0              # 1/s, seed 000 §6
  rho: 10.0                # m/s^2: rho dt / boundary = 1 at 1 kHz (SPEC §3.5)
  boundary: 0.01           # m/s, seed 000 §6
  initial_theta: null
