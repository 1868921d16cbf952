"""The papers' claims (SPEC §4), as data: statement, the paper's value, the runs read, the rule, the cause.

Every number a claim shows that is also a setting — a gain (κ, δ, β, Λ, Γ,
K_P), a task value (the true m2, the mean desired force, durations, start
offsets, transient times) — is read from ``configs/baselines`` (``load_gains``)
or ``configs/tasks`` (``make_task``), never typed again. What remains typed
here is the papers' own numbers and the thresholds this reproduction chose
(each shown in the claim's rule). :func:`paper_claims` lists them in report order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from typing import Any

from agents.experiments.reproduction.claims import (
    Claim,
    Measure,
    Measured,
    derived_number,
    derived_of,
    fmt,
    metric_of,
    signed,
)
from agents.experiments.reproduction.derived import FIT_WINDOW, FREE_ERROR_AT, SQ_AFTER, WALL_TIMES
from agents.experiments.reproduction.rules import (
    AllLower,
    Below,
    CollidesAt,
    Converge,
    ConvergesBy,
    DoesNotComplete,
    Factor,
    NeverCollides,
    Ordering,
    RatioAtLeast,
    Toward,
    estimate_change,
)
from agents.experiments.reproduction.runs import (
    IDENTIFICATION_LABELS,
    IDENTIFIED_FOLLOW_UPS,
    identification_estimates,
)
from agents.experiments.reproduction.simulation import RunResult
from baselines.base import load_gains
from constrained_envs.tasks import make_task

#: PayloadTracking controllers in the paper's order, their names and max joint errors (°, seed 004).
PAYLOAD_CONTROLLERS = (("pd", "PD", 7.5), ("pd_ff", "PD+FF", 3.0),
                       ("adaptive_nosliding", "adaptive w/o sliding surface", 0.5),
                       ("slotine_li", "Slotine-Li (Λ={Lambda:g})", 0.08))
#: Errors compared by the IdentifiedStart claims: (metrics.csv column, unit, factor to the unit).
IDENTIFIED_ERRORS = {
    "WallPolish": (("force_err_rms_post", "N", 1.0), ("task_err_rms_post", "mm", 1e3)),
    "FineMotion": (("task_err_rms_post", "mm", 1e3), ("task_err_max_post", "mm", 1e3)),
}
#: WallPolish convergence: errors within this fraction of the start error / mean desired force.
WALL_FRACTION = 0.05
#: Smooth torques: chattering index / torque RMS at most this.
SMOOTH_RATIO = 0.01
#: CircleConstraint "q1 tracks": max |Δq1| at most this (°).
CIRCLE_Q1_DEG = 5.0


def _gain(controller: str, task: str, key: str, gain_set: str | None = None) -> Any:
    return load_gains(controller, task, gain_set)[key]


def _task(name: str) -> Any:
    return make_task(name).config


def _mm(metres: float | None) -> str:
    """A length in m shown in mm (``—`` when missing)."""
    return fmt(metres * 1e3 if metres is not None else None, ".4g", " mm")


def _payload() -> list[Claim]:
    lam = _gain("slotine_li", "PayloadTracking", "Lambda")
    gamma = _gain("slotine_li", "PayloadTracking", "Gamma")
    labels = tuple(label for label, _, _ in PAYLOAD_CONTROLLERS)
    names = [name.format(Lambda=lam) for _, name, _ in PAYLOAD_CONTROLLERS]
    key = "joint_err_componentwise_max_deg"

    def errors(runs: Sequence[RunResult | None]) -> Measured:
        values = [derived_of(r, key) for r in runs]
        return Measured(values, " > ".join(fmt(v, ".3g", "°") for v in values))

    task = _task("PayloadTracking")
    claims = [Claim("PayloadTracking", labels,
                    "PayloadTracking: max joint error PD > PD+FF > adaptive w/o sliding > Slotine-Li",
                    " > ".join(f"{p:g}°" for _, _, p in PAYLOAD_CONTROLLERS), Ordering(), errors,
                    f"Γ not given by seed 004 ({gamma:g} I chosen); trajectory not given")]
    claims += [Claim("PayloadTracking", (label,), f"PayloadTracking: max joint error, {name}", f"{p:g}°",
                     Factor(p, "max componentwise |Δq_i|"), derived_number(key, ".3g", "°"),
                     "adaptive numbers scale with the unpublished Γ (SPEC §4.4: 0.5° needs Γ≈15 I, 0.08° Γ≈50 I); "
                     f"point-to-point law not given (fifth-order, {task.move_time:g} s chosen)")
               for (label, _, p), name in zip(PAYLOAD_CONTROLLERS, names)]
    claims.append(Claim("PayloadSines", ("slotine_li",),
                        "PayloadTracking sum-of-sines: θ̂ converges toward θ (Slotine-Li)", "converge (Example 3)",
                        Converge(), _estimates,
                        f"only the task's {task.duration:g} s of excitation; our sum of sines and Γ = {gamma:g} I "
                        "are choices (the paper prints neither)"))
    claims.append(Claim("PayloadLine", ("slotine_li_cartesian",), "PayloadTracking Cartesian line: max path error "
                        "(x or y)", "≈ 8e-4 m", Factor(8e-4), derived_number("task_err_componentwise_max", ".3g", " m"),
                        "line A→B, time law and Γ not given by seed 004 (our choices)"))
    return claims


def _estimates(runs: Sequence[RunResult | None]) -> Measured:
    """Measure: the first run's estimates (judged by :class:`Converge`)."""
    d = runs[0].derived if runs[0] is not None else None
    return Measured(d, estimate_change(d))


