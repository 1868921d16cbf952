# PandaFreeMotion — seeds 002 / 004 on the 7-joint Franka Panda (constrained_envs/panda/tasks.py). SI units.
robot: panda
duration: 4.0               # s
transient_time: 2.0         # s
posture: [0.0, 0.3, 0.0, -1.9, 0.0, 2.2, 0.785]   # rad: q_d = posture + amplitude sin(frequency t)
torque_limit: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]   # N m
friction: [1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.3]     # N m s/rad, true viscous joint friction (seed 002)
payload_mass: 0.0           # kg on the tool (seed 004's unknown load: the payload scenario of the reproduction)
model_error: {bodies: 0.0, friction: -1.0}        # the controllers do not know the friction
amplitude: [0.4, 0.3, 0.4, 0.3, 0.5, 0.4, 0.5]   # rad
frequency: [1.0, 1.2, 0.9, 1.1, 1.3, 1.0, 1.4]   # rad/s
start_offset: [0.1, -0.1, 0.1, 0.1, -0.1, 0.1, -0.1]   # rad: a wrong start
force_limit: 150.0          # N
max_tracking_error: 0.5     # m
max_joint_velocity: 10.0    # rad/s
contact: {friction: 0.0}
reward: dense  # the variant the env computes: dense (training default) or clipped (constrained_envs/tasks/reward.py)
dense_reward:  # log(1 + e/scale) kernels, never flat (env docstring)
  {position: 1.0, position_scale: 0.001, surface: 0.0, surface_scale: 0.001, force: 0.0, force_scale: 0.5,
   contact: 0.0, effort: 0.05, collision: 1.0, discount: 0.99}
clipped_reward:  # the earlier reward, clipped at 10 units
  {position: 1.0, force: 0.0, effort: 0.05, collision: 1.0, position_scale: 0.01, force_scale: 2.0,
   clip: 10.0, discount: 0.99}
