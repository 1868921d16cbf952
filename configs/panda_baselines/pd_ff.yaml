# Gains of `pd_ff` on the 7-joint Panda tasks (baselines/ndof/classic.py, SPEC §3.1):
#   u = Y(q, dq, dq_d, ddq_d) θ̂ - K_P Δq - K_D Δdq
# K_P in N m/rad, K_D in N m s/rad, one per joint. Keys: a Panda task or `default`.
default:
  K_P: [600.0, 600.0, 600.0, 600.0, 100.0, 100.0, 20.0]   # N m/rad: joints 1-4 at ~20 rad/s, 5-7 at 40-60 rad/s
  K_D: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # damping ratio 0.5-1; K_D dt / M_ii < 1 at 1 kHz (M_77 = 0.0067 kg m²)
