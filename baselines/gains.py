"""The gain schemas of the planar controllers and their field types (pydantic v2).

Each controller's ``Gains`` (e.g. :class:`PDGains` of :class:`~baselines.classic.PD`) is a
:class:`~constrained_envs.schema.StrictModel` defined here, away from the controller's module, so that
``import baselines`` needs numpy alone: the controller names its schema with
:class:`~baselines.base.lazy_schema`, and this module (with pydantic) is imported the first time a
controller class's ``Gains`` is read, i.e. when a controller is built and its gains validated.
Every field is required; an unknown, missing or out-of-range gain is a ``ValueError`` naming it
(``pd.K_P must be ...``, :func:`constrained_envs.schema.validate`).

Field types: :func:`gain` (a scalar), :func:`gain_vector` (a diagonal), :func:`adaptation_gain` (Γ on
the 7 base parameters) and :data:`InitialTheta` (θ̂(t0)). The n-joint schemas are in
:mod:`baselines.ndof.gains`.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import PlainValidator, model_validator
from pydantic_core import PydanticCustomError

from baselines.parra_vega_fine import STABILIZERS
from baselines.parra_vega_force import ESTIMATORS as FORCE_ESTIMATORS
from baselines.parra_vega_free import ESTIMATORS, INITIAL_ESTIMATES, PARAMETRIZATIONS, PHYSICAL_NAMES
from baselines.slotine_li import SPACES
from constrained_envs.model.params import THETA_NAMES
from constrained_envs.schema import Bool, StrictModel, choice, real, real_check, vector

#: Largest gain of any kind accepted: far above every tuned value (computed torque's K_P is 60000).
MAX_GAIN = 1e7


def gain(unit: str = "", zero: bool = False) -> Any:
    """A finite scalar gain in ``(0, MAX_GAIN]`` (``[0, MAX_GAIN]`` with ``zero``)."""
    return real(0.0, MAX_GAIN, low_open=not zero, unit=unit)


def gain_vector(n: int = 2, unit: str = "", zero: bool = False) -> Any:
    """A diagonal gain: ``n`` entries in ``(0, MAX_GAIN]`` (``[0, ...]`` with ``zero``), or one for all."""
    return vector(n, 0.0, MAX_GAIN, low_open=not zero, unit=unit)


def adaptation_gain() -> Any:
    """Γ as 7 diagonal entries (a scalar broadcasts), each ≥ 0.

    A zero entry freezes that base parameter (e.g. the friction b1, b2 of an
    arm without joint friction); ``0`` turns adaptation off.
    """
    return gain_vector(len(THETA_NAMES), zero=True)


#: θ̂(0): ``None`` (start at the estimated model) or 7 finite base parameters (θ1..θ5, b1, b2).
InitialTheta = vector(7, -1e6, 1e6, broadcast=False, nullable=True)


# --- baselines.classic ---------------------------------------------------------------------------
class PDGains(StrictModel):
    """Gains of :class:`~baselines.classic.PD`.

    ``K_P`` (N m/rad) and ``K_D`` (N m s/rad): diagonal, scalar or 2 entries.
    ``gravity_compensation`` adds ``Ĝ(q)`` of the estimated model.
    """

    K_P: gain_vector(unit="N m/rad")
    K_D: gain_vector(unit="N m s/rad")
    gravity_compensation: Bool


class PDFFGains(StrictModel):
    """Gains of :class:`~baselines.classic.PDFeedForward`: ``K_P`` (N m/rad), ``K_D`` (N m s/rad), diagonal."""

    K_P: gain_vector(unit="N m/rad")
    K_D: gain_vector(unit="N m s/rad")


class ComputedTorqueGains(StrictModel):
    """Gains of :class:`~baselines.classic.ComputedTorque`, diagonal, scalar or 2 entries.

    ``K_P`` (1/s²) and ``K_V`` (1/s) shape the error dynamics
    ``Δddq + K_V Δdq + K_P Δq = 0`` of the exact model, i.e. they are
    accelerations per error, not torques.
    """

    K_P: gain_vector(unit="1/s^2")
    K_V: gain_vector(unit="1/s")


# --- baselines.slotine_li -------------------------------------------------------------------------
class SlotineLiGains(StrictModel):
    """Gains of :class:`~baselines.slotine_li.SlotineLi` (diagonal matrices as a scalar or a list).

    * ``Lambda`` (1/s, 2 entries): sliding-surface slope; joint space, or
      task space (x, z) when ``space == "cartesian"``.
    * ``K_D`` (N m s/rad, 2): joint-space damping on ``s``.
    * ``K_P`` (N m/rad, 2): position gain, used only with ``sliding: false``.
    * ``Gamma`` (7, order of ``THETA_NAMES``): adaptation gain, entries
      ``>= 0`` (0 freezes that parameter). Units: the θ component's unit per
      (N m rad/s) per s.
    * ``k`` (N m, 2, ``>= 0``): robust-term amplitude, 0 (default) disables it.
    * ``Phi`` (rad/s, 2): boundary-layer thickness of the robust term.
    * ``adapt``: integrate θ̂ (``false``: fixed-model passivity controller).
    * ``sliding``: use the sliding surface (seed 004 eq. (7)) or not (eq. (3)).
    * ``space``: ``"joint"`` or ``"cartesian"`` reference.
    * ``initial_theta``: θ̂(0), ``null`` for the estimated model.
    """

    Lambda: gain_vector(unit="1/s")
    K_D: gain_vector(unit="N m s/rad")
    K_P: gain_vector(unit="N m/rad")
    Gamma: gain_vector(len(THETA_NAMES), zero=True)
    k: gain_vector(unit="N m", zero=True)
    Phi: gain_vector(unit="rad/s")
    adapt: Bool
    sliding: Bool
    space: choice(*SPACES)
    initial_theta: InitialTheta


# --- baselines.parra_vega_free --------------------------------------------------------------------
_GAMMA_ENTRY, _ = real_check(0.0, MAX_GAIN)


_GAMMA_ALLOWED = (f"a list of {len(PHYSICAL_NAMES)} (physical) or {len(THETA_NAMES)} (base) finite numbers "
                  f"in [0, {MAX_GAIN:g}]")


def _gamma_entries(value: Any) -> tuple[float, ...]:
    """Γ's entries (one per adapted parameter; a scalar is broadcast before, by the parametrization)."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) not in (len(PHYSICAL_NAMES), len(THETA_NAMES)):
        raise PydanticCustomError("config", "must be {allowed}, got {got}", {"allowed": _GAMMA_ALLOWED,
                                                                            "got": repr(value)})
    try:
        return tuple(_GAMMA_ENTRY(v) for v in value)
    except PydanticCustomError:
        raise PydanticCustomError("config", "must be {allowed}, got {got}",
                                  {"allowed": _GAMMA_ALLOWED, "got": repr(value)}) from None


