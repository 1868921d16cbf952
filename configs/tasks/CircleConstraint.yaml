# CircleConstraint — seed 003 §V (SPEC §4.2). SI units, angles in degrees.
arm:  # point masses at the link ends (the printed D_ij); J1 = J2 = 0 (SPEC §4.2: J = 5 contradicts D_ij)
  {l1: 1.0, l2: 0.8, lc1: 1.0, lc2: 0.8, m1: 0.5, m2: 0.5, I1: 0.0, I2: 0.0, b1: 0.0, b2: 0.0, g: 9.81}
model_error: {m1: 0.25, m2: 0.25}  # the paper's controller needs no model; ±25 % for model-based comparisons
duration: 5.0            # s
q1_start_deg: -90.0      # q1(0)
q2_deg: 80.0             # q2 on the circle; r = sqrt(l1² + l2² + 2 l1 l2 cos 80°) ≈ 1.385 m
amplitude_deg: 52.5      # q1_d = -90° + 52.5° (1 - cos 1.26 t)
frequency: 1.26          # rad/s
desired_force: 27.7      # N: λ_d = 10 for ψ = x² + y² - r² is 2 r λ ≈ 27.7 N of normal force
torque_limit: [60.0, 60.0]  # N m (gravity ≤ 12 N m, force term ≈ 16 N m at joint 2)
force_limit: 150.0
transient_time: 1.0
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