def _mean_estimates(runs: Sequence[RunResult | None]) -> Measured:
    """Measure: the runs' estimates with the mean final θ̂ as the end (seed 000 Remark 3's best guess)."""
    d = identification_estimates([r.derived if r is not None else None for r in runs])
    return Measured(d, estimate_change(d))


def _identification() -> list[Claim]:
    free = _task("FreeMotion")
    claims = [Claim("Identification", IDENTIFICATION_LABELS,
                    "Identification (seed 000 Remark 3): mean final θ̂ of a·sin(ωt) runs on the WallPolish arm is a "
                    "better guess than the model", "best guess of θ (no number)", Converge(), _mean_estimates,
                    f"short runs ({free.duration:g} s) and Γ = {_gain('slotine_li', 'FreeMotion', 'Gamma'):g} I "
                    "(FreeMotion gains)")]
    for follow_up in IDENTIFIED_FOLLOW_UPS:
        claims.append(Claim(
            "IdentifiedStart", (f"{follow_up.label}_model", f"{follow_up.label}_identified"),
            f"Identification → θ̂ as the initial guess of {follow_up.label} ({follow_up.task}): errors from the "
            "model → from the identified θ̂", "improves (qualitative)", AllLower(),
            _lower_errors(IDENTIFIED_ERRORS[follow_up.task]),
            "the identified θ̂ is only as good as the identification runs (see the row above)"))
    return claims


def _lower_errors(errors: tuple[tuple[str, str, float], ...]) -> Measure:
    """Measure: the ``errors`` of the first run → the second, and which are lower in the second."""
    def measure(runs: Sequence[RunResult | None]) -> Measured:
        m0, m1 = (r.row if r is not None else None for r in runs)
        if not (m0 and m1):
            return Measured(None, "—")
        text = "; ".join(f"{k} {fmt(m0[k] * f, '.3g')} → {fmt(m1[k] * f, '.3g')} {u}" for k, u, f in errors)
        return Measured([m1[k] < m0[k] for k, _, _ in errors], text)
    return measure


