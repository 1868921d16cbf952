"""PyBullet simulation of the planar 2-link arm against an optional surface.

One raw ``pybullet`` client per instance (``physicsClientId=``; the
``BulletClient`` wrapper costs ~22 % per call, SPEC §6). Every setting of SPEC §6
is applied: ``URDF_USE_INERTIA_FROM_FILE``, a fixed base, zero link/joint
damping, default velocity motors disabled once, a joint torque sent every
physics step, ``setTimeStep(dt)`` and a force/torque sensor on the fixed tool
joint. PyBullet's joint-speed cap (``maxJointVelocity``, default 100 rad/s,
which silently clamps a diverging arm) is lifted, so the readings are the true
speeds and callers judge them. Viscous joint friction ``B0 = diag(b1, b2)`` of the model is applied as
``-B0 dq`` with the joint velocity read at the start of the step (PyBullet's
own joint damping stays 0). Frames: see :mod:`constrained_envs.sim.urdf`.
"""

from __future__ import annotations

import math
import weakref

import numpy as np
import pybullet

from constrained_envs.model.constraints import Constraint, PlaneConstraint
from constrained_envs.model.dynamics import mass_matrix
from constrained_envs.model.params import ArmParams
from constrained_envs.sim.contact import ContactModel
from constrained_envs.sim.render import PlaneCamera
from constrained_envs.sim.scene import (
    ALL_JOINTS,
    ARM_JOINTS,
    PAYLOAD_LINK,
    TOOL_JOINT,
    create_surface,
    load_arm,
    plane_pose,
)
from constrained_envs.sim.urdf import arm_urdf

# Hot-path functions bound once (attribute look-ups on the module cost ~50 ns each).
_set_motors = pybullet.setJointMotorControlArray
_step_simulation = pybullet.stepSimulation
_get_joint_states = pybullet.getJointStates
_get_contact_points = pybullet.getContactPoints
_TORQUE_CONTROL = pybullet.TORQUE_CONTROL

#: Hard frictionless contact (the default of :class:`ArmSimulation`).
DEFAULT_CONTACT = ContactModel()

#: Index of ``normalForce`` in a ``getContactPoints`` entry.
_NORMAL_FORCE = 9


_cos, _sin = math.cos, math.sin


def _read_only(values: tuple[float, ...]) -> np.ndarray:
    a = np.array(values)
    a.flags.writeable = False
    return a


def _disconnect(cid: int) -> None:
    if pybullet.isConnected(physicsClientId=cid):
        pybullet.disconnect(physicsClientId=cid)