class ParraVegaFreeGains(StrictModel):
    """Gains of :class:`~baselines.parra_vega_free.ParraVegaFree` (diagonal matrices as a scalar or a list).

    * ``alpha`` (1/s, 2): slope of ``S = Δdq + α Δq``.
    * ``kappa`` (1/s): decay rate of ``S_d`` (printed β in seed 002).
    * ``gamma`` (rad/s², 2, ``>= 0``): sliding-mode gain on ``∫ sat(S_q)``.
    * ``K_D`` (N m s/rad, 2): damping on ``S_r``.
    * ``Gamma`` (``>= 0``; 7 entries for ``base``, 4 for ``physical``):
      adaptation gain (the paper's Γ⁻¹).
    * ``delta`` (rad/s): boundary layer of ``sat(s) = s / (|s| + δ)``.
    * ``P`` (2, ``>= 0``): weight of the Theorem-2 term (``enhanced`` only).
    * ``estimator``: ``"gradient"`` (Theorem 1) or ``"enhanced"`` (Theorem 2).
    * ``initial_estimate``: ``"model"`` or ``"zero"``.
    * ``parametrization``: ``"base"`` (θ) or ``"physical"`` (m1, m2, b1, b2).
    * ``adapt``: integrate the estimates (``false`` keeps the initial ones).
    """

    alpha: gain_vector(unit="1/s")
    kappa: gain(unit="1/s")
    gamma: gain_vector(unit="rad/s^2", zero=True)
    K_D: gain_vector(unit="N m s/rad")
    Gamma: Annotated[tuple[float, ...], PlainValidator(_gamma_entries)]
    delta: gain(unit="rad/s")
    P: gain_vector(zero=True)
    estimator: choice(*ESTIMATORS)
    initial_estimate: choice(*INITIAL_ESTIMATES)
    parametrization: choice(*PARAMETRIZATIONS)
    adapt: Bool

    @model_validator(mode="before")
    @classmethod
    def _broadcast_gamma(cls, data: Any) -> Any:
        """A scalar Γ stands for every adapted parameter of the chosen parametrization."""
        if isinstance(data, dict) and data.get("parametrization") in PARAMETRIZATIONS:
            g = data.get("Gamma")
            if isinstance(g, (int, float, np.integer, np.floating)) and not isinstance(g, bool):
                data = {**data, "Gamma": [g] * _adapted(data["parametrization"])}
        return data

    @model_validator(mode="after")
    def _gamma_length(self) -> ParraVegaFreeGains:
        n = _adapted(self.parametrization)
        if len(self.Gamma) != n:
            raise ValueError(f"Gamma must have {n} entries with parametrization {self.parametrization!r}, "
                             f"got {len(self.Gamma)}")
        return self


