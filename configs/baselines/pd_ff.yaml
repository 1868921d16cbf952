# Gains of PD + full-dynamics feed-forward `pd_ff` (baselines/classic.py, SPEC §3.1, seed 004 eq. 3):
#   u = Y(q, dq, dq_d, ddq_d) θ̂ - K_P Δq - K_D Δdq,   θ̂ = estimated model (fixed)
# K_P in N m/rad, K_D in N m s/rad; diagonal: a scalar or [joint 1, joint 2].

default:
  K_P: 800.0   # seed 004 Example 1 (SPEC §4.4), reused as a generic stiffness
  K_D: 160.0   # seed 004 Example 1 (SPEC §4.4)

PayloadTracking:
  K_P: 800.0   # SPEC §4.4 / seed 004 Example 1: K_P = 800 I (controller b)
  K_D: 160.0   # SPEC §4.4 / seed 004 Example 1: K_D = 160 I
