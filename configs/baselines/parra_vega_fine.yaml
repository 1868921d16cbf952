# parra_vega_fine: adaptive fine-motion controller with constraint
# stabilisation on a growth surface (seed 000; SPEC §3.5). Gain fields:
# baselines/gains.py::ParraVegaFineGains. One set: the paper's
# values are stable in both the ideal simulation and PyBullet (SPEC §3.5).
FineMotion: &finemotion
  # seed 000 §6: Gamma = 5 I on the uncertain masses/inertias (theta1..theta5);
  # the arm has no joint friction (b1, b2 known = 0, not adapted)
  Gamma: [5.0, 5.0, 5.0, 5.0, 5.0, 0.0, 0.0]
  K_s: [50.0, 10.0]       # seed 000 §6: K_s = diag(50, 10)
  alpha: 10.0             # seed 000 §6
  # seed 000 §5-6: the sliding-mode stabiliser (eq. 29) is the paper's
  # proposal; Baumgarte (eq. 27, a = 10, b = 50) leaves the growth surface by
  # ~9.4 mm (SPEC §3.5; 9.4 mm also in the ideal simulation)
  stabilizer: sliding
  a: 10.0                 # seed 000 §6 (Baumgarte, eq. 27)
  b: 50.0                 # seed 000 §6 (Baumgarte, eq. 27)
  gamma: 10.0             # seed 000 §6 (sliding surface S_cs = dphi + gamma phi)
  # rho is not given by seed 000; SPEC §3.5: rho * dt / boundary <~ 2 at 1 kHz,
  # 10-20 works (1.9 / 0.45 mm from the growth surface), 30 chatters
  rho: 20.0
  boundary: 0.01          # seed 000 §6: boundary layer 0.01
  initial_theta: null     # θ̂(t0) = the task's estimated model (SPEC §3)
default: *finemotion
