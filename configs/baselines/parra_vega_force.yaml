# parra_vega_force: Parra-Vega & Arimoto orthogonalised adaptive sliding-mode
# position-force controller (seed 001 eqs. 10-19; SPEC §3.4). Gain fields:
# baselines/gains.py::ParraVegaForceGains. `stable` is used unless
# gain_set="paper" is asked for.
#
# Why the paper's set is unstable outside the ideal simulation (SPEC §3.4,
# re-measured in tests/test_baselines_constrained_ideal_sim.py): the J_phi^+T * dlambda
# term of ddq_r, applied through H_hat, closes an algebraic force loop of gain
# ~ beta * m_n * H_hat/H ~ 38 at beta = 5 (m_n ~ 6 kg). The papers' DAE solves
# the force together with the torque, and there beta = 5 converges (force
# error 0.13 mN after 3 s, max |S_qp| 1.66e-3, max |S_qF| 3.45e-4). With a
# force sampled one physics step earlier (any sensor, and PyBullet) beta = 5
# diverges within 6 steps; beta = 0.05 with the feed-through (force error RMS
# 3.7 mN after 3 s, z error RMS 0.94 mm), or beta = 0.2 without it
# (force_feedthrough: false; 3.5 mN), converge.
WallPolish: &wallpolish
  paper: &paper
    gamma1: 10.0          # seed 001 §6: gamma_i = 10 (SPEC §4.1)
    gamma2: 10.0          # seed 001 §6
    K_d: 10.0             # seed 001 §6: K_dj = 10
    beta: 5.0             # seed 001 §6: beta = 5 (only stable with an algebraic force)
    # seed 001 §6: Gamma = 12 on the uncertain masses/inertias (theta1..theta5);
    # the arm has no joint friction, so b1, b2 are known (0) and not adapted
    Gamma: [12.0, 12.0, 12.0, 12.0, 12.0, 0.0, 0.0]
    alpha: 2.0            # seed 001 §6: alpha = eta = 2
    kappa: 2.0            # not given in seed 001; SPEC §4.1 takes 2
    eta: 2.0              # seed 001 §6
    delta: 0.01           # seed 001 §6: sat(s) = s/(|s| + 0.01); needs >= 1 kHz (SPEC §3.4)
    estimator: gradient   # seed 001 eq. (19)
    Gamma_w: 0.01         # eqs. (37)/(43) weight, not given by seed 001 (unused by gradient); 0.01-0.1 stable
    delta_w: 1.0          # N m, vss estimator's boundary layer (unused by gradient)
    force_feedthrough: true
    integrate_force_first: true  # the newest force sample enters the force integral at once
    initial_theta: null   # θ̂(t0) = the task's estimated model (SPEC §3)
  stable:
    <<: *paper
    beta: 0.05            # SPEC §3.4: largest measured beta stable with a one-step-old force
default: *wallpolish
