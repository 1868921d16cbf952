"""PyBullet simulation of a URDF arm (the Franka Panda) under joint-torque control against an optional plane.

The arm is the URDF written from its robot YAML
(:func:`~constrained_envs.robots.description.robot_urdf`: the published inertial
parameters in every link, fingers welded, the sphere tool the only collision
shape), loaded with the settings of SPEC §6: ``URDF_USE_INERTIA_FROM_FILE``
(PyBullet diagonalises each full tensor into principal axes), a fixed base,
zero link and joint damping, PyBullet's joint-speed cap lifted, the default
velocity motors disabled once and a torque sent every physics step.
``changeDynamics`` cannot set a centre of mass or a full tensor, so the YAML
reaches PyBullet through the URDF text, the same text pinocchio loads. The
viscous joint friction ``B`` is applied as ``−B dq`` with the velocity read at
the start of the step. PyBullet does not enforce joint limits under torque
control: the env does (termination ``joint_limit``).

Force sensing: the force/torque sensor on the robot YAML's ``sensor_joint``
(the wrist) reads the force of the flange on everything beyond it, in that
link's frame; :meth:`PandaSimulation.advance` returns the force the
environment exerts on the tool in the base frame, ``−R f_sensor + m g ẑ``, with
the weight of the sensed bodies (hand, fingers, tool and any payload)
compensated, but not their inertial force ``m a``. Frames: the URDF base frame
(m), gravity along −z.
"""

from __future__ import annotations

import math
import os
import tempfile
import weakref

import numpy as np
import pybullet

from constrained_envs.robots.constraint import TaskPlane
from constrained_envs.robots.description import TOOL_LINK, RobotDescription, mass_beyond, robot_urdf

_set_motors = pybullet.setJointMotorControlArray
_step_simulation = pybullet.stepSimulation
_get_joint_states = pybullet.getJointStates
_get_contact_points = pybullet.getContactPoints
_get_link_state = pybullet.getLinkState
_get_matrix = pybullet.getMatrixFromQuaternion
_TORQUE_CONTROL = pybullet.TORQUE_CONTROL
_NORMAL_FORCE = 9
#: Thickness (m) and in-plane half size (m) of the wall box.
WALL_THICKNESS = 0.1
WALL_HALF_SIZE = 0.6


def _disconnect(cid: int) -> None:
    if pybullet.isConnected(physicsClientId=cid):
        pybullet.disconnect(physicsClientId=cid)


