"""The plant of the papers' *ideal-constraint* simulation: the numpy arm model as a DAE (seeds 000–003).

A model of the plant, not a controller: any :class:`~constrained_envs.interfaces.Controller`
runs on it (``constrained-reproduce`` compares it with PyBullet). It was
``baselines/ideal_sim.py``; the API is unchanged.

The constrained arm is the DAE of SPEC §1–§2,

    H(q) ddq + (B0 + C(q, dq)) dq + G(q) = u − J_φᵀ f_n,      φ(q) = 0,

with the constraint imposed at acceleration level with Baumgarte
stabilisation of the drift,

    J_φ ddq + dJ_φ dq = −2a dφ − a² φ          (a = ``baumgarte``, 1/s),

solved for ``(ddq, f_n)`` every step. ``f_n`` (N) is the normal force of the
surface on the tool (``≥ 0`` pushing the tool away); it is *bilateral* here and
may go negative, as in the papers. ``bilateral=False`` is free motion: the
surface is only recorded (φ of the real surface, clearance ``−φ − tool_radius``
and the first time it is ≤ 0), used for FineMotion, whose constraint is virtual.

**The algebraic force loop.** In the papers the multiplier is computed
simultaneously with the control, so a controller whose torque depends on the
force of the same instant (Parra-Vega's ``J_φ⁺ᵀ Δλ`` in ``ddq_r``, Su-Stepanenko's
``λ_c = λ_d − K_λ(λ − λ_d)``) closes an *algebraic* loop. We solve it as a
fixed point each step. With ``g(u) = [J_φ H⁻¹(u − b) − rhs] / (J_φ H⁻¹ J_φᵀ)``
the constraint force the true arm develops under torque ``u``
(``b = (B0 + C) dq + G``, ``rhs = −dJ_φ dq − 2a dφ − a²φ``), we need
``f = g(u(f))`` where ``u(f)`` is the controller's torque when it measures
``f``:

1. ``u(f)`` is evaluated on throw-away *probe* copies of the controller
   (``copy.deepcopy``; context, model, surface and gains shared), so the
   real controller's integrators and estimates are untouched;
2. secant iteration: probe at ``f_a`` = the previous step's force, model
   ``u(f) ≈ u_a + u_f (f − f_a)`` with the previous step's slope ``u_f``
   (first step: a probe at ``f_a + 1`` N), solve the linear equation
   ``f = [rhs − J_φ H⁻¹(u_a − u_f f_a − b)] / [J_φ H⁻¹ u_f − J_φ H⁻¹ J_φᵀ]``,
   probe at that ``f`` and stop when ``|g(u(f)) − f| ≤ tol``; otherwise
   update the slope from the last two probes and repeat. A controller
   affine in ``f`` converges at the first check (2 probes per step);
3. the real controller is called once with the converged ``f`` and the
   arm is integrated with ``g`` of the torque it returned. The difference
   (``force_mismatch`` in the trace) is the unconverged residual.

A controller that uses no force (fine motion, free motion) gives ``u_f = 0``
and step 2 is the ordinary constraint-force solve. To model a real,
sampled sensor instead, wrap the controller in :class:`DelayedForce`: it
hands the inner controller the force of the previous physics step, so
``u_f = 0`` and the loop is no longer algebraic (SPEC §3.4: the paper's β = 5
then diverges).

**Integration: a digital controller on a continuous plant.** The controller
is called once per control period ``dt`` at ``t_k`` (its integrators and
estimates advance once per period, as on a real robot and in PyBullet) and its
torque ``u_k`` is held over ``[t_k, t_k + dt)`` (zero-order hold). The force
loop above is solved once per period, at ``t_k``: the controller measures only
that sample. Between samples the plant is the DAE under the held ``u_k``;
wherever its state is evaluated, the constraint force is ``g(u_k)`` at that
state (``J_φ``, ``dJ_φ``, φ, ``H`` and ``b`` of that state), so the
constrained acceleration is ``ddq = H⁻¹(u_k − b − J_φᵀ g(u_k))``.

* ``integrator="rk4"`` (default; the papers' claims are about the continuous
  system): ``substeps`` classical Runge-Kutta steps of ``dt / substeps`` per
  period, each of the four stages with its own constrained acceleration. Its
  global error against the exact sampled-data system is O((dt/substeps)⁴);
  the ZOH itself is exact (it is what the digital controller does), so with
  feedback the result differs from a continuous-time controller at O(dt).
* ``integrator="euler"``: one semi-implicit (symplectic) Euler step per
  period — ``dq += dt ddq``, ``q += dt dq`` — as PyBullet integrates
  (SPEC §6: first order). Kept to cross-check PyBullet: ideal-Euler vs
  PyBullet isolates contact and sensing, RK4 vs Euler the integration.

Trace rows hold the state at ``t_k`` and the acceleration and force of the
first stage (at ``t_k``). Every controller is reset with ``context`` at the
start; its ``dt`` must equal ``dt``. Times start at ``context.t0``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from constrained_envs.interfaces import Controller, ControllerContext, Measurement, Reference
from constrained_envs.model.constraints import Constraint
from constrained_envs.model.dynamics import inverse_dynamics, mass_matrix
from constrained_envs.model.kinematics import tool_position
from constrained_envs.model.params import ArmParams
from constrained_envs.sensing import DelayLine

#: Keys of the arrays returned by :func:`simulate_ideal` (besides ``signals``).
TRACE_KEYS = (
    "t", "q", "dq", "ddq", "tau", "f_n", "phi", "clearance", "x", "q_d", "x_d", "f_d",
    "force_mismatch",
)
#: ``integrator`` values of :func:`simulate_ideal` (module doc); the first is the default.
INTEGRATORS = ("rk4", "euler")


class DelayedForce:
    """Controller wrapper that measures the contact force ``steps`` physics steps late.

    The inner controller receives the force vector and normal force of the
    measurement ``steps`` calls earlier (the first measurement is held until
    then), with the current time and joint state. Models a sampled force
    sensor, as in PyBullet where the contact force read at step k was solved in
    step k − 1 (SPEC §3.4); the delay is the env's sensor delay line
    (:class:`constrained_envs.sensing.DelayLine`).
    """

    def __init__(self, inner: Controller, steps: int = 1) -> None:
        if steps < 1:
            raise ValueError(f"DelayedForce.steps must be >= 1, got {steps}")
        self.inner = inner
        self.steps = steps
        self._line = DelayLine(steps)

    @property
    def gains(self) -> Any:
        return getattr(self.inner, "gains", None)

    def reset(self, context: ControllerContext) -> None:
        self._line.clear()
        self.inner.reset(context)

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        fx, fz, f_n = self._line.push((measurement.fx, measurement.fz, measurement.normal_force))
        return self.inner.torque(measurement._replace(fx=fx, fz=fz, normal_force=f_n), reference)

    def signals(self) -> dict[str, float]:
        return self.inner.signals()


def _shared_memo(controller: Any, context: ControllerContext) -> dict[int, Any]:
    """deepcopy memo that shares the immutable context, model, surface and gains."""
    shared = [context, context.model, context.constraint, context.torque_limit]
    obj = controller
    while obj is not None:
        shared.append(getattr(obj, "gains", None))
        obj = getattr(obj, "inner", None)
    return {id(x): x for x in shared if x is not None}


def _probe(controller: Controller, memo: dict[int, Any], meas: Measurement,
           ref: Reference) -> np.ndarray:
    """Torque of a throw-away copy of ``controller`` (its state is left untouched)."""
    clone = copy.deepcopy(controller, dict(memo))
    return np.asarray(clone.torque(meas, ref), dtype=float)


def _solve_force(
    controller: Controller,
    memo: dict[int, Any],
    t: float,
    q: np.ndarray,
    dq: np.ndarray,
    normal: np.ndarray,
    ref: Reference,
    JHinv: np.ndarray,
    m_inv: float,
    bias: np.ndarray,
    rhs: float,
    f_a: float,
    slope: np.ndarray | None,
    tol: float = 1e-9,
    max_iter: int = 30,
) -> tuple[float, np.ndarray]:
    """Measured force ``f`` with ``f = g(u(f))`` by secant iteration on probes (module doc).

    Returns ``f`` and the last slope ``du/df`` (N m / N) for the next step.
    """

    def u_of(f: float) -> np.ndarray:
        return _probe(controller, memo, Measurement.from_arrays(t, q, dq, -normal * f, f), ref)

    def g_of(u: np.ndarray) -> float:
        return (float(JHinv @ (u - bias)) - rhs) / m_inv

    u_a = u_of(f_a)
    if slope is None:
        slope = u_of(f_a + 1.0) - u_a
    f = f_a
    for _ in range(max_iter):
        den = float(JHinv @ slope) - m_inv
        if abs(den) < 1e-12 * m_inv:
            raise ValueError("algebraic force loop is singular (du/df cancels J_phi^T)")
        f = (rhs - float(JHinv @ (u_a - slope * f_a - bias))) / den
        u = u_of(f)
        if abs(g_of(u) - f) <= tol * (1.0 + abs(f)):
            break
        if f != f_a:
            slope = (u - u_a) / (f - f_a)
        f_a, u_a = f, u
    return f, slope


class _Plant(NamedTuple):
    """Terms of the true arm's constrained dynamics at one state ``(q, dq)``."""

    Hinv: np.ndarray         # H(q)⁻¹ (1/(kg m²))
    bias: np.ndarray         # (B0 + C) dq + G (N m)
    J: np.ndarray | None     # J_φ (m/rad); None in free motion
    JHinv: np.ndarray | None  # J_φ H⁻¹
    m_inv: float             # J_φ H⁻¹ J_φᵀ (1/kg)
    rhs: float               # −dJ_φ dq − 2a dφ − a² φ (m/s²)


