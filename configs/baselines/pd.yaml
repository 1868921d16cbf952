# Gains of the joint PD controller `pd` (baselines/classic.py, SPEC §3.1):
#   u = -K_P Δq - K_D Δdq (+ Ĝ(q) of the estimated model if gravity_compensation)
# K_P in N m/rad, K_D in N m s/rad; diagonal: a scalar or [joint 1, joint 2].
# Keys: a task name or `default` (baselines/base.py).

default:
  K_P: 800.0                   # seed 004 Example 1 (SPEC §4.4), reused as a generic stiffness
  K_D: 160.0                   # seed 004 Example 1 (SPEC §4.4)
  gravity_compensation: true   # SPEC §3.1 "(+ Ĝ(q))": the WallPolish/FineMotion/Circle/FreeMotion arms move in a vertical plane

PayloadTracking:
  K_P: 800.0                   # SPEC §4.4 / seed 004 Example 1: K_P = 800 I (controller a)
  K_D: 160.0                   # SPEC §4.4 / seed 004 Example 1: K_D = 160 I
  gravity_compensation: false  # seed 004 controller (a) is a plain PD (g = 0 in that plane, SPEC §4.4)
