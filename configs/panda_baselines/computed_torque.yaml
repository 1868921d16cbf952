# Gains of `computed_torque` on the 7-joint Panda tasks (baselines/ndof/classic.py, SPEC §3.1):
#   u = Y(q, dq, dq, ddq_d - K_V Δdq - K_P Δq) θ̂     (K_P in 1/s², K_V in 1/s: error dynamics, not torques)
default:
  K_P: 400.0   # poles -20, -20 (critically damped; a moderate choice, not from a paper)
  K_V: 40.0
PandaFineMotion:
  K_P: 60000.0 # seed 000 §6 (SPEC §4.3): poles -240, -250
  K_V: 490.0
