# Gains of `parra_vega_force` on the 7-joint Panda tasks (baselines/ndof/parra_vega_force.py, SPEC §3.4):
# the orthogonalised adaptive sliding-mode position-force controller of seed 001 with J_φ (1×7), Q (7×6).
# `stable` is used unless gain_set="paper" is asked for; the paper's β = 5 needs a force solved together
# with the torque (SPEC §3.4), which no sampled sensor gives.
PandaWallPolish: &wallpolish
  paper: &paper
    gamma1: 10.0          # seed 001 §6
    gamma2: 10.0          # seed 001 §6
    K_d: [30.0, 30.0, 30.0, 30.0, 3.0, 5.0, 0.5]   # N m s/rad: the Panda's damping at 1 kHz (see pd.yaml)
    beta: 5.0             # seed 001 §6
    # Γ = 0.1 on every body's ten inertial parameters (the task's model error is on all bodies);
    # measured stable at 1 kHz (0.01 leaves a 5 mm offset on PandaFineMotion)
    Gamma: [
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 1: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 2: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 3: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 4: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 5: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 6: m, mc (3), I (6)
             0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,   # body 7: m, mc (3), I (6)
             0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]                  # frictions: known (0) on this task
    alpha: 2.0            # seed 001 §6
    kappa: 2.0            # SPEC §4.1
    eta: 2.0              # seed 001 §6
    delta: 0.01           # seed 001 §6
    estimator: gradient   # seed 001 eq. (19)
    Gamma_w: 0.01         # eqs. (37)/(43) weight (unused by gradient)
    delta_w: 1.0          # N m (unused by gradient)
    force_feedthrough: true
    integrate_force_first: true
    initial_theta: null
  stable:
    <<: *paper
    beta: 0.05            # as on the planar arm: stable with a one-step-old force (SPEC §3.4)
default: *wallpolish
