"""The papers' controllers written once for any number of joints, against the robot seam (SPEC §3 in n joints).

The Panda tasks use these (``make_controller(name, task="PandaWallPolish")``);
the planar tasks keep the plain-float specialisations of :mod:`baselines`
(≤ 8 µs per call), which are tested to give the same torques as these at 1e-12.
numpy only (a Panda context brings its pinocchio arm).
"""
