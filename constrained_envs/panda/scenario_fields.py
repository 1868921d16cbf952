"""Which scenario fields a Panda task cannot apply, and the planar model-error pairs' meaning on it.

Task-free and light (no pinocchio, no simulator): the Panda env
(:mod:`constrained_envs.panda.scenario`) and the study schema check a scenario
with :func:`check_panda_fields` before anything is built.
"""

from __future__ import annotations

from constrained_envs.scenarios.spec import Scenario

#: The planar model-error pairs and the error kind (a keyword of
#: :func:`~constrained_envs.robots.pinocchio_robot.scaled_theta`) each stands for on every body.
ERROR_PAIRS = {"mass": ("m1", "m2"), "com": ("lc1", "lc2"), "inertia": ("I1", "I2"), "friction": ("b1", "b2")}
#: Sections or fields a Panda task cannot apply, and why.
UNSUPPORTED = {
    "payload.position": "the planar arm's distance along link 2; the Panda's payload sits at the tool centre",
    "contact.stiffness": "the Panda's contact is hard (PandaSimulation has no compliant contact)",
    "contact.damping": "the Panda's contact is hard (PandaSimulation has no compliant contact)",
    "surface.offset": "the Panda's wall is built once at construction (no moved or tilted true surface)",
    "surface.tilt": "the Panda's wall is built once at construction (no moved or tilted true surface)",
}


def check_panda_fields(scn: Scenario, task: str) -> None:
    """``ValueError`` naming the scenario and the field when a field of ``scn`` cannot apply to the Panda
    task ``task`` (:data:`UNSUPPORTED`) or a model-error pair of :data:`ERROR_PAIRS` is given unalike."""
    for key, why in UNSUPPORTED.items():
        if key in scn.params:
            raise ValueError(f"scenario {scn.name!r}: {key} cannot apply to {task}: {why}")
    for kind, (a, b) in ERROR_PAIRS.items():
        pa, pb = (scn.params.get(f"model_error.{f}") for f in (a, b))
        if pa != pb:
            raise ValueError(f"scenario {scn.name!r}: model_error.{a} = {pa} and model_error.{b} = {pb} differ: on "
                             f"{task} the pair is one {kind} fraction of every body; give both alike")


__all__ = ["ERROR_PAIRS", "UNSUPPORTED", "check_panda_fields"]