class PandaSimulation:
    """The arm of ``desc`` with the physical plane ``surface`` (the tool-centre plane; its face lies one
    tool radius beyond; its growth offset is ignored) or none. ``dt`` physics step (s), ``friction`` the
    true viscous joint friction (n,, N m s/rad; default the YAML's), ``contact_friction`` the Coulomb μ of
    tool on surface, ``gui`` PyBullet's GUI."""

    def __init__(self, desc: RobotDescription, surface: TaskPlane | None, *, dt: float = 1e-3,
                 friction: np.ndarray | None = None, contact_friction: float = 0.0, gui: bool = False) -> None:
        if not math.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        self.desc, self.surface, self.dt = desc, surface, float(dt)
        self.n = desc.n
        b = np.asarray(desc.friction if friction is None else friction, dtype=float)
        if b.shape != (self.n,) or not np.all(np.isfinite(b)) or np.any(b < 0):
            raise ValueError(f"friction needs {self.n} finite entries >= 0, got {friction}")
        self._b = tuple(b.tolist())
        self._frictionless = not any(self._b)
        self._cid = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if self._cid < 0:
            raise RuntimeError("could not connect to PyBullet")
        self._finalizer = weakref.finalize(self, _disconnect, self._cid)
        self._kw = {"physicsClientId": self._cid}
        try:
            self._load(contact_friction)
        except BaseException:
            self.close()
            raise
        self._sensed_mass = mass_beyond(desc, desc.sensor_joint)
        self.payload_mass = 0.0
        self._sensed_weight = self._sensed_mass * desc.gravity
        self.reset(np.zeros(self.n), np.zeros(self.n))

    def _load(self, contact_friction: float) -> None:
        kw, desc = self._kw, self.desc
        with tempfile.TemporaryDirectory(prefix="constrained_robot_") as tmp:
            path = os.path.join(tmp, f"{desc.name}.urdf")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(robot_urdf(desc))
            body = pybullet.loadURDF(path, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE, **kw)
        self._body = body
        pybullet.setGravity(0.0, 0.0, -desc.gravity, **kw)
        pybullet.setTimeStep(self.dt, **kw)
        joints = {pybullet.getJointInfo(body, j, **kw)[1].decode(): j for j in range(pybullet.getNumJoints(body, **kw))}
        links = {pybullet.getJointInfo(body, j, **kw)[12].decode(): j for j in joints.values()}
        self._arm = tuple(joints[name] for name in desc.arm_joints)
        self._sensor = joints[desc.sensor_joint]
        self._tool = links[TOOL_LINK]
        self._links = links
        for link in (-1, *joints.values()):
            pybullet.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, **kw)
        pybullet.changeDynamics(body, -1, maxJointVelocity=math.inf, **kw)
        pybullet.setJointMotorControlArray(body, self._arm, pybullet.VELOCITY_CONTROL, forces=[0.0] * self.n, **kw)
        pybullet.enableJointForceTorqueSensor(body, self._sensor, True, **kw)
        pybullet.changeDynamics(body, self._tool, lateralFriction=contact_friction, rollingFriction=0.0,
                                spinningFriction=0.0, restitution=0.0, **kw)
        self._states = (*self._arm, self._sensor)
        self._surface_id = -1
        if self.surface is not None:
            self._surface_id = self._create_wall(self.surface)

    def _create_wall(self, plane: TaskPlane) -> int:
        kw = {"physicsClientId": self._cid}
        n = plane.unit_normal
        centre = (plane.distance + self.desc.tool.radius + WALL_THICKNESS / 2) * n
        # the box's local x axis along n
        axis = np.cross((1.0, 0.0, 0.0), n)
        s, c = np.linalg.norm(axis), float(n[0])
        quat = (0.0, 0.0, 0.0, 1.0) if s < 1e-12 else (*(axis / s * math.sin(math.atan2(s, c) / 2)),
                                                      math.cos(math.atan2(s, c) / 2))
        half = (WALL_THICKNESS / 2, WALL_HALF_SIZE, WALL_HALF_SIZE)
        col = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half, **kw)
        vis = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=(0.55, 0.6, 0.7, 1.0), **kw)
        wall = pybullet.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                                        basePosition=centre.tolist(), baseOrientation=quat, **kw)
        pybullet.changeDynamics(wall, -1, lateralFriction=1.0, rollingFriction=0.0, spinningFriction=0.0,
                                restitution=0.0, **kw)
        return wall

    # ------------------------------------------------------------------ state
    def reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Put the arm at ``(q, dq)`` (rad, rad/s) and refresh the contacts; forces read 0 until a step."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        if q.shape != (self.n,) or dq.shape != (self.n,) or not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            raise ValueError(f"reset state must be {self.n} finite angles and speeds, got q={q}, dq={dq}")
        for j, qi, wi in zip(self._arm, q.tolist(), dq.tolist()):
            pybullet.resetJointState(self._body, j, qi, wi, **self._kw)
        pybullet.performCollisionDetection(**self._kw)
        self._dq = dq.tolist()
        self._readings = (q.tolist(), self._dq, (0.0, 0.0, 0.0), 0.0)

    def set_contact_friction(self, mu: float) -> None:
        """The Coulomb coefficient μ (≥ 0) of tool on surface (``changeDynamics`` of the tool link)."""
        mu = float(mu)
        if not math.isfinite(mu) or mu < 0:
            raise ValueError(f"contact friction must be finite and >= 0, got {mu}")
        pybullet.changeDynamics(self._body, self._tool, lateralFriction=mu, **self._kw)

    def set_payload_mass(self, mass: float) -> None:
        """A point mass (kg) at the tool centre, in the simulation only (added to the tool link;
        the force sensor's weight compensation counts it)."""
        mass = float(mass)
        if not math.isfinite(mass) or mass < 0:
            raise ValueError(f"payload mass must be finite and >= 0 (kg), got {mass}")
        tool = self.desc.tool
        total = tool.mass + mass
        moment = 0.4 * tool.mass * tool.radius ** 2
        pybullet.changeDynamics(self._body, self._tool, mass=total, localInertiaDiagonal=(moment, moment, moment),
                                **self._kw)
        self.payload_mass = mass
        self._sensed_weight = (self._sensed_mass + mass) * self.desc.gravity

    def advance(self, tau: list[float]) -> tuple[list[float], list[float], tuple[float, float, float], float]:
        """One physics step under the joint torques ``tau`` (n floats, N m): the hot path.

        Applies ``tau − B dq`` and returns ``(q, dq, force, contact_f_n)`` after the step:
        joint angles and speeds (lists), the force (N, base frame) the environment
        exerts on the tool (weight-compensated wrist sensor) and the summed contact
        ``normalForce`` of tool and surface (N)."""
        cid, body = self._cid, self._body
        forces = tau if self._frictionless else [t - bi * wi for t, bi, wi in zip(tau, self._b, self._dq)]
        _set_motors(body, self._arm, _TORQUE_CONTROL, forces=forces, physicsClientId=cid)
        _step_simulation(cid)
        *arm, sensor = _get_joint_states(body, self._states, physicsClientId=cid)
        q = [s[0] for s in arm]
        dq = self._dq = [s[1] for s in arm]
        fx, fy, fz = sensor[2][:3]
        r = _get_matrix(_get_link_state(body, self._sensor, physicsClientId=cid)[5])
        force = (-(r[0] * fx + r[1] * fy + r[2] * fz), -(r[3] * fx + r[4] * fy + r[5] * fz),
                 -(r[6] * fx + r[7] * fy + r[8] * fz) + self._sensed_weight)
        fn = 0.0
        if self._surface_id >= 0:
            for c in _get_contact_points(body, self._surface_id, physicsClientId=cid):
                fn += c[_NORMAL_FORCE]
        self._readings = (q, dq, force, fn)
        return self._readings

    def readings(self) -> tuple[list[float], list[float], tuple[float, float, float], float]:
        """What :meth:`advance` returned last (after :meth:`reset`: the state, zero force and contact)."""
        return self._readings

    # ------------------------------------------------------------ model checks
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """PyBullet's ``calculateMassMatrix`` (n×n)."""
        return np.array(pybullet.calculateMassMatrix(self._body, [float(x) for x in q], **self._kw))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """PyBullet's ``calculateInverseDynamics``: ``M ddq + C dq + g`` (no friction), (n,)."""
        return np.array(pybullet.calculateInverseDynamics(self._body, [float(x) for x in q], [float(x) for x in dq],
                                                          [float(x) for x in ddq], **self._kw))

    def link_dynamics(self) -> list[tuple[str, float, tuple[float, float, float]]]:
        """``(link name, mass, local inertia diagonal)`` of every link as PyBullet holds them."""
        out = []
        for name, j in self._links.items():
            info = pybullet.getDynamicsInfo(self._body, j, **self._kw)
            out.append((name, float(info[0]), tuple(info[2])))
        return out

    # -------------------------------------------------------------- rendering
    def render(self, width: int = 320, height: int = 240, target: np.ndarray | None = None) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of arm, wall and tool seen from the side (20° off the wall
        plane, 25° down; TinyRenderer, headless); ``target`` (3,) is drawn as a small marker."""
        kw = self._kw
        if target is not None:
            if not hasattr(self, "_marker"):
                vis = pybullet.createVisualShape(pybullet.GEOM_SPHERE, radius=0.015, rgbaColor=(1.0, 0.6, 0.0, 1.0),
                                                 **kw)
                self._marker = pybullet.createMultiBody(baseMass=0.0, baseVisualShapeIndex=vis, **kw)
            pybullet.resetBasePositionAndOrientation(self._marker, [float(v) for v in target], (0, 0, 0, 1), **kw)
        view = pybullet.computeViewMatrixFromYawPitchRoll((0.3, 0.0, 0.4), 1.5, -20.0, -25.0, 0.0, 2, **kw)
        proj = pybullet.computeProjectionMatrixFOV(50.0, width / height, 0.1, 5.0, **kw)
        _, _, rgba, _, _ = pybullet.getCameraImage(int(width), int(height), view, proj,
                                                   renderer=pybullet.ER_TINY_RENDERER, **kw)
        return np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3])

    # --------------------------------------------------------------- lifetime
    @property
    def body_id(self) -> int:
        return self._body

    @property
    def client_id(self) -> int:
        return self._cid

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        self._finalizer()

    def __enter__(self) -> PandaSimulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["PandaSimulation"]
