"""A URDF arm behind the robot seam, computed by pinocchio (CRBA, Coriolis matrix, RNEA regressor, frame Jacobians).

θ is the standard inertial parameter vector of every joint's body (pinocchio's
``Inertia.toDynamicParameters``: ``m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy,
I_xz, I_yz, I_zz`` about the joint frame, the bodies of welded links merged
into their joint's), followed by the viscous joint friction ``b_i``: p = 10n + n.

The regressor of the adaptive laws needs ``C(q, dq) v`` in Christoffel form
(SPEC §8). pinocchio's ``computeJointTorqueRegressor(q, w, a)`` gives ``R`` with
``R θ = M a + C(q, w) w + g``; its velocity part ``b(w, w) = C(q, w) w`` is the
quadratic form of the symmetric bilinear ``b(x, y) = C(q, x) y``, so by
polarisation ``b(dq, v) = b(u₊, u₊) − b(u₋, u₋)`` with ``u± = (dq ± v)/2``, and

    Y(q, dq, v, a) = R(q, u₊, a) − R₀(q, u₋, 0) + [0 | diag(v)]

where ``R₀`` is the regressor of the same arm without gravity (a second model
whose gravity is zero): two library calls, one when ``v`` is ``dq``. A deliberate model error is a perturbation of θ
(:meth:`PinocchioRobot.with_theta`). Frames: the URDF's base frame (m), gravity
along its −z. Not thread-safe: one ``pinocchio.Data`` per instance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from constrained_envs.robots.description import TOOL_LINK, RobotDescription, robot_urdf

#: Names of pinocchio's ten dynamic parameters of one body, in its order.
BODY_PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class PinocchioRobot:
    """An arm of ``n`` revolute joints from a pinocchio ``model`` (its bodies' inertias and ``friction``
    (n,) give θ) with the tool point at the origin of frame ``tool_frame``. Build one with
    :meth:`from_description`."""

    def __init__(self, model: pin.Model, tool_frame: str, friction: np.ndarray) -> None:
        if model.nq != model.nv:
            raise ValueError(f"PinocchioRobot needs revolute/prismatic joints only (nq = nv), got nq={model.nq}, "
                             f"nv={model.nv}")
        if not model.existFrame(tool_frame):
            raise ValueError(f"the model has no frame {tool_frame!r}")
        self.model = model
        self.data = model.createData()
        self._weightless = pin.Model(model)  # the regressor's velocity part without gravity (module docstring)
        self._weightless.gravity.linear = np.zeros(3)
        self._weightless_data = self._weightless.createData()
        self._scratch = pin.Model(model)  # mass_matrix_at's model (its inertias change per call)
        self._scratch_data = self._scratch.createData()
        self.tool_frame = tool_frame
        self._fid = model.getFrameId(tool_frame)
        self._friction = np.asarray(friction, dtype=float).copy()
        if self._friction.shape != (model.nv,):
            raise ValueError(f"friction needs {model.nv} entries, got shape {self._friction.shape}")
        self._zero = np.zeros(model.nv)
        self._n = model.nv
        self._eye = np.eye(model.nv)
        self._lower = np.tril_indices(model.nv, -1)
        self._joint_names = tuple(model.names[i] for i in range(1, model.njoints))
        self.theta_names = tuple(f"{j}.{p}" for j in self._joint_names for p in BODY_PARAMETERS) + \
            tuple(f"{j}.b" for j in self._joint_names)

    @classmethod
    def from_description(cls, desc: RobotDescription) -> PinocchioRobot:
        """The arm of a robot YAML: the URDF of :func:`~constrained_envs.robots.description.robot_urdf`,
        gravity ``desc.gravity`` along −z, the YAML's joint limits and friction, the tool link's frame."""
        model = pin.buildModelFromXML(robot_urdf(desc))
        names = tuple(model.names[i] for i in range(1, model.njoints))
        if names != desc.arm_joints:
            raise ValueError(f"robot {desc.name!r}: the URDF's moving joints are {names}, the YAML's arm_joints "
                             f"{desc.arm_joints}")
        model.gravity.linear = np.array([0.0, 0.0, -desc.gravity])
        model.lowerPositionLimit = np.array(desc.limits.position_lower)  # the datasheet's, not the URDF's
        model.upperPositionLimit = np.array(desc.limits.position_upper)
        return cls(model, TOOL_LINK, np.array(desc.friction))

    @property
    def n(self) -> int:
        return self.model.nv

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._joint_names

    def theta(self) -> np.ndarray:
        bodies = [self.model.inertias[i].toDynamicParameters() for i in range(1, self.model.njoints)]
        return np.concatenate([*bodies, self._friction])

    def with_theta(self, theta: np.ndarray) -> PinocchioRobot:
        theta = np.asarray(theta, dtype=float)
        n = self.n
        if theta.shape != (11 * n,):
            raise ValueError(f"theta needs {11 * n} entries (10 per body, then {n} frictions), got {theta.shape}")
        model = pin.Model(self.model)
        for i in range(n):
            model.inertias[i + 1] = pin.Inertia.FromDynamicParameters(theta[10 * i:10 * i + 10])
        return PinocchioRobot(model, self.tool_frame, theta[10 * n:])

    # --- dynamics ---------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return self._symmetric(pin.crba(self.model, self.data, np.asarray(q, dtype=float)))

    def _symmetric(self, upper: np.ndarray) -> np.ndarray:
        """A copy of CRBA's matrix with its lower triangle filled from the upper one (CRBA fills the upper)."""
        M = upper.copy()
        M[self._lower] = M.T[self._lower]
        return M

    def mass_matrix_at(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``M(q)`` with the bodies of ``theta`` (a scratch model's inertias set, then CRBA)."""
        scratch = self._scratch
        for i in range(self._n):
            scratch.inertias[i + 1] = pin.Inertia.FromDynamicParameters(theta[10 * i:10 * i + 10])
        return self._symmetric(pin.crba(scratch, self._scratch_data, np.asarray(q, dtype=float)))

    def inverse_mass_and_bias_at(self, q: np.ndarray, dq: np.ndarray, theta: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(M⁻¹, C dq + g + B dq)`` with the bodies and frictions of ``theta`` (the scratch model:
        ``computeMinverse`` and RNEA at zero acceleration)."""
        scratch, data, n = self._scratch, self._scratch_data, self._n
        for i in range(n):
            scratch.inertias[i + 1] = pin.Inertia.FromDynamicParameters(theta[10 * i:10 * i + 10])
        Minv = self._symmetric(pin.computeMinverse(scratch, data, q))
        return Minv, pin.rnea(scratch, data, q, dq, self._zero) + theta[10 * n:] * dq

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return pin.computeCoriolisMatrix(self.model, self.data, np.asarray(q, dtype=float),
                                         np.asarray(dq, dtype=float)).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def friction_matrix(self) -> np.ndarray:
        return np.diag(self._friction)

    def torque_regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """pinocchio's joint-torque regressor (n×10n): ``R θ_bodies = M ddq + C(q, dq) dq + g``."""
        return pin.computeJointTorqueRegressor(self.model, self.data, q, dq, ddq).copy()

    def regressor(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Y(q, dq, v, a)`` (n×11n) of float arrays (n,) (module docstring); one library call when
        ``v is dq``."""
        n10 = 10 * self._n
        out = np.empty((self._n, n10 + self._n))
        reg = pin.computeJointTorqueRegressor
        if v is dq:
            out[:, :n10] = reg(self.model, self.data, q, dq, a)
        else:
            bodies = out[:, :n10]
            bodies[:] = reg(self.model, self.data, q, 0.5 * (dq + v), a)
            bodies -= reg(self._weightless, self._weightless_data, q, 0.5 * (dq - v), self._zero)
        np.multiply(self._eye, v, out=out[:, n10:])  # the friction columns diag(v)
        return out

    # --- tool kinematics ----------------------------------------------------------------
    def tool_position(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self._fid].translation.copy()

    def tool_jacobian(self, q: np.ndarray) -> np.ndarray:
        J = pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), self._fid, _WORLD)
        return J[:3].copy()

    def tool_jdot_dq(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float), np.asarray(dq, dtype=float),
                              self._zero)
        return pin.getFrameClassicalAcceleration(self.model, self.data, self._fid, _WORLD).linear.copy()

    def tool_jacobian_dot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        pin.updateFramePlacements(m, d)
        return pin.getFrameJacobianTimeVariation(m, d, self._fid, _WORLD)[:3].copy()

    def tool_motion(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, J, J̇)`` in one pass (``computeJointJacobiansTimeVariation`` computes both Jacobians)."""
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, q, dq)
        pin.updateFramePlacement(m, d, self._fid)
        J = pin.getFrameJacobian(m, d, self._fid, _WORLD)[:3].copy()
        dJ = pin.getFrameJacobianTimeVariation(m, d, self._fid, _WORLD)[:3].copy()
        return d.oMf[self._fid].translation.copy(), J, dJ

    def tool_kinematics(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, J, J̇ dq)`` at once (one forward pass; what a controller needs per step)."""
        m, d = self.model, self.data
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        pin.forwardKinematics(m, d, q, dq, self._zero)
        pin.updateFramePlacement(m, d, self._fid)
        pin.computeJointJacobians(m, d, q)
        J = pin.getFrameJacobian(m, d, self._fid, _WORLD)[:3].copy()
        acc = pin.getFrameClassicalAcceleration(m, d, self._fid, _WORLD).linear.copy()
        return d.oMf[self._fid].translation.copy(), J, acc


def scaled_theta(theta: np.ndarray, *, mass: float, com: float, inertia: float, friction: float) -> np.ndarray:
    """θ with relative errors (fractions) applied to every body and joint: the mass ``m (1 + mass)``, the
    centre of mass ``c (1 + com)`` (in the joint frame), the inertia tensor about the centre of mass
    ``I_c (1 + inertia)``, the viscous friction ``b (1 + friction)``; each body stays physically
    consistent (pinocchio's ``Inertia``). With ``com = 0`` and ``mass = inertia`` every body's ten
    parameters scale by ``1 + mass`` (computed so, exactly)."""
    theta = np.asarray(theta, dtype=float)
    n = len(theta) // 11
    if theta.shape != (11 * n,) or n == 0:
        raise ValueError(f"theta needs 10 entries per body, then one friction per joint, got {theta.shape}")
    out = theta.copy()
    if com == 0.0 and mass == inertia:
        out[:10 * n] *= 1.0 + mass
    else:
        for i in range(n):
            body = pin.Inertia.FromDynamicParameters(theta[10 * i:10 * i + 10])
            scaled = pin.Inertia(body.mass * (1.0 + mass), body.lever * (1.0 + com),
                                 body.inertia * (1.0 + inertia))
            out[10 * i:10 * i + 10] = scaled.toDynamicParameters()
    out[10 * n:] *= 1.0 + friction
    return out


__all__ = ["BODY_PARAMETERS", "PinocchioRobot", "scaled_theta"]
