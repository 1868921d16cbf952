"""What a claim measures in the runs it reads: :data:`~agents.experiments.reproduction.claims.Measure` s.

Each takes the runs of one simulation (in the claim's ``reads`` order, ``None``
where a run does not exist) and returns the rule's input and the text of the
report's "measured" cell. Missing numbers show as ``—``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agents.experiments.reproduction.claims import Measure, Measured, derived_of, fmt, metric_of
from agents.experiments.reproduction.derived import FREE_ERROR_AT, WALL_TIMES
from agents.experiments.reproduction.rules import estimate_change
from agents.experiments.reproduction.runs import identification_estimates
from agents.experiments.reproduction.simulation import RunResult

Runs = Sequence[RunResult | None]


def derived_number(key: str, spec: str = ".3g", unit: str = "") -> Measure:
    """The derived number ``key`` of the first run, formatted."""
    def measure(runs: Runs) -> Measured:
        v = derived_of(runs[0], key)
        return Measured(v, fmt(v, spec, unit))
    return measure


def derived_numbers(key: str, spec: str = ".3g", unit: str = "") -> Measure:
    """The derived number ``key`` of every run (judged by ``Ordering``), ``a > b > …`` as text."""
    def measure(runs: Runs) -> Measured:
        values = [derived_of(r, key) for r in runs]
        return Measured(values, " > ".join(fmt(v, spec, unit) for v in values))
    return measure


def estimates(runs: Runs) -> Measured:
    """The first run's parameter estimates (judged by ``Converge``)."""
    d = runs[0].derived if runs[0] is not None else None
    return Measured(d, estimate_change(d))


def mean_estimates(runs: Runs) -> Measured:
    """The runs' estimates with the mean final θ̂ as the end (seed 000 Remark 3's best guess)."""
    d = identification_estimates([r.derived if r is not None else None for r in runs])
    return Measured(d, estimate_change(d))


def lower_errors(errors: Sequence[tuple[str, str, float]]) -> Measure:
    """The ``errors`` (metrics.csv column, unit, factor to it) of the first run → the second; which are lower."""
    def measure(runs: Runs) -> Measured:
        m0, m1 = (r.row if r is not None else None for r in runs)
        if not (m0 and m1):
            return Measured(None, "—")
        text = "; ".join(f"{k} {fmt(m0[k] * f, '.3g')} → {fmt(m1[k] * f, '.3g')} {u}" for k, u, f in errors)
        return Measured([m1[k] < m0[k] for k, _, _ in errors], text)
    return measure


def convergence_rate(runs: Runs) -> Measured:
    """FreeMotion's fitted rate of log|Δq| (1/s), with |Δq| at ``FREE_ERROR_AT``."""
    rate = derived_of(runs[0], "conv_rate")
    at = fmt(derived_of(runs[0], "joint_err_at_deg"), ".3g", "°")
    return Measured(rate, f"{fmt(rate, '.3g', ' /s')} (|Δq({FREE_ERROR_AT:g} s)| {at})")


def final_error_ratio(runs: Runs) -> Measured:
    """Final |Δq| of the second run over the first's (FreeMotion: Slotine-Li / parra_vega_free)."""
    a, b = (derived_of(r, "joint_err_final_rad") for r in runs)
    v = b / a if a and b else None
    return Measured(v, f"PV {fmt(a, '.2e', ' rad')}, SL {fmt(b, '.2e', ' rad')}, ratio {fmt(v, '.3g')}")


def _wall_series(d: dict[str, Any], quantity: str, unit: str) -> str:
    """``|Δz| a, b, c, final d m``: a WallPolish error at WALL_TIMES and at the end."""
    values = ", ".join(fmt(d.get(f"d{quantity}_{w:g}s"), ".2g") for w in WALL_TIMES)
    return f"|Δ{quantity}| {values}, final {fmt(d[f'd{quantity}_final'], '.2g')} {unit}"


def _ended(r: RunResult) -> str:
    return f"{r.row['termination']} at {r.derived['t_end']:.3f} s"


def wall_errors(runs: Runs) -> Measured:
    """The WallPolish position and force errors over time (judged by ``ConvergesBy``)."""
    r = runs[0]
    if r is None:
        return Measured(None, "—")
    parts = [_wall_series(r.derived, "z", "m"), _wall_series(r.derived, "f", "N")]
    if not r.completed:
        parts.append(_ended(r))
    return Measured(r.derived, "; ".join(parts))


def smoothness(runs: Runs) -> Measured:
    """Chattering index over torque RMS."""
    chattering, rms = metric_of(runs[0], "chattering"), metric_of(runs[0], "torque_rms")
    value = chattering / rms if chattering is not None and rms else None
    return Measured(value, f"{fmt(chattering, '.3g')} N m/step (RMS {fmt(rms, '.3g')})")


def m2_estimate(runs: Runs) -> Measured:
    """m̂2 at the start and the end (kg)."""
    start, end = derived_of(runs[0], "m2_hat_start"), derived_of(runs[0], "m2_hat_end")
    if end is None:
        return Measured(None, "—")
    return Measured((start, end), f"{start:.3g} → {end:.3g} kg")


def completion(runs: Runs) -> Measured:
    """Whether the run completed, and how and when it ended."""
    r = runs[0]
    return Measured(None, "—") if r is None else Measured(r.completed, _ended(r))


def force_error_paper_units(runs: Runs) -> Measured:
    """CircleConstraint's max force error after the transient, in the paper's units (and N)."""
    v = derived_of(runs[0], "force_err_max_post_paper_units")
    return Measured(v, f"{fmt(v, '.3g')} ({fmt(derived_of(runs[0], 'force_err_max_post'), '.3g', ' N')})")


def _mm(metres: float | None) -> str:
    """A length in m shown in mm (``—`` when missing)."""
    return fmt(metres * 1e3 if metres is not None else None, ".4g", " mm")


def collision_steps(runs: Runs) -> Measured:
    """Collision steps and the minimum clearance."""
    if runs[0] is None:
        return Measured(None, "—")
    steps = metric_of(runs[0], "collision_steps")
    return Measured(steps, f"collision steps {fmt(steps, '.0f')}, min clearance "
                           f"{_mm(metric_of(runs[0], 'min_clearance'))}")


def first_collision(runs: Runs) -> Measured:
    """Time of the first collision (``None``: never) and the minimum clearance."""
    first = metric_of(runs[0], "first_collision_time")
    return Measured(first, f"first collision {fmt(first, '.3g', ' s')}, min clearance "
                           f"{_mm(metric_of(runs[0], 'min_clearance'))}")


def first_collisions(runs: Runs) -> Measured:
    """First collision times of (computed torque, Slotine-Li): ``Ordering`` holds when Slotine-Li's is earlier."""
    ct, sl = (metric_of(r, "first_collision_time") for r in runs)
    return Measured([ct, sl], f"SL {fmt(sl, '.3g', ' s')}, CT {fmt(ct, '.3g', ' s')}")


__all__ = ["collision_steps", "completion", "convergence_rate", "derived_number", "derived_numbers", "estimates",
           "final_error_ratio", "first_collision", "first_collisions", "force_error_paper_units", "lower_errors",
           "m2_estimate", "mean_estimates", "smoothness", "wall_errors"]
