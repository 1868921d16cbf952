# Gains of `pd` on the 7-joint Panda tasks (baselines/ndof/classic.py, SPEC §3.1):
#   u = -K_P Δq - K_D Δdq (+ ĝ(q) of the estimated arm if gravity_compensation)
# K_P in N m/rad, K_D in N m s/rad, one per joint (a scalar for all). Keys: a Panda task or `default`.
default:
  K_P: [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]   # the joint stiffnesses of Franka's own joint impedance example
  K_D: [50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0]         # its damping
  gravity_compensation: true   # the arm moves under gravity
