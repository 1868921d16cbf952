# Gains of the Slotine-Li adaptive controller `slotine_li` (baselines/slotine_li.py, SPEC §3.2):
#   s = Δdq + Λ Δq,  u = Y(q, dq, dq_r, ddq_r) θ̂ - K_D s,  dθ̂/dt = -Γ Yᵀ s
# Lambda in 1/s, K_D in N m s/rad, K_P in N m/rad (used only with sliding: false),
# Gamma: the gain itself (the paper's Γ⁻¹), scalar or 7 entries in THETA_NAMES order.
# θ̂ starts at the task's estimated model. Explicit Euler at 1 ms goes unstable
# for Γ ≳ 1000 I on PayloadTracking (SPEC §3.2).
# Every entry sets every gain (baselines/gains.py::SlotineLiGains); the task
# entries take the default block through the YAML merge key `<<: *default` and
# override some of it.

default: &default
  Lambda: 10.0   # SPEC §3.2 form; a moderate slope for any task (not from a paper)
  K_D: 100.0     # SPEC §3.2 form; moderate damping (not from a paper)
  K_P: 800.0     # only for sliding: false; seed 004 Example 1 value (SPEC §4.4)
  Gamma: 5.0     # SPEC §4.3 / seed 000 §6 comparison value Γ = 5 I
  k: 0.0         # robust term k sat(s/Φ) off (seed 004 §2.3.3)
  Phi: 0.05      # rad/s, its boundary layer (used only with k > 0)
  adapt: true    # integrate θ̂
  sliding: true  # SPEC §3.2 (seed 004 eq. 7)
  space: joint   # SPEC §3.2
  initial_theta: null  # θ̂(0) = the task's estimated model (SPEC §3)

PayloadTracking:
  <<: *default
  Lambda: 30.0   # SPEC §4.4 / seed 004 Example 2: Λ = 30 I (?); 5 I is the variant with K_D Λ = K_P (0.12° in the paper)
  K_D: 160.0     # SPEC §4.4 / seed 004 Examples 1-2: K_D = 160 I
  K_P: 800.0     # SPEC §4.4 / seed 004 Example 1: the "adaptive without sliding surface" controller (c) is this entry with sliding: false
  Gamma: 50.0    # SPEC §4.4: Γ not given by seed 004; one value chosen, not tuned per controller. SPEC's numpy
                 # reference needs Γ ≈ 15/50/80 I for 0.5°/0.08°/0.12°; 50 I is the value of the headline
                 # sliding-surface result (Example 2). Measured here (tests/test_baselines_free_tracking.py):
                 # no sliding 0.20°, sliding Λ=30 0.079°, Λ=5 0.16° (PD 7.1°, PD+FF 3.0°).

FineMotion:
  <<: *default
  Lambda: 30.0   # SPEC §4.3 reference comparison (seed 000 §6 via seed 004): Λ = 30
  K_D: 160.0     # SPEC §4.3: K_D = 160
  Gamma: 5.0     # SPEC §4.3 / seed 000 §6: Γ = 5 I

FreeMotion:
  <<: *default
  Lambda: 4.0    # SPEC §4.4: Slotine-Li comparison with Λ = α = 4 (seed 002 §4.1)
  K_D: 10.0      # seed 002 §4.1: K_d = 10 (same damping as parra_vega_free)
  Gamma: 6.0     # seed 002 §4.1: Γ⁻¹ = 6 (SPEC §3.3: the gain is 6 I)
