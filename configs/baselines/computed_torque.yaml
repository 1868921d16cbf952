# Gains of `computed_torque` (baselines/classic.py, SPEC §3.1):
#   u = Y(q, dq, dq, ddq_d - K_V Δdq - K_P Δq) θ̂,   θ̂ = estimated model (fixed)
# K_P in 1/s², K_V in 1/s (they set the error poles of the exact model:
# s² + K_V s + K_P); diagonal: a scalar or [joint 1, joint 2].

default:
  K_P: 400.0   # poles -20, -20 (critically damped; a moderate choice, not from a paper): SPEC §3.1 form
  K_V: 40.0    # poles -20, -20

FineMotion:
  K_P: 60000.0 # SPEC §3.1 / §4.3, seed 000 §6: poles -240, -250 -> K_P = 240·250 = 60000
  K_V: 490.0   # SPEC §3.1 / §4.3, seed 000 §6: K_V = 240 + 250 = 490
