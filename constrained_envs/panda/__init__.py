"""The 7-joint Franka Panda in 3-D: tasks, references by inverse kinematics, the n-joint env and its loop.

Needs the ``panda`` extra (pinocchio, pink, daqp); importing this package
imports none of it (the modules do: :mod:`~constrained_envs.panda.tasks`,
:mod:`~constrained_envs.panda.env`). The IDs ``constrained_envs/Panda*-v0``
are registered by ``import constrained_envs``.
"""
