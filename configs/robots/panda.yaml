# Franka Emika Panda (7 joints) with a rigid sphere tool on the hand: the one source of the Panda's
# parameters. constrained_envs.robots.panda applies them to the URDF that ships in the pybullet wheel
# (pybullet_data franka_panda/panda.urdf, whose inertials are placeholders: every link 0.1 kg m^2);
# PyBullet and pinocchio both load the URDF written from this file, so simulator and model agree by
# construction (tests/test_panda_model.py checks it at 1e-9).
#
# Inertial parameters of links 1-7: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
# "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using
# Penalty-Based Optimization", IEEE Robotics and Automation Letters 4(4):4147-4154, 2019,
# supplementary material, Tables VIII (mass, centre of mass) and IX (inertia about the centre of mass),
# as listed in the authors' public code (FrankaEmikaPandaDynModel, matlab/ConvertDynPars2VREP).
# Link 1's centre-of-mass z is 0 as published (it is not identifiable: no joint torque depends on it).
# Frames: the Craig (modified) DH frames of `kinematics`, which are the URDF's link frames.
# The hand, the fingers and the fixed base link were not identified by Gaz et al.: their values are
# those of Franka's franka_description (franka_ros, robots/common/inertial.yaml; hand 0.73 kg).
# Inertia tensors are [xx, xy, xz, yy, yz, zz] in kg m^2 about the centre of mass, axes of the link frame;
# centres of mass in m in the link frame; masses in kg.
name: panda
urdf:
  package: pybullet_data
  path: franka_panda/panda.urdf
base_link: panda_link0
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
# The prismatic finger joints are welded at this opening (m along their axis): fingers fixed.
fixed_joints:
  panda_finger_joint1: 0.0
  panda_finger_joint2: 0.0
gravity: 9.81                       # m/s^2 along -z of the base frame
# Franka's published kinematics (modified DH, joint i: rotate alpha[i] about x, translate a[i] along x,
# translate d[i] along z, rotate q_i about z); the flange is d_flange further along z of link 7.
kinematics:
  a: [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]
  d: [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]
  alpha: [0.0, -1.5707963267948966, 1.5707963267948966, 1.5707963267948966, -1.5707963267948966,
          1.5707963267948966, 1.5707963267948966]
  d_flange: 0.107
# Franka's datasheet limits (the URDF's soft limits, velocity and effort).
limits:
  position_lower: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]   # rad
  position_upper: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]         # rad
  velocity: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]                          # rad/s
  torque: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]                                # N m
# Viscous joint friction (N m s/rad) of the nominal arm; a task may set its own.
friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
inertial:
  panda_link0:
    source: franka_description
    mass: 0.629769
    com: [-0.041018, -0.00014, 0.049974]
    inertia: [0.00315, 8.2904e-07, 0.00015, 0.00388, 8.2299e-06, 0.004285]
  panda_link1:
    source: Gaz2019
    mass: 4.970684
    com: [3.875e-03, 2.081e-03, 0.0]
    inertia: [7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03]
  panda_link2:
    source: Gaz2019
    mass: 0.646926
    com: [-3.141e-03, -2.872e-02, 3.495e-03]
    inertia: [7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02]
  panda_link3:
    source: Gaz2019
    mass: 3.228604
    com: [2.7518e-02, 3.9252e-02, -6.6502e-02]
    inertia: [3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02]
  panda_link4:
    source: Gaz2019
    mass: 3.587895
    com: [-5.317e-02, 1.04419e-01, 2.7454e-02]
    inertia: [2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02]
  panda_link5:
    source: Gaz2019
    mass: 1.225946
    com: [-1.1953e-02, 4.1065e-02, -3.8437e-02]
    inertia: [3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03]
  panda_link6:
    source: Gaz2019
    mass: 1.666555
    com: [6.0149e-02, -1.4117e-02, -1.0517e-02]
    inertia: [1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03]
  panda_link7:
    source: Gaz2019
    mass: 7.35522e-01
    com: [1.0517e-02, -4.252e-03, 6.1597e-02]
    inertia: [1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03]
  panda_link8:                      # the flange frame, no body of its own
    source: massless
    mass: 0.0
    com: [0.0, 0.0, 0.0]
    inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  panda_hand:
    source: franka_description
    mass: 0.73
    com: [-0.01, 0.0, 0.03]
    inertia: [0.001, 0.0, 0.0, 0.0025, 0.0, 0.0017]
  panda_leftfinger:
    source: franka_description
    mass: 0.015
    com: [0.0, 0.0, 0.0]
    inertia: [2.375e-06, 0.0, 0.0, 2.375e-06, 0.0, 7.5e-07]
  panda_rightfinger:
    source: franka_description
    mass: 0.015
    com: [0.0, 0.0, 0.0]
    inertia: [2.375e-06, 0.0, 0.0, 2.375e-06, 0.0, 7.5e-07]
  panda_grasptarget:                # a frame between the fingertips, no body of its own
    source: massless
    mass: 0.0
    com: [0.0, 0.0, 0.0]
    inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
# The rigid tool: a solid sphere (uniform density) fixed to `parent`, its centre at `position` (m, parent
# frame). It is the arm's only collision shape: the links carry visuals only.
tool:
  parent: panda_hand
  position: [0.0, 0.0, 0.12]
  radius: 0.02                      # m
  mass: 0.2                         # kg
# The wrist force/torque sensor: the fixed joint between the flange and the hand. It reads the contact
# force plus the weight of everything beyond it (hand, fingers, tool: compensated from the masses above).
sensor_joint: panda_hand_joint