def _plant(arm: ArmParams, surface: Constraint | None, a: float, q: np.ndarray,
           dq: np.ndarray) -> _Plant:
    """Plant terms at ``(q, dq)``; ``surface`` None is free motion, ``a`` the Baumgarte rate (1/s)."""
    Hinv = np.linalg.inv(mass_matrix(arm, q))
    bias = inverse_dynamics(arm, q, dq, np.zeros(2))
    if surface is None:
        return _Plant(Hinv, bias, None, None, math.nan, math.nan)
    phi = surface.surface_value(tool_position(arm, q))
    J = surface.J_phi(arm, q)
    dJ = surface.dJ_phi(arm, q, dq)
    rhs = -float(dJ @ dq) - 2.0 * a * float(J @ dq) - a * a * phi
    JHinv = J @ Hinv
    return _Plant(Hinv, bias, J, JHinv, float(JHinv @ J), rhs)


def _acceleration(plant: _Plant, u: np.ndarray) -> tuple[np.ndarray, float]:
    """``(ddq, f_n)`` under torque ``u``: ``f_n = g(u)`` (module doc), ``ddq = H⁻¹(u − b − J_φᵀ f_n)``."""
    if plant.J is None:
        return plant.Hinv @ (u - plant.bias), 0.0
    f = (float(plant.JHinv @ (u - plant.bias)) - plant.rhs) / plant.m_inv
    return plant.Hinv @ (u - plant.bias - plant.J * f), f


