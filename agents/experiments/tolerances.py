"""How far a fresh run's numbers may lie from the committed ones and still reproduce them: one table.

Results are bitwise identical on one machine (three processes give the same
hashes), but not across CPUs: numpy's BLAS kernels (OpenBLAS picks them per
CPU: ``OPENBLAS_CORETYPE``) and its SIMD loops (``NPY_DISABLE_CPU_FEATURES``)
change the last bit of a controller's torque, and a closed loop carries that
on. A cell of a result table *reproduces within tolerance* when

    |fresh − committed| <= abs + rel · |committed|

(numpy's ``isclose``), with the :class:`Tolerance` of its column below. The
values come from the measured cross-machine spread (:data:`MEASURED_SPREAD`:
the largest relative deviation of each column of ``results/reproduce/metrics.csv``
over its 70 runs, measured against the committed file by a fresh
``constrained-reproduce`` on an AMD EPYC with OpenBLAS core Haswell, the same
under ``OPENBLAS_CORETYPE=Prescott`` and under
``NPY_DISABLE_CPU_FEATURES=X86_V4``), with a margin of at least 10 over it (every measured deviation uses under a
tenth of its tolerance):

* smooth quantities (joint and task errors, clearance): relative 1e-6,
  absolute 1e-10 (rad, m) for values that converge to zero (a final error of
  7e-7 rad moved by 5e-13 rad, 7e-7 relative); measured at most 7.5e-8
  relative on RMS and maximum errors (13× inside);
* the torque RMS (N m), which the controllers' switching terms reach:
  relative 1e-5 (measured 5.0e-7, 20× inside);
* switching-sensitive quantities (force errors and maxima, the chattering
  index): sliding-mode and saturation switching amplify last-bit differences,
  relative 5e-3, absolute 1e-6 N (measured at most 3.2e-4, 15× inside);
* counts, step numbers, labels and every column not in :data:`TOLERANCES`
  must be identical (a collision that happens on one machine and not on
  another is a different result).

Figures are compared through the data they draw (:mod:`agents.figure_data`)
in fractions of their panel (:data:`FIGURE_TOLERANCE`), and Markdown reports
through their numbers, which may differ by one unit of their last printed
digit (a value within tolerance can round either way at a boundary).
Trained agents are judged statistically, not by these tolerances
(:mod:`agents.experiments.agent_check`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerance:
    """``|fresh − committed| <= abs + rel · |committed|``, in the column's units; ``why`` names the evidence."""

    rel: float
    abs: float
    why: str

    def __post_init__(self) -> None:
        for name in ("rel", "abs"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"Tolerance.{name} must be a finite number >= 0, got {v!r}")

    def allows(self, fresh: float, committed: float) -> bool:
        """True when ``fresh`` reproduces ``committed`` within this tolerance (both finite)."""
        return abs(fresh - committed) <= self.abs + self.rel * abs(committed)

    def describe(self) -> str:
        return f"rel {self.rel:g}, abs {self.abs:g}"


SMOOTH = Tolerance(1e-6, 1e-10, "smooth: measured <= 7.5e-8 relative (1.7e-9 on RMS errors)")
TORQUE = Tolerance(1e-5, 1e-10, "torque RMS: measured <= 5.0e-7 relative")
SWITCHING = Tolerance(5e-3, 1e-6, "switching-sensitive: measured <= 3.2e-4 relative (chattering, force_err_rms)")
#: Time columns that are step counts times the step (s): the same steps give the same value to round-off.
TIME = Tolerance(1e-12, 1e-12, "a step count times dt")

#: The measured cross-machine spread, per column: (largest relative deviation, largest share of the
#: tolerance used, |Δ| / (abs + rel |committed|)) over the three configurations of the module docstring,
#: against the committed results/reproduce/metrics.csv (70 runs each). Every share is under 0.1.
MEASURED_SPREAD = {
    "joint_err_rms": (1.7e-9, 0.0017), "joint_err_max": (1.5e-13, 1.4e-7), "joint_err_final": (7.0e-7, 0.046),
    "joint_err_rms_post": (7.2e-8, 0.065), "joint_err_max_post": (7.5e-8, 0.073),
    "task_err_rms": (1.2e-9, 0.0012), "task_err_max": (2.5e-13, 2.4e-7), "task_err_final": (1.2e-8, 0.0011),
    "task_err_rms_post": (7.1e-8, 0.064), "task_err_max_post": (7.5e-8, 0.073),
    "force_err_rms": (2.8e-4, 0.056), "force_err_max": (1.8e-13, 3.6e-11), "force_err_rms_post": (7.8e-6, 0.0016),
    "force_err_max_post": (6.1e-6, 0.0012), "force_max": (3.1e-6, 6.2e-4), "torque_rms": (5.0e-7, 0.05),
    "chattering": (3.2e-4, 0.065), "constraint_violation_max": (3.3e-14, 3.2e-8),
}

#: Tolerance per result column (metrics.csv, episodes.csv, curves.csv); any other column must be identical.
TOLERANCES: dict[str, Tolerance] = {
    **{f"{q}_err_{s}": SMOOTH for q in ("joint", "task")
       for s in ("rms", "max", "final", "rms_post", "max_post")},
    **{f"force_err_{s}": SWITCHING for s in ("rms", "max", "rms_post", "max_post")},
    "force_max": SWITCHING,
    "chattering": SWITCHING,
    "torque_rms": TORQUE,
    "min_clearance": SMOOTH,
    "constraint_violation_max": SMOOTH,
    "out_of_contact_frac": SWITCHING,
    "torque_saturation_frac": SWITCHING,
    "first_collision_time": TIME,
    "sim_time": TIME,
    # the return sums the reward's force and position terms: as switching-sensitive as its force term
    "return": SWITCHING,
    "score": SWITCHING,
}

#: Figure data (:mod:`agents.figure_data`): positions in fractions of the panel (``u``, ``v``). A
#: panel is 300-500 px tall in the committed PNGs, so 2e-3 is under a pixel: the same picture.
FIGURE_TOLERANCE = Tolerance(0.0, 2e-3, "under a pixel of a 300-500 px panel")
#: The columns of a figure's data CSV that are judged (x, y are rounded data values, for reading).
FIGURE_JUDGED = {"u": FIGURE_TOLERANCE, "v": FIGURE_TOLERANCE}
FIGURE_IGNORED = ("x", "y")


def tolerance_for(column: str) -> Tolerance | None:
    """The declared tolerance of a result column, or None (the column must be identical)."""
    return TOLERANCES.get(column)


__all__ = ["FIGURE_IGNORED", "FIGURE_JUDGED", "FIGURE_TOLERANCE", "MEASURED_SPREAD", "SMOOTH", "SWITCHING", "TIME",
           "TOLERANCES", "TORQUE", "Tolerance", "tolerance_for"]
