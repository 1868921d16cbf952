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
from baselines.ndof import classic as _ndof_classic  # noqa: F401  (registers the n-joint forms)
from baselines.ndof import parra_vega_fine as _ndof_parra_vega_fine  # noqa: F401
from baselines.ndof import parra_vega_force as _ndof_parra_vega_force  # noqa: F401
from baselines.ndof import parra_vega_free as _ndof_parra_vega_free  # noqa: F401
from baselines.ndof import slotine_li as _ndof_slotine_li  # noqa: F401

__all__ = [
    "BaseController",
    "controller_class",
    "controller_names",
    "load_gains",
    "make_controller",
]