def _adapted(parametrization: str) -> int:
    """Number of adapted parameters: 7 (θ) for ``base``, 4 (m1, m2, b1, b2) for ``physical``."""
    return len(THETA_NAMES) if parametrization == "base" else len(PHYSICAL_NAMES)


# --- baselines.parra_vega_force -------------------------------------------------------------------
class ParraVegaForceGains(StrictModel):
    """Gains of :class:`~baselines.parra_vega_force.ParraVegaForce`
    (the paper's values: ``configs/baselines/parra_vega_force.yaml``).

    * ``gamma1`` (rad/s², per unit sat) / ``gamma2`` (N): sliding-mode gains of
      the position and force surfaces (paper 10, 10).
    * ``K_d`` (N m s/rad): damping on S, diagonal, scalar or 2 entries (paper 10).
    * ``beta`` (1/kg): weight of the force surface in ``S`` (paper 5; see
      module docstring for the sampled-force limit).
    * ``Gamma``: adaptation gain, scalar or 7 diagonal entries ≥ 0 (paper 12
      on the mass/inertia parameters θ1..θ5; the arm's joint friction b1, b2
      is known to be 0 and not adapted by default).
    * ``alpha``, ``kappa``, ``eta`` (1/s): position slope, decay of ``S_dp`` and
      of ``S_dF``/force-integral gain (paper α = η = 2; κ not given, 2).
    * ``delta``: boundary layer of ``sat`` for both surfaces (paper 0.01).
    * ``estimator``: ``"gradient"`` (eq. 19), ``"robust"`` (eq. 37), ``"vss"`` (eq. 43).
    * ``Gamma_w``: n×n diagonal weight of eqs. (37)/(43), not given by the
      paper; unused by ``"gradient"``. 0.01–0.1 measured stable on
      WallPolish, 1.0 diverges within 15 ms.
    * ``delta_w`` (N m): boundary layer of the vss estimator's sat.
    * ``force_feedthrough``: keep ``J_φ⁺ᵀ Δλ`` in ``ddq_r`` (seed 001 eq. 10
      differentiated); ``False`` drops it (SPEC §3.4: then β ≤ 0.2 converges
      with a sampled force).
    * ``integrate_force_first``: ``ΔF(t_k)`` already includes ``Δλ_k dt``
      for k ≥ 1 (right rectangle: the newest force sample is used at once;
      ``ΔF(t0) = 0``). ``False``
      integrates it after the torque (left rectangle, the continuous-time
      structure: then ``u`` is affine in ``f_n``). With a force sampled one
      step late, ``False`` adds a second step of lag to the force integral
      and makes β = 0.2 without feed-through chatter at ~10 N, while β = 0.1
      *with* it then converges (it chatters at ~9 N with ``True``); both
      orderings agree in the ideal simulation (measured on WallPolish).
    * ``initial_theta``: θ̂(t0), ``null`` for the estimated model.
    """

    gamma1: gain()
    gamma2: gain(unit="N")
    K_d: gain_vector(unit="N m s/rad")
    beta: gain(unit="1/kg")
    Gamma: adaptation_gain()
    alpha: gain(unit="1/s")
    kappa: gain(unit="1/s")
    eta: gain(unit="1/s")
    delta: gain()
    estimator: choice(*FORCE_ESTIMATORS)
    Gamma_w: gain_vector()
    delta_w: gain(unit="N m")
    force_feedthrough: Bool
    integrate_force_first: Bool
    initial_theta: InitialTheta