class ArmSimulation:
    """PyBullet arm with the tool as its only collision shape.

    ``surface`` is the *real* surface (a ``PlaneConstraint`` becomes a static
    box, a ``CircleConstraint`` a static sphere centred on joint 1's axis,
    ``None`` nothing); its growth ``offset`` is ignored. ``tool_mass`` (kg,
    default 0: PyBullet accepts a massless tool) is split off the model's link 2
    exactly; with a massive tool :meth:`tool_force` removes the tool weight
    but not the tool's inertial force ``m_t a``.

    ``payload_position`` (m from joint 2 along link 2, default ``None``: no
    payload link) adds a massless point-mass link on link 2 (before the force
    sensor) whose mass :meth:`set_payload_mass` sets. Scenario hooks:
    :meth:`set_contact`, :meth:`set_surface`, :meth:`set_payload_mass`.
    """

    def __init__(
        self,
        params: ArmParams,
        surface: Constraint | None,
        *,
        dt: float = 1e-3,
        tool_radius: float = 0.01,
        contact: ContactModel = DEFAULT_CONTACT,
        gui: bool = False,
        tool_mass: float = 0.0,
        payload_position: float | None = None,
    ) -> None:
        if not math.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        if not isinstance(contact, ContactModel):
            raise TypeError(f"contact must be a ContactModel, got {type(contact).__name__}")
        self.params = params
        self.surface = surface
        self.dt = float(dt)
        self.tool_radius = float(tool_radius)
        self.contact = contact
        self.tool_mass = float(tool_mass)
        self.payload_position = None if payload_position is None else float(payload_position)
        self.payload_mass = 0.0
        urdf = arm_urdf(params, tool_radius=self.tool_radius, tool_mass=self.tool_mass,
                        payload_position=self.payload_position)

        self._cid = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if self._cid < 0:
            raise RuntimeError("could not connect to PyBullet" + (" (GUI)" if gui else ""))
        self._finalizer = weakref.finalize(self, _disconnect, self._cid)
        try:
            self._build(urdf)
        except BaseException:
            self.close()
            raise
        self._kw = {"physicsClientId": self._cid}
        self._b = (params.b1, params.b2)
        self._tool_weight = self.tool_mass * params.g
        self._camera = PlaneCamera(self._cid, params.l1 + params.l2)
        self._applied_damping: float | None = None
        self.reset(np.zeros(2), np.zeros(2))

    # ------------------------------------------------------------------ setup
    def _build(self, urdf: str) -> None:
        self._body = load_arm(self._cid, urdf, self.params, self.dt, self.payload_position is not None)
        self._surface_id = -1
        if self.surface is not None:
            self._create_surface_body()
        pybullet.changeDynamics(
            self._body, TOOL_JOINT, lateralFriction=self.contact.friction, rollingFriction=0.0,
            spinningFriction=0.0, restitution=0.0, physicsClientId=self._cid,
        )

    def _create_surface_body(self) -> None:
        kw = {"physicsClientId": self._cid}
        half_height = 2.0 * (self.params.l1 + self.params.l2) + 1.0
        self._surface_id = create_surface(self._cid, self.surface, self.tool_radius, half_height)
        pybullet.changeDynamics(
            self._surface_id, -1, lateralFriction=1.0, rollingFriction=0.0,
            spinningFriction=0.0, restitution=0.0, **kw,
        )

    # ------------------------------------------------------------ scenario hooks
    def set_contact(self, contact: ContactModel) -> None:
        """Change the tool-surface contact (friction now; stiffness/damping at the next
        :meth:`reset`). Hard and compliant contact cannot be swapped after construction
        (PyBullet keeps a body's contact stiffness once set): ``ValueError``."""
        if not isinstance(contact, ContactModel):
            raise TypeError(f"contact must be a ContactModel, got {type(contact).__name__}")
        if contact.compliant != self.contact.compliant:
            raise ValueError("set_contact cannot switch between hard and compliant contact; "
                             "build the ArmSimulation with the right kind")
        if contact.friction != self.contact.friction:
            pybullet.changeDynamics(self._body, TOOL_JOINT, lateralFriction=contact.friction, **self._kw)
        self.contact = contact
        self._applied_damping = None

    def set_surface(self, surface: Constraint) -> None:
        """Move the physical surface to ``surface`` (same type as built): a plane's box is
        moved and turned, a sphere is rebuilt with the new radius. Takes effect at the
        next :meth:`reset` (which refreshes the contacts)."""
        if self.surface is None or type(surface) is not type(self.surface):
            raise ValueError(f"set_surface needs a {type(self.surface).__name__}, got {type(surface).__name__}")
        if surface == self.surface:
            return
        if isinstance(surface, PlaneConstraint):
            pos, orn = plane_pose(surface, self.tool_radius)
            pybullet.resetBasePositionAndOrientation(self._surface_id, pos, orn, **self._kw)
            self.surface = surface
        else:
            if surface.radius <= self.tool_radius:
                raise ValueError(f"CircleConstraint.radius {surface.radius} m must exceed the tool radius")
            pybullet.removeBody(self._surface_id, **self._kw)
            self.surface = surface
            self._create_surface_body()
            self._applied_damping = None

    def set_payload_mass(self, mass: float) -> None:
        """Set the payload's point mass (kg; needs ``payload_position``). Takes effect at
        the next :meth:`step` (``calculateMassMatrix`` / ``calculateInverseDynamics`` keep
        the URDF's payload mass 0: PyBullet caches their model at load time)."""
        if self.payload_position is None:
            raise ValueError("this ArmSimulation has no payload link (payload_position=None)")
        mass = float(mass)
        if not math.isfinite(mass) or mass < 0:
            raise ValueError(f"payload mass must be finite and >= 0 (kg), got {mass}")
        if mass != self.payload_mass:
            pybullet.changeDynamics(self._body, PAYLOAD_LINK, mass=mass, localInertiaDiagonal=(0.0, 0.0, 0.0),
                                    **self._kw)
            self.payload_mass = mass

    def _set_contact_damping(self, q: np.ndarray) -> None:
        """Apply the compliant contact's stiffness/damping (hard contact: nothing to do)."""
        c = self.contact
        if c.stiffness is None or self._surface_id < 0:
            return
        m_eff = 1.0
        if c.damping is None and c.effective_mass is None:
            m_eff = self.normal_effective_mass(q)
        self._apply_damping(c.resolved_damping(m_eff))

    def _apply_damping(self, d: float) -> None:
        """Give the tool-surface pair the compliant contact's stiffness and damping ``d`` (N s/m)."""
        c = self.contact
        if d == self._applied_damping:
            return
        self._applied_damping = d
        # Bullet combines stiffnesses in series and adds dampings (btManifoldResult), and
        # the default of an unset body is k = 1e18, d = 0.1: give both bodies 2k and d/2
        # so that the pair gets exactly (k, d).
        for body, link in ((self._body, TOOL_JOINT), (self._surface_id, -1)):
            pybullet.changeDynamics(
                body, link, contactStiffness=2.0 * c.stiffness, contactDamping=0.5 * d, **self._kw
            )

    def normal_effective_mass(self, q) -> float:
        """The arm's effective mass (kg) along the surface normal at ``q``,
        ``(J_φ H⁻¹ J_φᵀ)⁻¹`` from the model; ``m1 + m2`` where the tool cannot move
        along the normal (``J_φ H⁻¹ J_φᵀ`` < 1e-9), and 0 without a surface."""
        if self.surface is None:
            return 0.0
        q = np.asarray(q, dtype=float)
        J = self.surface.J_phi(self.params, q)
        inv = float(J @ np.linalg.solve(mass_matrix(self.params, q), J))
        if not inv > 1e-9:
            return self.params.m1 + self.params.m2
        return 1.0 / inv

    # ------------------------------------------------------------------ state
    def reset(self, q, dq) -> None:
        """Put the arm at ``(q, dq)`` (rad, rad/s) and refresh the contacts.

        The measured forces read 0 until the first :meth:`step`.
        """
        q1, q2 = float(q[0]), float(q[1])
        dq1, dq2 = float(dq[0]), float(dq[1])
        if not all(map(math.isfinite, (q1, q2, dq1, dq2))):
            raise ValueError(f"reset state must be finite, got q={q}, dq={dq}")
        kw = self._kw
        pybullet.resetJointState(self._body, 0, q1, dq1, **kw)
        pybullet.resetJointState(self._body, 1, q2, dq2, **kw)
        self._set_contact_damping(np.array((q1, q2)))
        # Contacts are empty until the next step otherwise (SPEC §6).
        pybullet.performCollisionDetection(**kw)
        # no sensor reaction before the first step: the tool force is the tool weight alone (see advance)
        self._readings = (q1, q2, dq1, dq2, 0.0, self._tool_weight, 0.0)

    def step(self, tau) -> None:
        """Advance one physics step of ``dt`` under the joint torques ``tau`` (N m): :meth:`advance`.

        Afterwards the joint state, the force/torque sensor and the contact points of
        this step are what :attr:`q`, :attr:`dq`, :meth:`readings`, :meth:`tool_force`
        and :meth:`contact_normal_force` return.
        """
        self.advance(float(tau[0]), float(tau[1]))

    def advance(self, tau1: float, tau2: float) -> tuple[float, float, float, float, float, float, float]:
        """One physics step under the joint torques ``tau1, tau2`` (N m, plain floats): the hot path.

        The applied torque is ``tau - B0 dq`` with ``dq`` read at the start of the
        step (the model's viscous friction). Returns the readings after the step,
        ``(q1, q2, dq1, dq2, fx, fz, contact_f_n)`` as plain floats: :meth:`readings`
        and :meth:`contact_normal_force` without building arrays.
        """
        cid = self._cid
        body = self._body
        b1, b2 = self._b
        r = self._readings
        _set_motors(body, ARM_JOINTS, _TORQUE_CONTROL, forces=(tau1 - b1 * r[2], tau2 - b2 * r[3]), physicsClientId=cid)
        _step_simulation(cid)
        s1, s2, tool = _get_joint_states(body, ALL_JOINTS, cid)
        q1, w1, q2, w2 = s1[0], s1[1], s2[0], s2[1]
        reaction = tool[2]
        fn = 0.0
        if self._surface_id >= 0:
            for c in _get_contact_points(body, self._surface_id, physicsClientId=cid):
                fn += c[_NORMAL_FORCE]
        # the force on the tool (N, plane (x, z)) from the sensor's reaction (rx, rz) in the tool frame at
        # link 2's angle q1 + q2: rotated to the plane (tool frame → world: x_t = (c, 0, s), z_t = (−s, 0, c),
        # a rotation about −y), negated and corrected by the tool weight
        rx, rz = reaction[0], reaction[2]
        c, s = _cos(q1 + q2), _sin(q1 + q2)
        r = self._readings = (q1, q2, w1, w2, -(c * rx - s * rz), -(s * rx + c * rz) + self._tool_weight, fn)
        return r

    @property
    def q(self) -> np.ndarray:
        """Joint positions (rad, a new read-only array) after the last :meth:`reset` / :meth:`step`."""
        return _read_only(self._readings[0:2])

    @property
    def dq(self) -> np.ndarray:
        """Joint velocities (rad/s, a new read-only array) after the last :meth:`reset` / :meth:`step`."""
        return _read_only(self._readings[2:4])

    def tool_force(self) -> np.ndarray:
        """Force (N, motion-plane ``(x, z)``) the environment exerts on the tool.

        From the force/torque sensor of the fixed tool joint: PyBullet reports the
        force of link 2 on the tool in the tool frame (x along link 2, z in the
        plane); rotated to the plane, negated, and corrected by the tool weight
        (exactly minus the contact force for the default massless tool). After
        :meth:`reset`, until the first :meth:`step`: no contact, so only the tool's weight (0 when massless).
        """
        return np.array(self._readings[4:6])

    def readings(self) -> tuple[float, float, float, float, float, float]:
        """``(q1, q2, dq1, dq2, fx, fz)`` as plain floats: :attr:`q`, :attr:`dq` and :meth:`tool_force`."""
        return self._readings[:6]

    def contact_normal_force(self) -> float:
        """Sum of ``normalForce`` (N) over the tool-surface contact points of the last step.

        0 without a surface, and after :meth:`reset` until the first :meth:`step`.
        """
        return self._readings[6]

    # ------------------------------------------------------------ model checks
    def mass_matrix(self, q) -> np.ndarray:
        """PyBullet's ``calculateMassMatrix`` at ``q`` (2×2)."""
        return np.array(
            pybullet.calculateMassMatrix(self._body, [float(q[0]), float(q[1])], **self._kw)
        )

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """PyBullet's ``calculateInverseDynamics`` (``H ddq + C dq + G``, no ``B0``) (2,)."""
        return np.array(
            pybullet.calculateInverseDynamics(
                self._body, [float(x) for x in q], [float(x) for x in dq],
                [float(x) for x in ddq], **self._kw,
            )
        )

    # -------------------------------------------------------------- rendering
    def render(
        self, width: int = 320, height: int = 240, markers: dict[str, np.ndarray] | None = None
    ) -> np.ndarray:
        """RGB image (``height``, ``width``, 3) uint8 of the motion plane seen along world +y.

        ``markers`` maps names to motion-plane points ``(x, z)`` drawn as small
        visual-only spheres (created on first use, moved afterwards; markers not
        named in a call are hidden).
        """
        return self._camera.render(width, height, markers)

    # --------------------------------------------------------------- lifetime
    def __deepcopy__(self, memo: dict) -> ArmSimulation:
        """A new simulation (its own DIRECT client, also when this one has the GUI) in this one's state.

        Built from the same model, surface, contact, tool and payload, with the
        payload mass and the compliant contact's damping as applied here, the
        joint state and the last readings: both step identically from here
        (bit for bit on one machine; ``tests/test_env_copy.py``).
        """
        if self.closed:
            raise ValueError("cannot copy a closed ArmSimulation")
        clone = ArmSimulation(self.params, self.surface, dt=self.dt, tool_radius=self.tool_radius,
                              contact=self.contact, tool_mass=self.tool_mass,
                              payload_position=self.payload_position)
        memo[id(self)] = clone
        if self.payload_position is not None:
            clone.set_payload_mass(self.payload_mass)
        q1, q2, dq1, dq2 = self._readings[:4]
        clone.reset((q1, q2), (dq1, dq2))
        if self._applied_damping is not None:
            clone._apply_damping(self._applied_damping)
        clone._readings = self._readings
        return clone

    def __reduce__(self):
        raise TypeError("an ArmSimulation holds a PyBullet client and cannot be pickled: pickle the env, "
                        "which is re-created from its constructor arguments")

    @property
    def client_id(self) -> int:
        """The PyBullet physics client id of this simulation."""
        return self._cid

    @property
    def body_id(self) -> int:
        """PyBullet body id of the arm (joints 0, 1 revolute; 2 the fixed tool joint)."""
        return self._body

    @property
    def surface_id(self) -> int:
        """PyBullet body id of the surface (-1 without one)."""
        return self._surface_id

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        self._finalizer()

    def __enter__(self) -> ArmSimulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
