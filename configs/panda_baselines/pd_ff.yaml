# Gains of `pd_ff` on the 7-joint Panda tasks (baselines/ndof/classic.py, SPEC §3.1):
#   u = Y(q, dq, dq_d, ddq_d) θ̂ - K_P Δq - K_D Δdq
# K_P in N m/rad, K_D in N m s/rad, one per joint. Keys: a Panda task or `default`.
default:
  K_P: [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]   # as pd (Franka's joint impedance example)
  K_D: [50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0]
