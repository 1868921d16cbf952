# PandaFineMotion — seed 000 in 3-D on the 7-joint Franka Panda (constrained_envs/panda/tasks.py). SI units.
robot: panda
duration: 2.0               # s
transient_time: 1.0         # s
posture: [0.0, 0.3, 0.0, -1.9, 0.0, 2.2, 0.785]   # rad
torque_limit: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]   # N m
friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # N m s/rad
payload_mass: 0.0           # kg
model_error: {bodies: -0.1, friction: 0.0}         # -10 % on masses and inertias (seed 000)
normal: [1.0, 0.0, 0.0]     # the mirror's normal
distance: 0.55              # m, tool-centre plane of the mirror
dependent_joint: 3
clearance: 0.001            # m, glide 1 mm in front of the mirror (the growth plane)
path: {y0: 0.0, amplitude: 0.0, frequency: 0.0, z0: 0.35, speed: 0.08}   # m/s upward
start_offset_z: -0.03       # m: start on the growth plane 3 cm below p_d(0)
terminate_on_collision: true
force_limit: 150.0          # N
max_tracking_error: 0.3     # m
max_joint_velocity: 10.0    # rad/s
contact: {friction: 0.0}
reward: dense  # the variant the env computes: dense (training default) or clipped (constrained_envs/tasks/reward.py)
dense_reward:  # log(1 + e/scale) kernels, never flat (env docstring)
  {position: 1.0, position_scale: 0.001, surface: 1.0, surface_scale: 0.0002, force: 0.0, force_scale: 0.5,
   contact: 0.0, effort: 0.05, collision: 1.0, discount: 0.99}
clipped_reward:  # the earlier reward, clipped at 10 units
  {position: 1.0, force: 0.0, effort: 0.05, collision: 1.0, position_scale: 0.001, force_scale: 2.0,
   clip: 10.0, discount: 0.99}
