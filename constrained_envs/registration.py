"""The Gymnasium IDs of the tasks, registered without importing gymnasium before it is needed.

``import constrained_envs`` registers one ID per task (:data:`ENV_IDS`). So
that the model and the controllers import with numpy alone
(``import constrained_envs.model`` runs this package's ``__init__``), the
registration does not import gymnasium: if gymnasium is already imported it
registers at once, else it registers the moment gymnasium is imported (a
one-shot import hook on ``sys.meta_path``), which is before any
``gym.make`` can look an ID up. :data:`TASK_NAMES` is the task list
:mod:`constrained_envs.tasks` checks itself against; :data:`PANDA_ENV_IDS` the
Panda's (:mod:`constrained_envs.panda`).
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from typing import Any

#: The tasks, in registration order (constrained_envs.tasks.TASKS has exactly these).
TASK_NAMES = ("WallPolish", "CircleConstraint", "FineMotion", "FreeMotion", "PayloadTracking")
ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in TASK_NAMES)
ENTRY_POINT = "constrained_envs.env:ConstrainedArmEnv"
#: The 7-joint Franka Panda tasks (constrained_envs.panda; they need the ``panda`` extra: pinocchio, pink).
PANDA_TASK_NAMES = ("PandaWallPolish", "PandaFineMotion", "PandaFreeMotion")
PANDA_ENV_IDS = tuple(f"constrained_envs/{name}-v0" for name in PANDA_TASK_NAMES)
PANDA_ENTRY_POINT = "constrained_envs.panda.env:PandaEnv"


def register_envs() -> None:
    """Register every ID with gymnasium (idempotent)."""
    import gymnasium as gym

    for names, ids, entry_point in ((TASK_NAMES, ENV_IDS, ENTRY_POINT),
                                    (PANDA_TASK_NAMES, PANDA_ENV_IDS, PANDA_ENTRY_POINT)):
        for name, env_id in zip(names, ids):
            if env_id not in gym.registry:
                gym.register(id=env_id, entry_point=entry_point, kwargs={"task": name})


class _RegisteringLoader(importlib.abc.Loader):
    """Loads gymnasium with its own loader, then registers the IDs."""

    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def create_module(self, spec: Any) -> Any:
        return self.inner.create_module(spec)

    def exec_module(self, module: Any) -> None:
        self.inner.exec_module(module)
        register_envs()


class _RegisterWhenGymnasiumLoads(importlib.abc.MetaPathFinder):
    """A one-shot finder: on the first ``import gymnasium`` it removes itself and wraps gymnasium's loader."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "gymnasium":
            return None
        remove_hook()
        spec = importlib.util.find_spec("gymnasium")
        if spec is not None and spec.loader is not None:
            spec.loader = _RegisteringLoader(spec.loader)
        return spec


_HOOK = _RegisterWhenGymnasiumLoads()


def remove_hook() -> None:
    """Take the import hook off ``sys.meta_path`` (if it is there)."""
    while _HOOK in sys.meta_path:
        sys.meta_path.remove(_HOOK)


def register_on_import() -> None:
    """Register now if gymnasium is imported, else when it is."""
    if "gymnasium" in sys.modules:
        register_envs()
    elif _HOOK not in sys.meta_path:
        sys.meta_path.insert(0, _HOOK)


__all__ = ["ENTRY_POINT", "ENV_IDS", "PANDA_ENTRY_POINT", "PANDA_ENV_IDS", "PANDA_TASK_NAMES", "TASK_NAMES",
           "register_envs", "register_on_import", "remove_hook"]