def _advance(arm: ArmParams, surface: Constraint | None, a: float, q: np.ndarray,
             dq: np.ndarray, ddq: np.ndarray, u: np.ndarray, dt: float, integrator: str,
             substeps: int) -> tuple[np.ndarray, np.ndarray]:
    """State at ``t + dt`` from ``(q, dq)`` at ``t`` under the held torque ``u`` (module doc).

    ``ddq`` is the constrained acceleration at ``(q, dq)`` (the first stage).
    """
    h = dt / substeps
    for i in range(substeps):
        if i:
            ddq = _acceleration(_plant(arm, surface, a, q, dq), u)[0]
        if integrator == "euler":
            dq = dq + h * ddq  # semi-implicit Euler
            q = q + h * dq
            continue
        dq2 = dq + 0.5 * h * ddq
        ddq2 = _acceleration(_plant(arm, surface, a, q + 0.5 * h * dq, dq2), u)[0]
        dq3 = dq + 0.5 * h * ddq2
        ddq3 = _acceleration(_plant(arm, surface, a, q + 0.5 * h * dq2, dq3), u)[0]
        dq4 = dq + h * ddq3
        ddq4 = _acceleration(_plant(arm, surface, a, q + h * dq3, dq4), u)[0]
        q = q + (h / 6.0) * (dq + 2.0 * dq2 + 2.0 * dq3 + dq4)
        dq = dq + (h / 6.0) * (ddq + 2.0 * ddq2 + 2.0 * ddq3 + ddq4)
    return q, dq


