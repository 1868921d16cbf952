# FineMotion — seed 000 §6 (SPEC §4.3). SI units.
arm:  # the link values of SPEC §4.1
  {l1: 1.0, l2: 0.8, lc1: 0.42, lc2: 0.57, m1: 10.0, m2: 7.0, I1: 0.2, I2: 0.1, b1: 0.0, b2: 0.0, g: 9.81}
model_error: {m1: -0.1, m2: -0.1, I1: -0.1, I2: -0.1}  # "-10 % error on masses and inertias"
duration: 2.0            # s
mirror_x: 1.2            # m, tool-centre plane of the mirror face
growth_offset: 0.001     # m, δ: the growth surface lies 1 mm in front of the mirror
path_start_z: 0.0        # m: the geometry of the SPEC §3.5 reference measurements
path_speed: 0.16         # m/s
start_offset_z: -0.1     # m, start on the growth surface with ΔZ = -0.1 m
dependent_joint: 1
elbow: 1
terminate_on_collision: true
torque_limit: [300.0, 150.0]
force_limit: 200.0
transient_time: 0.5
contact: {friction: 0.0, stiffness: null, damping: null, effective_mass: null}  # hard contact, μ = 0 (the tool should never touch)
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
