"""The papers' claims (SPEC §4), as data: statement, the paper's value, the runs read, the rule, the cause.

Every number a claim shows that is also a setting — a gain (κ, δ, β, Λ, Γ,
K_P), a task value (the true m2, the mean desired force, durations, start
offsets, transient times) — is read from ``configs/baselines`` (``load_gains``)
or ``configs/tasks`` (``make_task``), never typed again. What is typed here
is the papers' own numbers and the thresholds this reproduction chose (each
shown in its claim's rule). :func:`paper_claims` lists them in report order;
what each measures: :mod:`~agents.experiments.reproduction.measures`.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from agents.experiments.reproduction import measures
from agents.experiments.reproduction.claims import Claim, signed
from agents.experiments.reproduction.derived import FIT_WINDOW, SQ_AFTER, WALL_TIMES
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
)
from agents.experiments.reproduction.runs import IDENTIFICATION_LABELS, IDENTIFIED_FOLLOW_UPS
from baselines.base import load_gains
from constrained_envs.tasks import make_task

#: PayloadTracking controllers in the paper's order, their names and max joint errors (°, seed 004).
PAYLOAD_CONTROLLERS = (("pd", "PD", 7.5), ("pd_ff", "PD+FF", 3.0),
                       ("adaptive_nosliding", "adaptive w/o sliding surface", 0.5),
                       ("slotine_li", "Slotine-Li (Λ={Lambda:g})", 0.08))
#: FineMotion comparisons that touch the mirror: run label and the paper's first collision time (s).
FINE_TOUCHING = (("computed_torque", 0.3), ("slotine_li", 0.1))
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


def _task(name: str) -> Any:
    return make_task(name).config


def _poles(k_p: float, k_v: float) -> str:
    """``−240, −250``: the closed-loop poles of ``s² + K_V s + K_P`` (real, the slower first)."""
    root = math.sqrt(k_v * k_v - 4.0 * k_p)
    return ", ".join(signed(p) for p in ((-k_v + root) / 2.0, (-k_v - root) / 2.0))


def _payload() -> list[Claim]:
    gains, task = load_gains("slotine_li", "PayloadTracking"), _task("PayloadTracking")
    key = "joint_err_componentwise_max_deg"
    claims = [Claim(
        experiment="PayloadTracking", reads=tuple(label for label, _, _ in PAYLOAD_CONTROLLERS),
        statement="PayloadTracking: max joint error PD > PD+FF > adaptive w/o sliding > Slotine-Li",
        paper=" > ".join(f"{p:g}°" for _, _, p in PAYLOAD_CONTROLLERS),
        rule=Ordering(), measure=measures.derived_numbers(key, ".3g", "°"),
        reason=f"Γ not given by seed 004 ({gains['Gamma']:g} I chosen); trajectory not given")]
    claims += [Claim(
        experiment="PayloadTracking", reads=(label,),
        statement=f"PayloadTracking: max joint error, {name.format(Lambda=gains['Lambda'])}", paper=f"{p:g}°",
        rule=Factor(p, "max componentwise |Δq_i|"), measure=measures.derived_number(key, ".3g", "°"),
        reason="adaptive numbers scale with the unpublished Γ (SPEC §4.4: 0.5° needs Γ≈15 I, 0.08° Γ≈50 I); "
               f"point-to-point law not given (fifth-order, {task.move_time:g} s chosen)")
        for label, name, p in PAYLOAD_CONTROLLERS]
    claims.append(Claim(
        experiment="PayloadSines", reads=("slotine_li",),
        statement="PayloadTracking sum-of-sines: θ̂ converges toward θ (Slotine-Li)", paper="converge (Example 3)",
        rule=Converge(), measure=measures.estimates,
        reason=f"only the task's {task.duration:g} s of excitation; our sum of sines and Γ = {gains['Gamma']:g} I "
               "are choices (the paper prints neither)"))
    claims.append(Claim(
        experiment="PayloadLine", reads=("slotine_li_cartesian",),
        statement="PayloadTracking Cartesian line: max path error (x or y)", paper="≈ 8e-4 m",
        rule=Factor(8e-4), measure=measures.derived_number("task_err_componentwise_max", ".3g", " m"),
        reason="line A→B, time law and Γ not given by seed 004 (our choices)"))
    return claims


def _identification() -> list[Claim]:
    claims = [Claim(
        experiment="Identification", reads=IDENTIFICATION_LABELS,
        statement="Identification (seed 000 Remark 3): mean final θ̂ of a·sin(ωt) runs on the WallPolish arm is a "
                  "better guess than the model",
        paper="best guess of θ (no number)", rule=Converge(), measure=measures.mean_estimates,
        reason=f"short runs ({_task('FreeMotion').duration:g} s) and "
               f"Γ = {load_gains('slotine_li', 'FreeMotion')['Gamma']:g} I (FreeMotion gains)")]
    claims += [Claim(
        experiment="IdentifiedStart", reads=(f"{f.label}_model", f"{f.label}_identified"),
        statement=f"Identification → θ̂ as the initial guess of {f.label} ({f.task}): errors from the model → from "
                  "the identified θ̂",
        paper="improves (qualitative)", rule=AllLower(), measure=measures.lower_errors(IDENTIFIED_ERRORS[f.task]),
        reason="the identified θ̂ is only as good as the identification runs (see the row above)")
        for f in IDENTIFIED_FOLLOW_UPS]
    return claims


def _free_motion() -> list[Claim]:
    gains, duration = load_gains("parra_vega_free", "FreeMotion"), _task("FreeMotion").duration
    kappa, delta = gains["kappa"], gains["delta"]
    return [
        Claim(experiment="FreeMotion", reads=("parra_vega_free",),
              statement="FreeMotion parra_vega_free: exponential convergence, fitted rate of log|Δq| over "
                        f"{FIT_WINDOW[0]:g}–{FIT_WINDOW[1]:g} s vs κ = {kappa:g}",
              paper=f"rate κ = {kappa:g} /s", rule=Factor(kappa), measure=measures.convergence_rate,
              reason="the sat boundary layer δ and the estimates' transient set the late error"),
        Claim(experiment="FreeMotion", reads=("parra_vega_free",),
              statement=f"FreeMotion parra_vega_free: max |S_q| after {SQ_AFTER:g} s ≈ 0 (threshold: boundary layer "
                        f"δ = {delta:g})",
              paper="≈ 0", rule=Below(delta, f"δ={delta:g}"), measure=measures.derived_number("max_abs_Sq_after"),
              reason="reaching phase while Ĥ ≈ 0 from zero estimates (SPEC §3.3)"),
        Claim(experiment="FreeMotion", reads=("parra_vega_free", "slotine_li"),
              statement=f"FreeMotion: |Δq| at {duration:g} s, Slotine-Li / parra_vega_free",
              paper="100–2000× (SPEC numpy ref.)", rule=RatioAtLeast(100), measure=measures.final_error_ratio,
              reason="PV's final error is set by the boundary layer δ, SL's by its "
                     f"Λ = {load_gains('slotine_li', 'FreeMotion')['Lambda']:g} and Γ"),
    ]


def _wall_polish_gain_set(gain_set: str, extra: str, reason: str) -> list[Claim]:
    """The claims of parra_vega_force with one gain set on WallPolish."""
    task, gains = _task("WallPolish"), load_gains("parra_vega_force", "WallPolish", gain_set)
    label, name = f"parra_vega_force_{gain_set}", f"WallPolish {gain_set} β = {gains['beta']:g}{extra}"
    delta, m2 = gains["delta"], task.arm.m2
    return [
        Claim(experiment="WallPolish", reads=(label,),
              statement=f"{name}: Z error (from {signed(task.start_offset_z)} m) and force error converge within a "
                        f"few seconds (at {', '.join(f'{w:g}' for w in WALL_TIMES)} s; final)",
              paper="exponential, a few s", rule=ConvergesBy(WALL_TIMES[-1], WALL_FRACTION, task.force_mean),
              measure=measures.wall_errors, reason=reason, needs_completed_run=True),
        *(Claim(experiment="WallPolish", reads=(label,),
                statement=f"{name}: max |{key}| ≈ 0 for all time (threshold δ = {delta:g})", paper="≈ 0",
                rule=Below(delta, f"δ={delta:g}"), measure=measures.derived_number(f"max_abs_{key}"),
                reason="initial transient / sampled force (SPEC §3.4)", needs_completed_run=True)
          for key in ("S_qp", "S_qF")),
        Claim(experiment="WallPolish", reads=(label,),
              statement=f"{name}: smooth torques (chattering index / torque RMS ≤ {SMOOTH_RATIO:g})", paper="smooth",
              rule=Below(SMOOTH_RATIO, f"{SMOOTH_RATIO:g}·RMS"), measure=measures.smoothness,
              reason="sat boundary layer γ·dt/δ = 1 at 1 kHz (SPEC §3.4)", needs_completed_run=True),
        Claim(experiment="WallPolish", reads=(label,), statement=f"{name}: m̂2 moves toward the true {m2} kg",
              paper=f"toward {m2}", rule=Toward("m̂2", m2), measure=measures.m2_estimate,
              reason="run did not complete (diverged / force limit)", needs_completed_run=True),
    ]


def _wall_polish() -> list[Claim]:
    beta = load_gains("parra_vega_force", "WallPolish", "paper")["beta"]
    return [
        *_wall_polish_gain_set("paper", "", "sampled (one-step-late) force: the J_φ⁺ᵀΔλ term closes an algebraic "
                               "loop of gain β·m_n ≈ 38 that only the ideal DAE solves (SPEC §3.4)"),
        *_wall_polish_gain_set("stable", " (retuned/stable gains)", "see measured values"),
        Claim(experiment="WallPolish", reads=("parra_vega_force_paper_delayedforce",),
              statement=f"WallPolish paper β = {beta:g} with a one-step-late force diverges (SPEC §3.4 statement, "
                        "not a paper claim; ideal-RK4 column = ideal DAE with DelayedForce)",
              paper="diverges (SPEC)", rule=DoesNotComplete(), measure=measures.completion, reason="",
              columns=(("ideal_rk4", "ideal_rk4+delayed_force"),),
              elsewhere={"ideal_euler": "not run", "pybullet": f"see β = {beta:g} PyBullet row"}),
    ]


def _circle_constraint() -> list[Claim]:
    after = _task("CircleConstraint").transient_time
    lam = load_gains("su_stepanenko", "CircleConstraint")["Lambda"]
    return [
        Claim(experiment="CircleConstraint", reads=("su_stepanenko",),
              statement=f"CircleConstraint su_stepanenko: q1 tracks (max |Δq1|; threshold {CIRCLE_Q1_DEG:g}°)",
              paper="tracks (no number)", rule=Below(CIRCLE_Q1_DEG, f"{CIRCLE_Q1_DEG:g}°"),
              measure=measures.derived_number("q1_err_max_deg", ".3g", "°"),
              reason=f"Λ not given by seed 003 ({lam:g} chosen)"),
        Claim(experiment="CircleConstraint", reads=("su_stepanenko",),
              statement=f"CircleConstraint su_stepanenko: final max force error after {after:g} s (paper units λ of ψ)",
              paper=f"{1.5:g}", rule=Factor(1.5), measure=measures.force_error_paper_units,
              reason="J1 = J2 = 0 taken (J = 5 contradicts the printed D_ij); the force error is only bounded, "
                     "∝ (K_λ+1)⁻¹ (SPEC §3.6)"),
    ]


def _fine_motion() -> list[Claim]:
    task, ct = _task("FineMotion"), load_gains("computed_torque", "FineMotion")
    names = {"computed_torque": f"computed torque (poles {_poles(ct['K_P'], ct['K_V'])})", "slotine_li": "Slotine-Li"}
    claims = [Claim(experiment="FineMotion", reads=(label,),
                    statement=f"FineMotion {name}: never touches the mirror in {task.duration:g} s",
                    paper="never collides", rule=NeverCollides(), measure=measures.collision_steps,
                    reason="estimator excursions (SPEC §3.5)", needs_completed_run=True)
              for label, name in (("parra_vega_fine_sliding", "parra_vega_fine (sliding-mode stabiliser)"),
                                  ("parra_vega_fine_baumgarte", "parra_vega_fine (Baumgarte)"))]
    claims += [Claim(experiment="FineMotion", reads=(label,),
                     statement=f"FineMotion {names[label]}: touches the mirror", paper=f"at t ≈ {tp:g} s",
                     rule=CollidesAt(tp), measure=measures.first_collision,
                     reason=f"from ΔZ = {signed(task.start_offset_z)} m both comparisons leave the growth surface "
                            "within ms; the paper's times are not reproduced (SPEC §4.3 measured 4 ms / 12 ms in "
                            "PyBullet)")
               for label, tp in FINE_TOUCHING]
    (ct_label, ct_time), (sl_label, sl_time) = FINE_TOUCHING
    claims.append(Claim(experiment="FineMotion", reads=(ct_label, sl_label),
                        statement="FineMotion: Slotine-Li touches before computed torque",
                        paper=f"{sl_time:g} s < {ct_time:g} s", rule=Ordering(), measure=measures.first_collisions,
                        reason=f"computed torque's high gains (K_P = {ct['K_P']:g}) hit the torque limit at once"))
    return claims


@cache
def paper_claims() -> tuple[Claim, ...]:
    """Every claim, in report order (read from the gain and task files once per process)."""
    return (*_payload(), *_identification(), *_free_motion(), *_wall_polish(), *_circle_constraint(),
            *_fine_motion())


__all__ = ["paper_claims"]
