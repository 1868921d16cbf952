"""Joint-space references of a redundant arm from task-space paths, by inverse kinematics at task construction.

Never inside the physics step: a task computes its whole reference table once
(:class:`~constrained_envs.panda.tasks.PandaTask`), the env only looks rows up.

* :func:`pose_ik`: one configuration putting the tool centre at a point, with
  pink (a QP on a frame task for the tool position and a posture task, solver
  daqp, the robot YAML's joint limits), iterated to convergence.
* :func:`path_ik`: the joint trajectory of a tool path ``p_d(t)``, by
  closed-loop differential IK at the table's step ``dt``::

      dq = J⁺ (dp_d + K_p (p_d − p(q))) + (I − J⁺ J) K_n (q_posture − q),   J⁺ = Jᵀ (J Jᵀ)⁻¹
      q_{k+1} = q_k + dt dq_k,   ddq_k = (dq_{k+1} − dq_k) / dt

  The tool position fixes 3 of the 7 joint coordinates; the redundancy (4 for
  the Panda: elbow angle and hand orientation) follows the posture reference
  in the null space of J. The task-space rows of the table are then the
  forward kinematics of these joint rows (``x = p(q)``, ``dx = J dq``,
  ``ddx = J ddq + J̇ dq``), so joint and task references agree exactly and a
  path on a plane stays on it to the loop's accuracy (checked by the task).

Units: rad, m, s. Needs pinocchio and pink (the ``panda`` extra).
"""

from __future__ import annotations

import numpy as np
import pink
import pinocchio as pin
from pink.tasks import FrameTask, PostureTask

from constrained_envs.robots.pinocchio_robot import PinocchioRobot

#: QP solver of pink (the ``daqp`` package of the ``panda`` extra).
IK_SOLVER = "daqp"


def pose_ik(robot: PinocchioRobot, target: np.ndarray, posture: np.ndarray, *, tol: float = 1e-10,
            max_iter: int = 1000) -> np.ndarray:
    """Joint angles (n,) that put the tool centre at ``target`` (3,), m, near the ``posture`` (n,).

    pink brings the tool to within 0.1 mm with the posture task as a regulariser, inside the
    model's joint limits; Gauss–Newton steps ``Δq = J⁺ (target − p)`` (minimum-norm, so the posture
    moves no further) then converge to ``tol`` (m). ``ValueError`` if it does not converge."""
    target = np.asarray(target, dtype=float)
    config = pink.Configuration(robot.model, robot.model.createData(), np.array(posture, dtype=float))
    tool = FrameTask(robot.tool_frame, position_cost=1.0, orientation_cost=0.0)
    tool.set_target(pin.SE3(np.eye(3), target))
    rest = PostureTask(cost=1e-3)
    rest.set_target(np.array(posture, dtype=float))
    dt = 0.05
    for _ in range(max_iter):
        if np.linalg.norm(config.get_transform_frame_to_world(robot.tool_frame).translation - target) < 1e-4:
            break
        config.integrate_inplace(solve_ik_quiet(config, (tool, rest), dt), dt)
    q = config.q.copy()
    for _ in range(50):
        error = target - robot.tool_position(q)
        if np.linalg.norm(error) < tol:
            return q
        J = robot.tool_jacobian(q)
        q = q + J.T @ np.linalg.solve(J @ J.T, error)
    raise ValueError(f"inverse kinematics did not reach {np.round(target, 4).tolist()} m "
                     f"(error {np.linalg.norm(error):.3g} m): out of reach or at a joint limit")


def solve_ik_quiet(config: pink.Configuration, tasks: tuple, dt: float) -> np.ndarray:
    """pink's ``solve_ik`` with the package's QP solver."""
    return pink.solve_ik(config, tasks, dt, solver=IK_SOLVER, safety_break=False)


def path_ik(robot: PinocchioRobot, dt: float, p: np.ndarray, dp: np.ndarray, q0: np.ndarray,
            posture: np.ndarray, *, position_gain: float = 50.0, posture_gain: float = 2.0,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint rows ``(q, dq, ddq)`` (N×n each) of the tool path rows ``p, dp`` (N×3) sampled every ``dt`` s
    from ``q0`` (module docstring); ``position_gain`` K_p and ``posture_gain`` K_n in 1/s."""
    n_rows, n = len(p), robot.n
    q = np.empty((n_rows, n))
    dq = np.empty((n_rows, n))
    qk = np.array(q0, dtype=float)
    posture = np.asarray(posture, dtype=float)
    eye = np.eye(n)
    for k in range(n_rows):
        x, J = robot.tool_position(qk), robot.tool_jacobian(qk)
        J_pinv = J.T @ np.linalg.inv(J @ J.T)
        dq[k] = J_pinv @ (dp[k] + position_gain * (p[k] - x)) + (eye - J_pinv @ J) @ (posture_gain * (posture - qk))
        q[k] = qk
        qk = qk + dt * dq[k]
    ddq = np.empty_like(dq)
    ddq[:-1] = np.diff(dq, axis=0) / dt
    ddq[-1] = ddq[-2] if n_rows > 1 else 0.0
    return q, dq, ddq


def task_space_rows(robot: PinocchioRobot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool position, velocity and acceleration rows (N×3) of the joint rows: ``p(q)``, ``J dq``,
    ``J ddq + J̇ dq``."""
    x = np.empty((len(q), 3))
    dx = np.empty_like(x)
    ddx = np.empty_like(x)
    for k in range(len(q)):
        p, J, jdot_dq = robot.tool_kinematics(q[k], dq[k])
        x[k], dx[k], ddx[k] = p, J @ dq[k], J @ ddq[k] + jdot_dq
    return x, dx, ddx


__all__ = ["IK_SOLVER", "path_ik", "pose_ik", "task_space_rows"]