def _free_motion() -> list[Claim]:
    kappa = _gain("parra_vega_free", "FreeMotion", "kappa")
    delta = _gain("parra_vega_free", "FreeMotion", "delta")
    duration = _task("FreeMotion").duration

    def rate(runs: Sequence[RunResult | None]) -> Measured:
        r = derived_of(runs[0], "conv_rate")
        at = fmt(derived_of(runs[0], "joint_err_at_deg"), ".3g", "°")
        return Measured(r, f"{fmt(r, '.3g', ' /s')} (|Δq({FREE_ERROR_AT:g} s)| {at})")

    def ratio(runs: Sequence[RunResult | None]) -> Measured:
        a, b = (derived_of(r, "joint_err_final_rad") for r in runs)
        v = b / a if a and b else None
        return Measured(v, f"PV {fmt(a, '.2e', ' rad')}, SL {fmt(b, '.2e', ' rad')}, ratio {fmt(v, '.3g')}")

    return [
        Claim("FreeMotion", ("parra_vega_free",), "FreeMotion parra_vega_free: exponential convergence, fitted rate "
              f"of log|Δq| over {FIT_WINDOW[0]:g}–{FIT_WINDOW[1]:g} s vs κ = {kappa:g}", f"rate κ = {kappa:g} /s",
              Factor(kappa), rate, "the sat boundary layer δ and the estimates' transient set the late error"),
        Claim("FreeMotion", ("parra_vega_free",), f"FreeMotion parra_vega_free: max |S_q| after {SQ_AFTER:g} s ≈ 0 "
              f"(threshold: boundary layer δ = {delta:g})", "≈ 0", Below(delta, f"δ={delta:g}"),
              derived_number("max_abs_Sq_after"), "reaching phase while Ĥ ≈ 0 from zero estimates (SPEC §3.3)"),
        Claim("FreeMotion", ("parra_vega_free", "slotine_li"),
              f"FreeMotion: |Δq| at {duration:g} s, Slotine-Li / parra_vega_free", "100–2000× (SPEC numpy ref.)",
              RatioAtLeast(100), ratio, "PV's final error is set by the boundary layer δ, SL's by its "
              f"Λ = {_gain('slotine_li', 'FreeMotion', 'Lambda'):g} and Γ"),
    ]


def _wall_series(d: dict[str, Any], quantity: str, unit: str) -> str:
    """``|Δz| a, b, c, final d m``: a WallPolish error at WALL_TIMES and at the end."""
    values = ", ".join(fmt(d.get(f"d{quantity}_{w:g}s"), ".2g") for w in WALL_TIMES)
    return f"|Δ{quantity}| {values}, final {fmt(d[f'd{quantity}_final'], '.2g')} {unit}"


def _wall_errors(runs: Sequence[RunResult | None]) -> Measured:
    """Measure: the WallPolish position and force errors over time (judged by :class:`ConvergesBy`)."""
    r = runs[0]
    if r is None:
        return Measured(None, "—")
    parts = [_wall_series(r.derived, "z", "m"), _wall_series(r.derived, "f", "N")]
    if not r.completed:
        parts.append(f"{r.row['termination']} at {r.derived['t_end']:.3f} s")
    return Measured(r.derived, "; ".join(parts))


def _smoothness(runs: Sequence[RunResult | None]) -> Measured:
    chattering, rms = metric_of(runs[0], "chattering"), metric_of(runs[0], "torque_rms")
    value = chattering / rms if chattering is not None and rms else None
    return Measured(value, f"{fmt(chattering, '.3g')} N m/step (RMS {fmt(rms, '.3g')})")


def _m2_estimate(runs: Sequence[RunResult | None]) -> Measured:
    start, end = derived_of(runs[0], "m2_hat_start"), derived_of(runs[0], "m2_hat_end")
    if end is None:
        return Measured(None, "—")
    return Measured((start, end), f"{start:.3g} → {end:.3g} kg")


