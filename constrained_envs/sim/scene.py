"""Bodies of the scene: the arm as loaded (SPEC §6), the physical surface and the visual-only markers.

A :class:`~constrained_envs.model.constraints.Constraint`'s ``φ`` is written for
the *tool centre*, so the physical surface lies ``tool_radius`` beyond the
constraint's zero set. The constraint's growth ``offset`` δ is a virtual
surface used by the controller and is ignored here.

Every visual of a surface is a thin slab just *behind* the motion plane (world
``y > 0``, the camera looks from ``y < 0``), so a sphere surface does not hide
the links that pass through its interior in 3-D.
"""

from __future__ import annotations

import math
import os
import tempfile

import pybullet

from constrained_envs.model.constraints import CircleConstraint, Constraint, PlaneConstraint
from constrained_envs.model.params import ArmParams

ARM_JOINTS = (0, 1)
ALL_JOINTS = (0, 1, 2)
TOOL_JOINT = 2
#: Link index of the optional payload.
PAYLOAD_LINK = 3
#: PyBullet's joint-speed cap (rad/s): none (its default, 100 rad/s, hides blow-ups).
MAX_JOINT_VELOCITY = math.inf

#: Thickness (m) of the wall box behind its face.
WALL_THICKNESS = 0.1
#: Half-extent (m) of the wall box along world y (both sides of the motion plane).
WALL_HALF_DEPTH = 0.5
#: Depth (m, world y) of the surface visual slab, and its centre behind the plane.
_VISUAL_HALF_DEPTH = 0.02
_VISUAL_Y = 0.07
#: World y (m) of markers: just in front of the motion plane.
MARKER_Y = -0.06
MARKER_RADIUS = 0.035

_SURFACE_RGBA = (0.55, 0.55, 0.6, 1.0)


def _about_minus_y(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation by ``angle`` about world (0, -1, 0).

    It maps the x-axis onto (cos a, 0, sin a): the motion-plane direction of angle a.
    """
    return (0.0, -math.sin(angle / 2), 0.0, math.cos(angle / 2))


def load_arm(cid: int, urdf: str, params: ArmParams, dt: float, payload_link: bool) -> int:
    """Load the arm's ``urdf`` into client ``cid`` with every setting of SPEC §6; its body id.

    Gravity ``params.g`` along −z, time step ``dt`` (s), a fixed base, inertia
    from the file, zero link and joint damping, PyBullet's joint-speed cap
    lifted, the default velocity motors disabled and the force/torque sensor
    of the tool joint enabled; ``payload_link`` when the URDF has one.
    """
    kw = {"physicsClientId": cid}
    # The URDF file is only needed while loading: write it into a private temporary directory.
    with tempfile.TemporaryDirectory(prefix="constrained_arm_") as tmp:
        path = os.path.join(tmp, "arm.urdf")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(urdf)
        body = pybullet.loadURDF(path, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE, **kw)
    pybullet.setGravity(0.0, 0.0, -params.g, **kw)
    pybullet.setTimeStep(dt, **kw)
    if pybullet.getConnectionInfo(**kw)["connectionMethod"] == pybullet.GUI:
        pybullet.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0, **kw)
        pybullet.resetDebugVisualizerCamera(2.2 * (params.l1 + params.l2), 0.0, 0.0, (0.0, 0.0, 0.0), **kw)
    for link in (-1, *ALL_JOINTS, *((PAYLOAD_LINK,) if payload_link else ())):
        pybullet.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, **kw)
    # The cap is one value for the whole multibody (btMultiBody::setMaxCoordinateVelocity).
    pybullet.changeDynamics(body, -1, maxJointVelocity=MAX_JOINT_VELOCITY, **kw)
    pybullet.setJointMotorControlArray(body, ARM_JOINTS, pybullet.VELOCITY_CONTROL, forces=(0.0, 0.0), **kw)
    pybullet.enableJointForceTorqueSensor(body, TOOL_JOINT, True, **kw)
    return body


def plane_pose(surface: PlaneConstraint, tool_radius: float) -> tuple[tuple, tuple]:
    """World position and orientation of the wall box of ``surface`` (its face lies
    ``tool_radius`` beyond the tool-centre plane)."""
    nx, nz = surface.normal
    centre = surface.distance + tool_radius + WALL_THICKNESS / 2
    return (centre * nx, 0.0, centre * nz), _about_minus_y(math.atan2(nz, nx))


def create_surface(cid: int, surface: Constraint, tool_radius: float, half_height: float) -> int:
    """Create the static body of ``surface`` in client ``cid`` and return its id.

    ``half_height`` (m) is the half length of a wall along the motion plane
    (choose it larger than the arm's reach).
    """
    if isinstance(surface, PlaneConstraint):
        pos, orn = plane_pose(surface, tool_radius)
        col = pybullet.createCollisionShape(
            pybullet.GEOM_BOX,
            halfExtents=(WALL_THICKNESS / 2, WALL_HALF_DEPTH, half_height),
            physicsClientId=cid,
        )
        vis = pybullet.createVisualShape(
            pybullet.GEOM_BOX,
            halfExtents=(WALL_THICKNESS / 2, _VISUAL_HALF_DEPTH, half_height),
            visualFramePosition=(0.0, _VISUAL_Y, 0.0),
            rgbaColor=_SURFACE_RGBA,
            physicsClientId=cid,
        )
    elif isinstance(surface, CircleConstraint):
        radius = surface.radius - tool_radius
        if radius <= 0:
            raise ValueError(
                f"CircleConstraint.radius {surface.radius} m must exceed tool_radius {tool_radius} m"
            )
        # A static sphere: its equator in the motion plane is the circle (SPEC §6:
        # meshes, boxes and cylinders give force artefacts while sliding).
        col = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius, physicsClientId=cid)
        vis = pybullet.createVisualShape(
            pybullet.GEOM_CYLINDER,
            radius=radius,
            length=2 * _VISUAL_HALF_DEPTH,
            visualFramePosition=(0.0, _VISUAL_Y, 0.0),
            visualFrameOrientation=(math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)),
            rgbaColor=_SURFACE_RGBA,
            physicsClientId=cid,
        )
        pos, orn = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
    else:
        raise TypeError(
            f"unsupported surface {type(surface).__name__}: expected PlaneConstraint, "
            "CircleConstraint or None"
        )
    return pybullet.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=pos,
        baseOrientation=orn,
        physicsClientId=cid,
    )


def create_marker(cid: int, rgba: tuple[float, float, float, float]) -> int:
    """A visual-only sphere (no collision shape), placed out of view."""
    vis = pybullet.createVisualShape(
        pybullet.GEOM_SPHERE, radius=MARKER_RADIUS, rgbaColor=rgba, physicsClientId=cid
    )
    return pybullet.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=vis,
        basePosition=(0.0, 100.0, 0.0),
        physicsClientId=cid,
    )


_MARKER_COLOURS = (
    (1.0, 0.6, 0.0, 1.0),
    (0.6, 0.0, 0.9, 1.0),
    (0.0, 0.8, 0.8, 1.0),
    (0.9, 0.9, 0.0, 1.0),
)


def marker_colour(index: int) -> tuple[float, float, float, float]:
    """Colour of the ``index``-th marker created in a simulation."""
    return _MARKER_COLOURS[index % len(_MARKER_COLOURS)]
