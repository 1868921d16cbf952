"""Controllers by name for ``prior="name"``: a registry filled by other packages through entry points.

The environment package never imports a controller package (dependencies
point one way: ``constrained_envs`` ← ``baselines`` ← ``agents``). A package
offers controllers by declaring an entry point in the group
:data:`ENTRY_POINT_GROUP` whose object (usually the package itself) has
``controller_names() -> list[str]`` and ``make_controller(name, task=...)``
returning a :class:`~constrained_envs.interfaces.Controller` with that task's
gains. This project's ``pyproject.toml`` declares ``baselines = "baselines"``.
The group is read with :mod:`importlib.metadata` on first use (so an env
without a prior loads no controller package) and cached for the process.
"""

from __future__ import annotations

from functools import cache
from importlib import metadata
from typing import Any

from constrained_envs.interfaces import Controller

#: Entry-point group of controller providers.
ENTRY_POINT_GROUP = "constrained_envs.controllers"


@cache
def providers() -> dict[str, Any]:
    """The loaded controller providers by entry-point name; ``ValueError`` when there is none."""
    found = {ep.name: ep.load() for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}
    if not found:
        raise ValueError(f"no controller package is installed (entry-point group {ENTRY_POINT_GROUP!r}); "
                         "install this project (pip install -e .) or one that provides controllers")
    return found


def controller_names() -> list[str]:
    """Every controller name the providers offer, sorted; ``ValueError`` when two offer one name."""
    owner: dict[str, str] = {}
    for provider, obj in providers().items():
        for name in obj.controller_names():
            if name in owner:
                raise ValueError(f"controller {name!r} is offered by both {owner[name]!r} and {provider!r} "
                                 f"(entry-point group {ENTRY_POINT_GROUP!r})")
            owner[name] = provider
    return sorted(owner)


def make_controller(name: str, task: str) -> Controller:
    """Controller ``name`` with the gains of ``task`` from the provider that offers it
    (``ValueError`` listing the known names for an unknown one)."""
    for obj in providers().values():
        if name in obj.controller_names():
            return obj.make_controller(name, task=task)
    raise ValueError(f"unknown controller {name!r}; known: {controller_names()}")


def resolve_prior(prior: str | Controller | None, task: str) -> Controller | None:
    """The env's prior: ``None``, a :class:`Controller` as given, or one built by name for ``task``;
    ``ValueError`` naming ``ConstrainedArmEnv.prior`` otherwise."""
    if prior is None:
        return None
    if isinstance(prior, str):
        try:
            return make_controller(prior, task)
        except ValueError as exc:
            raise ValueError(f"ConstrainedArmEnv.prior: {exc}") from None
    if not isinstance(prior, Controller):
        raise ValueError(f"ConstrainedArmEnv.prior must be a controller name or a Controller, got {prior!r:.80}")
    return prior


__all__ = ["ENTRY_POINT_GROUP", "controller_names", "make_controller", "providers", "resolve_prior"]