def _wall_polish() -> list[Claim]:
    task = _task("WallPolish")
    m2 = task.arm.m2
    claims = []
    for gain_set, extra, reason in (
        ("paper", "", "sampled (one-step-late) force: the J_φ⁺ᵀΔλ term closes an algebraic loop of gain β·m_n ≈ 38 "
         "that only the ideal DAE solves (SPEC §3.4)"),
        ("stable", " (retuned/stable gains)", "see measured values"),
    ):
        gains = load_gains("parra_vega_force", "WallPolish", gain_set)
        label, name = f"parra_vega_force_{gain_set}", f"WallPolish {gain_set} β = {gains['beta']:g}{extra}"
        delta = gains["delta"]
        claims.append(Claim(
            "WallPolish", (label,), f"{name}: Z error (from {signed(task.start_offset_z)} m) and force error converge "
            f"within a few seconds (at {', '.join(f'{w:g}' for w in WALL_TIMES)} s; final)", "exponential, a few s",
            ConvergesBy(WALL_TIMES[-1], WALL_FRACTION, task.force_mean), _wall_errors, reason,
            needs_completed_run=True))
        claims += [Claim("WallPolish", (label,), f"{name}: max |{key}| ≈ 0 for all time (threshold δ = {delta:g})",
                         "≈ 0", Below(delta, f"δ={delta:g}"), derived_number(f"max_abs_{key}"),
                         "initial transient / sampled force (SPEC §3.4)", needs_completed_run=True)
                   for key in ("S_qp", "S_qF")]
        claims.append(Claim(
            "WallPolish", (label,), f"{name}: smooth torques (chattering index / torque RMS ≤ {SMOOTH_RATIO:g})",
            "smooth", Below(SMOOTH_RATIO, f"{SMOOTH_RATIO:g}·RMS"), _smoothness,
            "sat boundary layer γ·dt/δ = 1 at 1 kHz (SPEC §3.4)", needs_completed_run=True))
        claims.append(Claim(
            "WallPolish", (label,), f"{name}: m̂2 moves toward the true {m2} kg", f"toward {m2}", Toward("m̂2", m2),
            _m2_estimate, "run did not complete (diverged / force limit)", needs_completed_run=True))
    beta = _gain("parra_vega_force", "WallPolish", "beta", "paper")

    def diverges(runs: Sequence[RunResult | None]) -> Measured:
        r = runs[0]
        if r is None:
            return Measured(None, "—")
        return Measured(r.completed, f"{r.row['termination']} at {r.derived['t_end']:.3f} s")

    claims.append(Claim(
        "WallPolish", ("parra_vega_force_paper_delayedforce",), f"WallPolish paper β = {beta:g} with a one-step-late "
        "force diverges (SPEC §3.4 statement, not a paper claim; ideal-RK4 column = ideal DAE with DelayedForce)",
        "diverges (SPEC)", DoesNotComplete(), diverges, "", columns=(("ideal_rk4", "ideal_rk4+delayed_force"),),
        elsewhere={"ideal_euler": "not run", "pybullet": f"see β = {beta:g} PyBullet row"}))
    return claims


def _circle_constraint() -> list[Claim]:
    after = _task("CircleConstraint").transient_time

    def force(runs: Sequence[RunResult | None]) -> Measured:
        v = derived_of(runs[0], "force_err_max_post_paper_units")
        return Measured(v, f"{fmt(v, '.3g')} ({fmt(derived_of(runs[0], 'force_err_max_post'), '.3g', ' N')})")

    return [
        Claim("CircleConstraint", ("su_stepanenko",), "CircleConstraint su_stepanenko: q1 tracks (max |Δq1|; "
              f"threshold {CIRCLE_Q1_DEG:g}°)", "tracks (no number)", Below(CIRCLE_Q1_DEG, f"{CIRCLE_Q1_DEG:g}°"),
              derived_number("q1_err_max_deg", ".3g", "°"),
              f"Λ not given by seed 003 ({_gain('su_stepanenko', 'CircleConstraint', 'Lambda'):g} chosen)"),
        Claim("CircleConstraint", ("su_stepanenko",), "CircleConstraint su_stepanenko: final max force error after "
              f"{after:g} s (paper units λ of ψ)", f"{1.5:g}", Factor(1.5), force,
              "J1 = J2 = 0 taken (J = 5 contradicts the printed D_ij); the force error is only bounded, ∝ (K_λ+1)⁻¹ "
              "(SPEC §3.6)"),
    ]


