# Gains of `pd` on the 7-joint Panda tasks (baselines/ndof/classic.py, SPEC §3.1):
#   u = -K_P Δq - K_D Δdq (+ ĝ(q) of the estimated arm if gravity_compensation)
# K_P in N m/rad, K_D in N m s/rad, one per joint (a scalar for all). Keys: a Panda task or `default`.
# The Panda has no motor inertia in this model (Gaz et al. identify the link side): the distal joints are light
# (M_55, M_66, M_77 = 0.03, 0.066, 0.0067 kg m²), so Franka's own joint-impedance gains (which rely on the
# reflected rotor inertia) are unstable at 1 kHz here; these place every joint at a damping ratio 0.5-1.
default:
  K_P: [600.0, 600.0, 600.0, 600.0, 100.0, 100.0, 20.0]   # N m/rad: joints 1-4 at ~20 rad/s, 5-7 at 40-60 rad/s
  K_D: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # damping ratio 0.5-1; K_D dt / M_ii < 1 at 1 kHz (M_77 = 0.0067 kg m²)
  gravity_compensation: true   # the arm moves under gravity
