# PayloadTracking — seed 004 §4 (SPEC §4.4). SI units, joint angles in degrees.
arm:  # link 2 carries the load; no gravity in the horizontal motion plane
  {l1: 1.0, l2: 1.0, lc1: 0.5, lc2: 1.0, m1: 0.9, m2: 3.0, I1: 0.075, I2: 0.4, b1: 0.0, b2: 0.0, g: 0.0}
# estimate m2 = 1.9 kg, lc2 = 0.895 m, I2 = 0.378 kg m² gives the paper's (4.1, 1.9, 1.7) (SPEC §4.4)
model_error: {m2: -0.36666666666666664, lc2: -0.10499999999999998, I2: -0.05500000000000005}
duration: 2.0            # s: move 1 s, hold 1 s
reference: point_to_point  # point_to_point | sum_of_sines | line
q_start_deg: [0.0, 0.0]
q_goal_deg: [60.0, 90.0]
move_time: 1.0
line_start: [1.6, 0.4]   # m, Example 4 (our A)
line_goal: [0.4, 1.6]    # m (our B)
torque_limit: [150.0, 80.0]
force_limit: 200.0
transient_time: 1.0      # s: post-transient = the hold phase
max_tracking_error: 0.5  # m: farther from the reference ends the episode ("workspace")
max_joint_velocity: 30.0  # rad/s: faster ends it ("unstable")
tool_radius: 0.01        # m, the tool sphere
contact: {friction: 0.0, stiffness: null, damping: null, effective_mass: null}  # no surface: unused
reward: dense  # the variant the env computes: dense (training default) or clipped (constrained_envs/tasks/reward.py)
dense_reward:  # log(1 + e/scale) kernels, never flat: 1 mm / 0.5 N scales; contact bonus up to f_d (env docstring)
  {position: 1.0, position_scale: 0.001, surface: 1.0, surface_scale: 0.001, force: 1.0, force_scale: 0.5,
   contact: 1.0, effort: 0.05, collision: 1.0, discount: 0.99}
clipped_reward:  # the earlier reward: 1 cm of position error = 2 N of force error, clipped at 10 units;
  # a termination costs the worst per-step cost over the horizon of discount γ (SPEC §7)
  {position: 1.0, force: 1.0, effort: 0.05, collision: 1.0, position_scale: 0.01, force_scale: 2.0, clip: 10.0,
   discount: 0.99}
