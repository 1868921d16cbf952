"""The papers' analytical controllers as baselines (SPEC §3).

Importing this package registers every controller; build one with
:func:`make_controller` by name (``controller_names()`` lists them). The
package is the provider of the entry-point group ``constrained_envs.controllers``
(``pyproject.toml``) through which the env resolves ``prior="name"``
(:mod:`constrained_envs.controllers`) without importing it.
"""

from baselines import (  # noqa: F401  (imported for registration)
    classic,
    parra_vega_fine,
    parra_vega_force,
    parra_vega_free,
    slotine_li,
    su_stepanenko,
)
from baselines.base import (
    BaseController,
    controller_class,
    controller_names,
    load_gains,
    make_controller,
)

__all__ = [
    "BaseController",
    "controller_class",
    "controller_names",
    "load_gains",
    "make_controller",
]
