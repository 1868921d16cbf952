# FreeMotion — seed 002 §4.1 (SPEC §4.4). SI units.
arm:  # m1, m2 from the paper; lengths of SPEC §4.1, uniform links (lc = l/2, I = m l²/12), b = (2, 2): our choice
  {l1: 1.0, l2: 0.8, lc1: 0.5, lc2: 0.4, m1: 4.0, m2: 2.0, I1: 0.3333333333333333, I2: 0.10666666666666667, b1: 2.0, b2: 2.0, g: 9.81}
model_error: {m1: 0.25, m2: 0.25, I1: 0.25, I2: 0.25, b1: 0.25, b2: 0.25}  # for model-based comparisons; the paper's controller starts its estimates at zero
duration: 10.0           # s
offset: [0.0, 0.0]
amplitude: [1.0, 1.0]
frequency: [1.0, 1.0]
phase: [1.5707963267948966, 0.0]   # q1_d = cos t, q2_d = sin t
initial_q: [0.5, 0.5]    # rad, wrong initial conditions
torque_limit: [150.0, 60.0]
force_limit: 200.0
max_tracking_error: 2.0  # m: the start is far from the reference
transient_time: 2.0
max_joint_velocity: 30.0  # rad/s: faster ends the episode ("unstable")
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