def _check(surface: Constraint | None, context: ControllerContext, dt: float, bilateral: bool, integrator: str,
           substeps: int) -> None:
    if bilateral and surface is None:
        raise ValueError("bilateral=True needs a surface")
    if abs(float(context.dt) - dt) > 1e-12:
        raise ValueError(f"context.dt = {context.dt} must equal the simulation dt = {dt}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {list(INTEGRATORS)}, got {integrator!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")


class _ForceLoop:
    """What the controller measures at each sample: the solved force of the algebraic loop (bilateral), else
    none; keeps the previous force and the loop's slope ``du/df`` between samples (module doc)."""

    def __init__(self, controller: Controller, context: ControllerContext, bilateral: bool) -> None:
        self.controller, self.bilateral = controller, bilateral
        self.memo = _shared_memo(controller, context) if bilateral else {}
        self.f_prev = 0.0
        self.slope: np.ndarray | None = None

    def measurement(self, t: float, q: np.ndarray, dq: np.ndarray, normal: np.ndarray, ref: Reference,
                    plant: _Plant) -> Measurement:
        if not self.bilateral:
            return Measurement.from_arrays(t, q, dq, np.zeros(2), 0.0)
        f_seen, self.slope = _solve_force(self.controller, self.memo, t, q, dq, normal, ref, plant.JHinv,
                                          plant.m_inv, plant.bias, plant.rhs, self.f_prev, self.slope)
        return Measurement.from_arrays(t, q, dq, -normal * f_seen, f_seen)


def _diverged(u: np.ndarray, dq: np.ndarray, f: float, limit: float) -> bool:
    """True when the torque, the velocity or the force is not finite or beyond ``limit``."""
    return not (np.all(np.isfinite(u)) and np.all(np.isfinite(dq)) and math.isfinite(f)
                and abs(f) < limit and np.max(np.abs(u)) < limit and np.max(np.abs(dq)) < limit)


def _record(out: dict[str, np.ndarray], k: int, **values: Any) -> None:
    for key, value in values.items():
        out[key][k] = value


def _empty_trace(n: int) -> dict[str, np.ndarray]:
    return {key: np.full((n, 2) if key in ("q", "dq", "ddq", "tau", "x", "q_d", "x_d") else n, np.nan)
            for key in TRACE_KEYS}


def _finish(out: dict[str, np.ndarray], steps: int, sig_rows: list[dict[str, float]], first_touch: float,
            diverged: bool) -> dict[str, Any]:
    """The first ``steps`` rows, the controller's signals per row (NaN where a key is missing) and the scalars."""
    trace: dict[str, Any] = {key: val[:steps] for key, val in out.items()}
    keys = sorted({key for row in sig_rows for key in row})
    trace["signals"] = {key: np.array([row.get(key, math.nan) for row in sig_rows]) for key in keys}
    trace["first_touch_time"] = np.array(first_touch)
    trace["diverged"] = np.array(diverged)
    trace["steps"] = np.array(steps)
    return trace


