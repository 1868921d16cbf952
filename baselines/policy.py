"""A baseline controller as an SB3-style policy (the ``PolicyPredictor`` seam).

:class:`ControllerPolicy` lets any evaluation loop that speaks
``predict(observation, state, episode_start, deterministic) -> (action, state)``
run a baseline controller in a plain :class:`~constrained_envs.env.ConstrainedArmEnv`
(no prior). The observation is not used: like the env's prior hook, the
controller reads the sensor :class:`~constrained_envs.interfaces.Measurement`
and the task :class:`~constrained_envs.interfaces.Reference` of the env's
current physics step, which :func:`controller_inputs` reads from the env's
public ``measurement`` and ``physics_step``. The action is the torque as a
fraction of the task's torque limit, ``clip(τ / limit, −1, 1)``.

The controller is then called once per *env* step and its torque held for
``sim_hz / control_hz`` physics steps, so it is reset with the control period
as its ``dt`` (its integrators advance once per call). With
``control_hz == sim_hz`` this reproduces the env's prior hook
(``prior=controller, residual_scale=0``) to round-off; at a lower control
rate it is the same controller sampled more slowly. Baselines are evaluated
through the hook (``agents.evaluation``); this adapter is for code that only
knows policies.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from constrained_envs.interfaces import Controller, Measurement, Reference


def controller_inputs(env: Any) -> tuple[Measurement, Reference]:
    """The measurement and reference the env would give a prior controller now.

    ``env`` is a :class:`~constrained_envs.env.ConstrainedArmEnv` or any gym
    wrapper of one. Reads ``env.unwrapped.measurement`` (the sensor reading
    after the last physics step) and ``env.unwrapped.reference.at(physics_step)``
    (the reference at the current physics step), exactly what the env's
    per-physics-step prior hook passes to ``Controller.torque``.
    """
    base = env.unwrapped
    return base.measurement, base.reference.at(base.physics_step)


class ControllerPolicy:
    """A :class:`~constrained_envs.interfaces.Controller` bound to one env, with SB3's ``predict``.

    ``ControllerPolicy(controller, env)``; ``controller`` is an instance or a
    registry name (built with the gains of the env's task). The controller is
    reset with ``env.controller_context(control period)`` when ``predict`` sees
    ``episode_start`` true, the first physics step of an episode, or the
    env's clock going back (a new episode).
    """

    def __init__(self, controller: Controller | str, env: Any) -> None:
        base = env.unwrapped
        if getattr(base, "prior", None) is not None:
            raise ValueError("ControllerPolicy needs an env without a prior (its action is the whole torque)")
        if isinstance(controller, str):
            from baselines.base import make_controller

            controller = make_controller(controller, task=base.task.name)
        self.controller = controller
        self.env = env
        self._last_k: int | None = None

    @property
    def control_period(self) -> float:
        """Seconds between two ``predict`` calls: ``substeps · dt`` of the env."""
        base = self.env.unwrapped
        return base.substeps * base.dt

    def reset(self) -> None:
        """Reset the controller with the env task's context at the control period."""
        base = self.env.unwrapped
        self.controller.reset(base.controller_context(self.control_period))
        self._last_k = None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for the env's current step: ``clip(τ / torque_limit, −1, 1)`` (float64).

        A batched observation (``ndim == 2``, one env) gives a ``(1, 2)``
        action. ``state`` is returned unchanged; ``deterministic`` is ignored
        (controllers are deterministic). The action is float64 so that
        ``limit · action`` gives back ``τ`` to round-off.
        """
        base = self.env.unwrapped
        k = base.physics_step
        if np.any(episode_start) or self._last_k is None or k == 0 or k < self._last_k:
            self.reset()
        measurement, reference = controller_inputs(self.env)
        tau = np.asarray(self.controller.torque(measurement, reference), dtype=float)
        self._last_k = k
        action = np.clip(tau / base.task.torque_limit, -1.0, 1.0)
        if np.ndim(observation) == 2:
            action = action[None, :]
        return action, state
