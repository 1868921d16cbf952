# WallPolish — seed 001 §6 (SPEC §4.1). SI units.
arm:  # link values of seed 000 (m2 = 7 is OCR-ambiguous); tool folded into link 2
  {l1: 1.0, l2: 0.8, lc1: 0.42, lc2: 0.57, m1: 10.0, m2: 7.0, I1: 0.2, I2: 0.1, b1: 0.0, b2: 0.0, g: 9.81}
model_error: {m1: 0.25, m2: 0.25, I1: 0.25, I2: 0.25}  # "25 % parameter error" on masses and inertias
duration: 6.0            # s (the paper shows 6-8 s)
wall_x: 1.2              # m, tool-centre plane of the wall (SPEC §4.1 reference geometry)
path_start_z: -0.35      # m, z_d(0)
path_speed: 0.25         # m/s, "polishes the wall in the Z direction at 0.25 m/s"
start_offset_z: -0.2     # m, start in contact with ΔZ = -0.2 m
force_mean: 20.0         # N, λ_d = 20 + 5 sin t
force_amplitude: 5.0     # N
force_frequency: 1.0     # rad/s
dependent_joint: 1       # q2 dependent: |J_dep| = 0.8|s12| >= 0.33 on the path (SPEC §2)
elbow: 1                 # q2 > 0
torque_limit: [300.0, 150.0]  # N m; gravity alone needs ~130 N m at joint 1 (SPEC §7)
force_limit: 200.0       # N, judged on the env-step-averaged normal force (SPEC §7)
transient_time: 3.0      # s, α = κ = 2 give e^{-2t} convergence from 0.2 m
contact: {friction: 0.0, stiffness: null, damping: null, effective_mass: null}  # hard contact, μ = 0
max_tracking_error: 0.5  # m: farther from the reference ends the episode ("workspace")
max_joint_velocity: 30.0  # rad/s: faster ends it ("unstable")
tool_radius: 0.01        # m, the tool sphere
reward: dense  # the variant the env computes: dense (training default) or clipped (constrained_envs/tasks/reward.py)
dense_reward:  # log(1 + e/scale) kernels, never flat: 1 mm / 0.5 N scales; contact bonus up to f_d (env docstring)
  {position: 1.0, position_scale: 0.001, surface: 1.0, surface_scale: 0.001, force: 1.0, force_scale: 0.5,
   contact: 1.0, effort: 0.05, collision: 1.0, discount: 0.99}
clipped_reward:  # the earlier reward: 1 cm of position error = 2 N of force error, clipped at 10 units;
  # a termination costs the worst per-step cost over the horizon of discount γ (SPEC §7)
  {position: 1.0, force: 1.0, effort: 0.05, collision: 1.0, position_scale: 0.01, force_scale: 2.0, clip: 10.0,
   discount: 0.99}
