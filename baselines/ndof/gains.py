"""The gain schemas of the n-joint controllers (:mod:`baselines.ndof`) and their field types (pydantic v2).

As :mod:`baselines.gains` for the planar forms: each n-joint controller names its schema here with
:class:`~baselines.base.lazy_schema`, so importing the controllers needs numpy alone. A diagonal gain is
one number (for every entry) or a list of n (or p for an adaptation gain): its length is checked
against the arm at reset (:func:`baselines.ndof.common.diagonal`), not here.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import PlainValidator
from pydantic_core import PydanticCustomError

from baselines.gains import MAX_GAIN
from baselines.parra_vega_fine import STABILIZERS
from baselines.parra_vega_force import ESTIMATORS as FORCE_ESTIMATORS
from baselines.parra_vega_free import ESTIMATORS, INITIAL_ESTIMATES, PARAMETRIZATIONS
from baselines.slotine_li import SPACES
from constrained_envs.schema import Bool, StrictModel, choice, real


def _gain(unit: str = "") -> Any:
    """A finite scalar gain in ``(0, MAX_GAIN]``."""
    return real(0.0, MAX_GAIN, low_open=True, unit=unit)


def _diag_check(low_open: bool):
    allowed = f"a number or a list of numbers, each {'>' if low_open else '>='} 0 and <= {MAX_GAIN:g}"

    def check(value: Any) -> tuple[float, ...]:
        values = [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else value
        ok = isinstance(values, (list, tuple)) and len(values) > 0 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            and (v > 0 if low_open else v >= 0) and v <= MAX_GAIN for v in values)
        if not ok:
            raise PydanticCustomError("config", "must be {allowed}, got {got}", {"allowed": allowed,
                                                                                "got": repr(value)[:80]})
        return tuple(float(v) for v in values)

    return check


#: A diagonal gain, every entry > 0 (one number stands for all).
Diagonal = Annotated[tuple[float, ...], PlainValidator(_diag_check(True))]


#: A diagonal gain, every entry >= 0 (0 switches an entry off).
DiagonalOrZero = Annotated[tuple[float, ...], PlainValidator(_diag_check(False))]


def _theta_check(value: Any) -> tuple[float, ...] | None:
    if value is None:
        return None
    ok = isinstance(value, (list, tuple)) and len(value) > 0 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) <= 1e6
        for v in value)
    if not ok:
        raise PydanticCustomError("config", "must be {allowed}, got {got}", {
            "allowed": "null or a list of finite numbers in [-1e6, 1e6] (one per θ entry)", "got": repr(value)[:80]})
    return tuple(float(v) for v in value)


#: θ̂(t0): ``None`` (the estimated arm's θ) or p numbers (checked against the arm at reset).
InitialThetaN = Annotated[tuple[float, ...] | None, PlainValidator(_theta_check)]


# --- baselines.ndof.classic -----------------------------------------------------------------------
class PDGainsN(StrictModel):
    """Gains of :class:`~baselines.ndof.classic.PD`: ``K_P`` (N m/rad), ``K_D`` (N m s/rad), diagonal;
    ``gravity_compensation``."""

    K_P: Diagonal
    K_D: Diagonal
    gravity_compensation: Bool


class PDFFGainsN(StrictModel):
    """Gains of :class:`~baselines.ndof.classic.PDFeedForward`: ``K_P`` (N m/rad), ``K_D`` (N m s/rad), diagonal."""

    K_P: Diagonal
    K_D: Diagonal


class ComputedTorqueGainsN(StrictModel):
    """Gains of :class:`~baselines.ndof.classic.ComputedTorque`: ``K_P`` (1/s²) and ``K_V`` (1/s), diagonal."""

    K_P: Diagonal
    K_V: Diagonal


# --- baselines.ndof.slotine_li --------------------------------------------------------------------
class SlotineLiGainsN(StrictModel):
    """Gains of :class:`~baselines.ndof.slotine_li.SlotineLi` (the planar schema's fields, any length):
    ``Lambda`` (1/s), ``K_D`` (N m s/rad), ``K_P`` (N m/rad, no sliding only), ``Gamma`` (p or 1, ≥ 0),
    ``k`` (N m, ≥ 0), ``Phi`` (rad/s), ``adapt``, ``sliding``, ``space``, ``initial_theta`` (p numbers or null)."""

    Lambda: Diagonal
    K_D: Diagonal
    K_P: Diagonal
    Gamma: DiagonalOrZero
    k: DiagonalOrZero
    Phi: Diagonal
    adapt: Bool
    sliding: Bool
    space: choice(*SPACES)
    initial_theta: InitialThetaN


# --- baselines.ndof.parra_vega_free ---------------------------------------------------------------
class ParraVegaFreeGainsN(StrictModel):
    """The planar schema's fields, vectors of any length (see :class:`baselines.gains.ParraVegaFreeGains`)."""

    alpha: Diagonal
    kappa: _gain("1/s")
    gamma: DiagonalOrZero
    K_D: Diagonal
    Gamma: DiagonalOrZero
    delta: _gain("rad/s")
    P: DiagonalOrZero
    estimator: choice(*ESTIMATORS)
    initial_estimate: choice(*INITIAL_ESTIMATES)
    parametrization: choice(*PARAMETRIZATIONS)
    adapt: Bool


# --- baselines.ndof.parra_vega_force --------------------------------------------------------------
class ParraVegaForceGainsN(StrictModel):
    """The planar schema's fields (:class:`baselines.gains.ParraVegaForceGains`), vectors of any length."""

    gamma1: _gain()
    gamma2: _gain("N")
    K_d: Diagonal
    beta: _gain("1/kg")
    Gamma: DiagonalOrZero
    alpha: _gain("1/s")
    kappa: _gain("1/s")
    eta: _gain("1/s")
    delta: _gain()
    estimator: choice(*FORCE_ESTIMATORS)
    Gamma_w: Diagonal
    delta_w: _gain("N m")
    force_feedthrough: Bool
    integrate_force_first: Bool
    initial_theta: InitialThetaN


# --- baselines.ndof.parra_vega_fine ---------------------------------------------------------------
class ParraVegaFineGainsN(StrictModel):
    """The planar schema's fields (:class:`baselines.gains.ParraVegaFineGains`), vectors of any length."""

    Gamma: DiagonalOrZero
    K_s: Diagonal
    alpha: _gain("1/s")
    stabilizer: choice(*STABILIZERS)
    a: _gain("1/s")
    b: _gain("1/s")
    gamma: _gain("1/s")
    rho: _gain("m/s^2")
    boundary: _gain("m/s")
    initial_theta: InitialThetaN


__all__ = ["ComputedTorqueGainsN", "Diagonal", "DiagonalOrZero", "InitialThetaN", "PDFFGainsN", "PDGainsN",
           "ParraVegaFineGainsN", "ParraVegaForceGainsN", "ParraVegaFreeGainsN", "SlotineLiGainsN"]
