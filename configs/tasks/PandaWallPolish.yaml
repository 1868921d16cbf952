# PandaWallPolish — seed 001 in 3-D on the 7-joint Franka Panda (constrained_envs/panda/tasks.py). SI units.
robot: panda                # configs/robots/panda.yaml
duration: 6.0               # s
transient_time: 3.0         # s
posture: [0.0, 0.3, 0.0, -1.9, 0.0, 2.2, 0.785]   # rad, the posture reference (redundancy)
torque_limit: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]   # N m, Franka's datasheet
friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # N m s/rad, true viscous joint friction
payload_mass: 0.0           # kg on the tool, simulation only
model_error: {bodies: 0.25, friction: 0.0}         # "25 % parameter error" on every body's inertial parameters
normal: [1.0, 0.0, 0.0]     # the wall's normal (robot on the side x < distance)
distance: 0.55              # m, tool-centre plane x = 0.55
dependent_joint: 3          # joint 4 (the elbow) solves J_phi dq = 0
path: {y0: 0.0, amplitude: 0.1, frequency: 0.5, z0: 0.35, speed: 0.03}   # m, rad/s, m/s
start_offset_z: -0.05       # m: start in contact 5 cm below p_d(0)
force_mean: 10.0            # N, f_d = 10 + 2.5 sin t
force_amplitude: 2.5        # N
force_frequency: 1.0        # rad/s
force_limit: 150.0          # N, env-step-averaged normal force
max_tracking_error: 0.3     # m ("workspace")
max_joint_velocity: 10.0    # rad/s ("unstable")
contact: {friction: 0.0}
reward: dense  # the variant the env computes: dense (training default) or clipped (constrained_envs/tasks/reward.py)
dense_reward:  # log(1 + e/scale) kernels, never flat (env docstring)
  {position: 1.0, position_scale: 0.001, surface: 1.0, surface_scale: 0.001, force: 1.0, force_scale: 0.5,
   contact: 1.0, effort: 0.05, collision: 1.0, discount: 0.99}
clipped_reward:  # the earlier reward, clipped at 10 units
  {position: 1.0, force: 1.0, effort: 0.05, collision: 1.0, position_scale: 0.01, force_scale: 2.0, clip: 10.0,
   discount: 0.99}