def _poles(k_p: float, k_v: float) -> str:
    """``−240, −250``: the closed-loop poles of ``s² + K_V s + K_P`` (real, the slower first)."""
    root = math.sqrt(k_v * k_v - 4.0 * k_p)
    return ", ".join(signed(p) for p in ((-k_v + root) / 2.0, (-k_v - root) / 2.0))


def _first_collision(runs: Sequence[RunResult | None]) -> Measured:
    first = metric_of(runs[0], "first_collision_time")
    return Measured(first, f"first collision {fmt(first, '.3g', ' s')}, min clearance "
                           f"{_mm(metric_of(runs[0], 'min_clearance'))}")


def _collisions(runs: Sequence[RunResult | None]) -> Measured:
    if runs[0] is None:
        return Measured(None, "—")
    steps = metric_of(runs[0], "collision_steps")
    return Measured(steps, f"collision steps {fmt(steps, '.0f')}, min clearance "
                           f"{_mm(metric_of(runs[0], 'min_clearance'))}")


def _first_collisions(runs: Sequence[RunResult | None]) -> Measured:
    ct, sl = (metric_of(r, "first_collision_time") for r in runs)
    return Measured([ct, sl], f"SL {fmt(sl, '.3g', ' s')}, CT {fmt(ct, '.3g', ' s')}")


def _fine_motion() -> list[Claim]:
    task = _task("FineMotion")
    ct = load_gains("computed_torque", "FineMotion")
    claims = [Claim("FineMotion", (label,), f"FineMotion {name}: never touches the mirror in {task.duration:g} s",
                    "never collides", NeverCollides(), _collisions, "estimator excursions (SPEC §3.5)",
                    needs_completed_run=True)
              for label, name in (("parra_vega_fine_sliding", "parra_vega_fine (sliding-mode stabiliser)"),
                                  ("parra_vega_fine_baumgarte", "parra_vega_fine (Baumgarte)"))]
    #: (run label, name, the paper's first collision time in s)
    touching = (("computed_torque", f"computed torque (poles {_poles(ct['K_P'], ct['K_V'])})", 0.3),
                ("slotine_li", "Slotine-Li", 0.1))
    claims += [Claim("FineMotion", (label,), f"FineMotion {name}: touches the mirror", f"at t ≈ {tp:g} s",
                     CollidesAt(tp), _first_collision,
                     f"from ΔZ = {signed(task.start_offset_z)} m both comparisons leave the growth surface within ms; "
                     "the paper's times are not reproduced (SPEC §4.3 measured 4 ms / 12 ms in PyBullet)")
               for label, name, tp in touching]
    (ct_label, _, ct_time), (sl_label, _, sl_time) = touching
    claims.append(Claim("FineMotion", (ct_label, sl_label), "FineMotion: Slotine-Li touches before computed torque",
                        f"{sl_time:g} s < {ct_time:g} s", Ordering(), _first_collisions,
                        f"computed torque's high gains (K_P = {ct['K_P']:g}) hit the torque limit at once"))
    return claims


@cache
def paper_claims() -> tuple[Claim, ...]:
    """Every claim, in report order (read from the gain and task files once per process)."""
    return (*_payload(), *_identification(), *_free_motion(), *_wall_polish(), *_circle_constraint(),
            *_fine_motion())


__all__ = ["paper_claims"]