# --- baselines.parra_vega_fine --------------------------------------------------------------------
class ParraVegaFineGains(StrictModel):
    """Gains of :class:`~baselines.parra_vega_fine.ParraVegaFine`
    (seed 000 §6 values: ``configs/baselines/parra_vega_fine.yaml``).

    * ``Gamma``: adaptation gain, scalar or 7 diagonal entries ≥ 0 (paper 5
      on θ1..θ5; the known-zero joint friction b1, b2 is not adapted by default).
    * ``K_s`` (N m s/rad): damping on S, diagonal (paper (50, 10)).
    * ``alpha`` (1/s): slope of the position surface (paper 10).
    * ``stabilizer``: ``"baumgarte"`` (eq. 27) or ``"sliding"`` (eq. 29).
    * ``a``, ``b`` (1/s): Baumgarte poles (paper 10, 50).
    * ``gamma`` (1/s): slope of the sliding constraint surface (paper 10).
    * ``rho`` (m/s²): sliding-mode gain, not given by the paper; needs
      ``rho · dt / boundary ≲ 2`` at 1 kHz (SPEC §3.5: 10–20 works).
    * ``boundary`` (m/s): boundary layer of the sliding-mode sat (paper 0.01).
    * ``initial_theta``: θ̂(t0), ``null`` for the estimated model.
    """

    Gamma: adaptation_gain()
    K_s: gain_vector(unit="N m s/rad")
    alpha: gain(unit="1/s")
    stabilizer: choice(*STABILIZERS)
    a: gain(unit="1/s")
    b: gain(unit="1/s")
    gamma: gain(unit="1/s")
    rho: gain(unit="m/s^2")
    boundary: gain(unit="m/s")
    initial_theta: InitialTheta


# --- baselines.su_stepanenko ----------------------------------------------------------------------
class SuStepanenkoGains(StrictModel):
    """Gains of :class:`~baselines.su_stepanenko.SuStepanenko`
    (seed 003 §V values: ``configs/baselines/su_stepanenko.yaml``).

    * ``K_d`` (N m s/rad): PD gain on ``L s1``, diagonal n×n (paper 5).
    * ``K_lambda`` (1): force feedback gain ≥ 0 (paper 0.8).
    * ``eta``: adaptation rates η1..η3 (3 entries or a scalar; paper 4.5).
    * ``rho0``: initial adaptive gains ρ̂(0) ≥ 0 (paper (2, 1, 1)); units
      kg m² (ρ̂1), kg m² (ρ̂2), N m (ρ̂3).
    * ``epsilon`` (rad/s): boundary layer (paper 0.05).
    * ``Lambda`` (1/s): slope of ``s1`` (not given in the paper; SPEC §4.2 uses 10).
    """

    K_d: gain_vector(unit="N m s/rad")
    K_lambda: gain(zero=True)
    eta: gain_vector(3, zero=True)
    rho0: gain_vector(3, zero=True)
    epsilon: gain(unit="rad/s")
    Lambda: gain(unit="1/s")


__all__ = ["MAX_GAIN", "ComputedTorqueGains", "InitialTheta", "PDFFGains", "PDGains", "ParraVegaFineGains",
           "ParraVegaForceGains", "ParraVegaFreeGains", "SlotineLiGains", "SuStepanenkoGains", "adaptation_gain",
           "gain", "gain_vector"]