def simulate_ideal(arm: ArmParams, surface: Constraint | None, controller: Controller, context: ControllerContext,
                   reference: Callable[[float], Reference], q0: np.ndarray, dq0: np.ndarray, duration: float,
                   dt: float = 1e-3, bilateral: bool = True, tool_radius: float = 0.0, *,
                   integrator: str = INTEGRATORS[0], substeps: int = 1, baumgarte: float = 100.0,
                   divergence_limit: float = 1e6) -> dict[str, Any]:
    """Roll out ``controller`` on the ideal constrained (or free) arm.

    ``arm`` is the TRUE arm; ``surface`` the real surface (its growth offset
    is ignored for physics; ``None`` only with ``bilateral=False``).
    ``reference(t)`` gives the :class:`Reference` at time ``t`` (s).
    ``dt`` (s) is the control period; ``integrator`` (one of
    :data:`INTEGRATORS`) advances the plant over it in ``substeps`` equal
    steps with the torque held (module doc). ``baumgarte`` (1/s) is the
    critically damped drift stabilisation ``a``; the run stops early
    (``diverged`` true) when a state, torque or force exceeds
    ``divergence_limit`` or is not finite.

    Returns arrays with one row per control period k (state at ``t_k``, torque held over
    ``[t_k, t_k + dt)``): ``t``, ``q``, ``dq``, ``ddq``, ``f_n`` (N, the physical constraint
    force), ``tau``, ``force_mismatch`` (N, physical minus measured), ``phi`` (m, real surface),
    ``clearance`` (m), ``x`` (tool centre, m), ``q_d``, ``x_d``, ``f_d``; the controller's signals
    under ``signals`` (NaN where a key is missing); ``first_touch_time`` (s, NaN if never),
    ``diverged``, ``steps``.
    """
    _check(surface, context, dt, bilateral, integrator, substeps)
    n = int(round(duration / dt))
    q, dq = np.array(q0, dtype=float), np.array(dq0, dtype=float)
    a = float(baumgarte)
    dyn_surface = surface if bilateral else None  # the plant's constraint (None: free motion)
    out = _empty_trace(n)
    sig_rows: list[dict[str, float]] = []
    controller.reset(context)
    loop = _ForceLoop(controller, context, bilateral)
    first_touch, diverged, steps = math.nan, False, n
    with np.errstate(all="ignore"):
        for k in range(n):
            t = float(context.t0) + k * dt
            ref = reference(t)
            plant = _plant(arm, dyn_surface, a, q, dq)
            p = tool_position(arm, q)
            phi = surface.surface_value(p) if surface is not None else math.nan
            meas = loop.measurement(t, q, dq, surface.gradient(p) if surface is not None else None, ref, plant)
            u = np.asarray(controller.torque(meas, ref), dtype=float)
            ddq, f = _acceleration(plant, u)  # f: the force consistent with u
            clearance = -phi - tool_radius
            if clearance <= 0.0 and math.isnan(first_touch) and not bilateral:
                first_touch = t
            _record(out, k, t=t, q=q, dq=dq, ddq=ddq, tau=u, f_n=f, phi=phi, clearance=clearance, x=p, q_d=ref.q,
                    x_d=ref.x, f_d=ref.f_d, force_mismatch=f - meas.normal_force)
            sig_rows.append(controller.signals())
            loop.f_prev = f
            q, dq = _advance(arm, dyn_surface, a, q, dq, ddq, u, dt, integrator, substeps)
            if _diverged(u, dq, f, divergence_limit):
                diverged, steps = True, k + 1
                break
    return _finish(out, steps, sig_rows, first_touch, diverged)


__all__ = ["INTEGRATORS", "TRACE_KEYS", "DelayedForce", "simulate_ideal"]
