# Gains of `slotine_li` on the 7-joint Panda tasks (baselines/ndof/slotine_li.py, SPEC §3.2):
#   s = Δdq + Λ Δq,  u = Y(q, dq, dq_r, ddq_r) θ̂ - K_D s,  dθ̂/dt = -Γ Yᵀ s
# Lambda in 1/s, K_D in N m s/rad (one per joint or one for all), K_P in N m/rad (sliding: false only),
# Gamma: one for all 77 entries of θ (10 inertial parameters per body, then 7 frictions) or 77 entries.
# Γ on the Panda: the unknown is a payload on the tool (seed 004's unknown load) and the joint friction;
# the six inner bodies are known. Adapting all 77 entries with one Γ is unstable at 1 kHz from a wrong start
# (Γ = 1: |s| = Λ |Δq| ≈ 2 rad/s drives the last body's mass down by 0.4 kg per 10 ms and saturates the wrist;
# body 7 at Γ = 3 diverges from PandaFreeMotion's wrong start, 0.3 tracks the payload less well: 1 was kept),
# so Γ adapts body 7's mass (kg per unit drive), first moments and inertias, and the seven frictions.
default: &default
  Lambda: 20.0
  K_D: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # N m s/rad (as pd's damping: K_D dt / M_ii < 1 at 1 kHz)
  K_P: [600.0, 600.0, 600.0, 600.0, 100.0, 100.0, 20.0]  # only for sliding: false (as pd)
  Gamma: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 1: m, mc (3), I (6) about the joint frame
          0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 2
          0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 3
          0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 4
          0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 5
          0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,   # body 6
          1.0, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,   # body 7 with hand, tool and payload
          1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]                  # viscous frictions b1..b7
  k: 0.0
  Phi: 0.05
  adapt: true
  sliding: true
  space: joint
  initial_theta: null
PandaFineMotion:
  <<: *default
  Lambda: 30.0     # seed 000's comparison (SPEC §4.3): Λ = 30 (K_D as default: the Panda's 1 kHz limit)
