"""Claims, verdicts, metrics.csv and REPORT.md of the paper reproduction (figures: reproduction_figures).

Verdict rules (explicit; applied to each simulation's run separately):

* ``factor``: measured vs a paper number, ratio r = max(m/p, p/m):
  r ≤ 2 ⇒ reproduced, r ≤ 5 ⇒ partly, else not.
* ``ordering``: strictly decreasing in the paper's order ⇒ reproduced, else not.
* ``below``: a value the paper calls ≈ 0 or small against a threshold T
  (documented per claim): ≤ T ⇒ reproduced, ≤ 10 T ⇒ partly, else not.
* ``ratio_at_least``: a ratio the SPEC's reference reports (≥ R):
  ≥ R ⇒ reproduced, ≥ R/10 ⇒ partly, else not.
* ``converge``: parameter estimates: only parameters whose estimate moved
  (|θ̂_end − θ̂_0| > 1e-6; the others have a zero regressor column, e.g. the
  gravity parameters at g = 0) count; every one's error |θ̂ − θ| down by ≥ 50 %
  ⇒ reproduced, the summed error down ⇒ partly, else not.
* ``convergence within a few seconds`` (WallPolish): the run completes and at
  3 s |Δz| ≤ 5 % of |Δz(0)| and |Δf| ≤ 5 % of the mean desired force ⇒
  reproduced; completes with the final values inside these bounds ⇒ partly;
  else not.
* collisions (FineMotion): "never collides" ⇒ reproduced iff 0 collision steps.
  "collides at t_p" ⇒ reproduced if it collides with the first time within a
  factor 2 of t_p, partly if it collides at another time, not if it never does.
* A diverged / terminated run fails every "converges" claim (verdict not).

Overall verdict of a row, from the ideal-RK4 run (the continuous-time system
the papers' claims are about) and the PyBullet run (the benchmark):
reproduced if both reproduce, not if neither reproduces nor partly
reproduces, else partly. The ideal-Euler run is the diagnostic between them:
it has the ideal contact and force of ideal-RK4 and the first-order
integration of PyBullet, so the gap column names the step at which the
verdict changes — ``integration`` (ideal-RK4 → ideal-Euler) and/or
``contact/sensing`` (ideal-Euler → PyBullet). The reason column is filled
(per claim, the likely cause) only when the overall verdict is not
"reproduced". No measured number or verdict is written by hand: all come from
the runs.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import load_gains
from baselines.reproduction import (
    FIT_WINDOW,
    IDENTIFIED_FOLLOW_UPS,
    SIMS,
    SQ_AFTER,
    WALL_TIMES,
    run_completed,
)
from constrained_envs.metrics import METRIC_COLUMNS
from constrained_envs.model.params import THETA_NAMES

REP, PART, NOT = "reproduced", "partly", "not"
NA = "n/a"
#: The simulations whose verdicts make a row's overall verdict (ideal_euler is the diagnostic).
VERDICT_SIMS = ("ideal_rk4", "pybullet")
#: Column titles of the simulations in REPORT.md.
SIM_TITLES = {"ideal_rk4": "ideal-RK4", "ideal_euler": "ideal-Euler", "pybullet": "PyBullet"}
#: PayloadTracking controllers in the paper's order (PD, PD+FF, adaptive w/o sliding, Slotine-Li).
PAYLOAD_LABELS = ("pd", "pd_ff", "adaptive_nosliding", "slotine_li")


# --- verdict rules --------------------------------------------------------------------------
def v_factor(m: float | None, p: float) -> str:
    if m is None or not np.isfinite(m) or m <= 0:
        return NOT
    r = max(m / p, p / m)
    return REP if r <= 2 else PART if r <= 5 else NOT


def v_ordering(vals: list[float | None]) -> str:
    if any(v is None or not np.isfinite(v) for v in vals):
        return NOT
    return REP if all(a > b for a, b in zip(vals, vals[1:])) else NOT


def v_below(m: float | None, thr: float) -> str:
    if m is None or not np.isfinite(m):
        return NOT
    return REP if m <= thr else PART if m <= 10 * thr else NOT


def v_ratio(m: float | None, r: float) -> str:
    if m is None or not np.isfinite(m):
        return NOT
    return REP if m >= r else PART if m >= r / 10 else NOT


def v_converge(d: dict[str, Any] | None) -> tuple[str, str]:
    if not d or "theta_err_start" not in d:
        return NOT, "no estimates"
    s, e = np.array(d["theta_err_start"]), np.array(d["theta_err_end"])
    moved = np.abs(np.array(d["theta_hat_end"]) - np.array(d["theta_hat_start"])) > 1e-6
    if not np.any(moved) or not np.all(np.isfinite(e)):
        return NOT, "estimates did not move / not finite"
    names = [n for n, m in zip(THETA_NAMES, moved) if m]
    txt = f"Σ|θ̂−θ| {s[moved].sum():.3g} → {e[moved].sum():.3g} ({', '.join(names)})"
    if np.all(e[moved] <= 0.5 * s[moved]):
        return REP, txt
    return (PART if e[moved].sum() < s[moved].sum() else NOT), txt


def overall(vi: str, vp: str) -> str:
    if vi == NA and vp == NA:
        return NA
    vs = [v for v in (vi, vp) if v != NA]
    if all(v == REP for v in vs):
        return REP
    if all(v == NOT for v in vs):
        return NOT
    return PART


def _series(d: dict[str, Any], quantity: str, unit: str) -> str:
    """``|Δz| a, b, c, final d m``: a WallPolish error at WALL_TIMES and at the end."""
    values = ", ".join(fmt(d.get(f"d{quantity}_{w:g}s"), ".2g") for w in WALL_TIMES)
    return f"|Δ{quantity}| {values}, final {fmt(d[f'd{quantity}_final'], '.2g')} {unit}"


def _mm(metres: float | None) -> str:
    """A length in m shown in mm (``—`` when missing)."""
    return fmt(metres * 1e3 if metres is not None else None, ".4g", " mm")


def fmt(v: Any, spec: str = ".3g", unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:{spec}}{unit}"


# --- claims ---------------------------------------------------------------------------------
class Results:
    """Lookup of run results by (experiment, label, sim)."""

    def __init__(self, results: list[dict[str, Any]]) -> None:
        self.by = {(r["run"].experiment, r["run"].label, r["row"]["simulation"]): r for r in results}

    def get(self, exp: str, label: str, sim: str) -> dict[str, Any] | None:
        return self.by.get((exp, label, sim))

    def d(self, exp, label, sim) -> dict[str, Any] | None:
        r = self.get(exp, label, sim)
        return r["derived"] if r else None

    def m(self, exp, label, sim) -> dict[str, Any] | None:
        r = self.get(exp, label, sim)
        return r["row"] if r else None

    def has(self, exp: str) -> bool:
        return any(k[0] == exp for k in self.by)


def _gap(verdicts: dict[str, str]) -> str:
    """Which step changes the verdict: RK4 → Euler (integration), Euler → PyBullet (contact/sensing)."""
    steps = (("ideal_rk4", "ideal_euler", "integration"), ("ideal_euler", "pybullet", "contact/sensing"))
    gaps = [name for a, b, name in steps if NA not in (verdicts[a], verdicts[b]) and verdicts[a] != verdicts[b]]
    return ", ".join(gaps) or "—"


def _row(claim: str, paper: str, measured: dict[str, str], verdicts: dict[str, str], reason: str,
         rule: str) -> dict[str, Any]:
    """One claim: measured text and verdict per simulation (keys SIMS); overall of VERDICT_SIMS."""
    ov = overall(*(verdicts[s] for s in VERDICT_SIMS))
    return {
        "claim": claim,
        "paper": paper,
        "measured": {s: measured[s] for s in SIMS},
        "verdicts": {s: verdicts[s] for s in SIMS},
        "verdict": f"{ov} (" + "; ".join(f"{SIM_TITLES[s]}: {verdicts[s]}" for s in SIMS) + ")",
        "overall": ov,
        "gap": _gap(verdicts),
        "reason": reason if ov != REP else "",
        "rule": rule,
    }


def _claims_payload_tracking(R: Results) -> list[dict[str, Any]]:
    """Claims of the PayloadTracking experiment."""
    rows: list[dict[str, Any]] = []
    paper = (7.5, 3.0, 0.5, 0.08)
    names = ("PD", "PD+FF", "adaptive w/o sliding surface", "Slotine-Li (Λ=30)")
    vals = {
        s: [(R.d("PayloadTracking", lab, s) or {}).get("joint_err_componentwise_max_deg") for lab in PAYLOAD_LABELS]
        for s in SIMS
    }
    rows.append(
        _row(
            "PayloadTracking: max joint error PD > PD+FF > adaptive w/o sliding > Slotine-Li",
            "7.5° > 3° > 0.5° > 0.08°",
            {s: " > ".join(fmt(v, ".3g", "°") for v in vals[s]) for s in SIMS},
            {s: v_ordering(vals[s]) for s in SIMS},
            "Γ not given by seed 004 (50 I chosen); trajectory not given",
            "ordering",
        )
    )
    for i, (nm, p) in enumerate(zip(names, paper)):
        rows.append(
            _row(
                f"PayloadTracking: max joint error, {nm}",
                f"{p:g}°",
                {s: fmt(vals[s][i], ".3g", "°") for s in SIMS},
                {s: v_factor(vals[s][i], p) for s in SIMS},
                "adaptive numbers scale with the unpublished Γ (SPEC §4.4: 0.5° needs Γ≈15 I, "
                "0.08° Γ≈50 I); point-to-point law not given (fifth-order, 1 s chosen)",
                "factor (max componentwise |Δq_i|)",
            )
        )
    return rows


def _claims_payload_sines(R: Results) -> list[dict[str, Any]]:
    """Claims of the PayloadSines experiment."""
    conv = {s: v_converge(R.d("PayloadSines", "slotine_li", s)) for s in SIMS}
    return [
        _row(
            "PayloadTracking sum-of-sines: θ̂ converges toward θ (Slotine-Li)",
            "converge (Example 3)",
            {s: conv[s][1] for s in SIMS},
            {s: conv[s][0] for s in SIMS},
            "only the task's 2 s of excitation; our sum of sines and Γ = 50 I are choices "
            "(the paper prints neither)",
            "converge",
        )
    ]


def _claims_payload_line(R: Results) -> list[dict[str, Any]]:
    """Claims of the PayloadLine experiment."""
    v = {s: (R.d("PayloadLine", "slotine_li_cartesian", s) or {}).get("task_err_componentwise_max") for s in SIMS}
    return [
        _row(
            "PayloadTracking Cartesian line: max path error (x or y)",
            "≈ 8e-4 m",
            {s: fmt(v[s], ".3g", " m") for s in SIMS},
            {s: v_factor(v[s], 8e-4) for s in SIMS},
            "line A→B, time law and Γ not given by seed 004 (our choices)",
            "factor",
        )
    ]


def _claims_identification(R: Results) -> list[dict[str, Any]]:
    """Claims of the Identification experiment."""
    labs = sorted({k[1] for k in R.by if k[0] == "Identification"})
    for s in SIMS:
        ds = [R.d("Identification", lab, s) for lab in labs]
        ds = [d for d in ds if d and "theta_hat_end" in d]
        if ds:
            mean_end = np.mean([d["theta_hat_end"] for d in ds], axis=0)
            agg = dict(ds[0])
            agg["theta_hat_end"] = mean_end.tolist()
            agg["theta_err_end"] = np.abs(mean_end - np.array(ds[0]["theta_true"])).tolist()
            R.by[("Identification", "mean", s)] = {"derived": agg, "row": None, "run": None}
    conv = {s: v_converge(R.d("Identification", "mean", s)) for s in SIMS}
    return [
        _row(
            "Identification (seed 000 Remark 3): mean final θ̂ of a·sin(ωt) runs on the "
            "WallPolish arm is a better guess than the model",
            "best guess of θ (no number)",
            {s: conv[s][1] for s in SIMS},
            {s: conv[s][0] for s in SIMS},
            "short runs (10 s) and Γ = 6 I (FreeMotion gains)",
            "converge",
        )
    ]


def _claims_identified_start(R: Results) -> list[dict[str, Any]]:
    """Seed 000 Remark 3: does starting from the identified θ̂ improve the constrained tasks?

    Rule: the post-transient errors compared (force and position RMS on WallPolish,
    position RMS and max on FineMotion) all lower → reproduced, some → partly, none → not.
    """
    rows = []
    for label, _, task, *_ in IDENTIFIED_FOLLOW_UPS:
        keys = (
            (("force_err_rms_post", "N", 1.0), ("task_err_rms_post", "mm", 1e3))
            if task == "WallPolish"
            else (("task_err_rms_post", "mm", 1e3), ("task_err_max_post", "mm", 1e3))
        )
        txt, ver = {}, {}
        for s in SIMS:
            m0, m1 = R.m("IdentifiedStart", f"{label}_model", s), R.m("IdentifiedStart", f"{label}_identified", s)
            if not (m0 and m1):
                txt[s], ver[s] = "—", NA
                continue
            better = [m1[k] < m0[k] for k, _, _ in keys]
            txt[s] = "; ".join(f"{k} {fmt(m0[k] * f, '.3g')} → {fmt(m1[k] * f, '.3g')} {u}" for k, u, f in keys)
            ver[s] = REP if all(better) else PART if any(better) else NOT
        rows.append(
            _row(
                f"Identification → θ̂ as the initial guess of {label} ({task}): errors from the model "
                "→ from the identified θ̂",
                "improves (qualitative)",
                txt,
                ver,
                "the identified θ̂ is only as good as the identification runs (see the row above)",
                "all lower / some / none",
            )
        )
    return rows


def _claims_free_motion(R: Results) -> list[dict[str, Any]]:
    """Claims of the FreeMotion experiment."""
    rows: list[dict[str, Any]] = []
    d = {s: R.d("FreeMotion", "parra_vega_free", s) or {} for s in SIMS}
    r = {s: d[s].get("conv_rate") for s in SIMS}
    rows.append(
        _row(
            f"FreeMotion parra_vega_free: exponential convergence, fitted rate of log|Δq| "
            f"over {FIT_WINDOW[0]:g}–{FIT_WINDOW[1]:g} s vs κ = 2",
            "rate κ = 2 /s",
            {
                s: f"{fmt(r[s], '.3g', ' /s')} (|Δq(2 s)| {fmt(d[s].get('joint_err_at_2s_deg'), '.3g', '°')})"
                for s in SIMS
            },
            {s: v_factor(r[s], 2.0) for s in SIMS},
            "the sat boundary layer δ and the estimates' transient set the late error",
            "factor",
        )
    )
    delta = float(load_gains("parra_vega_free", "FreeMotion", None)["delta"])
    sq = {s: d[s].get("max_abs_Sq_after") for s in SIMS}
    rows.append(
        _row(
            f"FreeMotion parra_vega_free: max |S_q| after {SQ_AFTER:g} s ≈ 0 "
            f"(threshold: boundary layer δ = {delta:g})",
            "≈ 0",
            {s: fmt(sq[s], ".3g") for s in SIMS},
            {s: v_below(sq[s], delta) for s in SIMS},
            "reaching phase while Ĥ ≈ 0 from zero estimates (SPEC §3.3)",
            f"below δ={delta:g}",
        )
    )
    ratio, txt = {}, {}
    for s in SIMS:
        a = (R.d("FreeMotion", "parra_vega_free", s) or {}).get("joint_err_final_rad")
        b = (R.d("FreeMotion", "slotine_li", s) or {}).get("joint_err_final_rad")
        ratio[s] = b / a if a and b else None
        txt[s] = f"PV {fmt(a, '.2e', ' rad')}, SL {fmt(b, '.2e', ' rad')}, ratio {fmt(ratio[s], '.3g')}"
    rows.append(
        _row(
            "FreeMotion: |Δq| at 10 s, Slotine-Li / parra_vega_free",
            "100–2000× (SPEC numpy ref.)",
            txt,
            {s: v_ratio(ratio[s], 100) for s in SIMS},
            "PV's final error is set by the boundary layer δ, SL's by its Λ = 4 and Γ",
            "ratio ≥ 100",
        )
    )
    return rows


def _wall_convergence(dd: dict[str, Any], m: dict[str, Any] | None, fmean: float) -> tuple[str, str]:
    """(measured text, verdict) of the WallPolish convergence claim for one run."""
    if not dd:
        return "—", NOT
    parts = [_series(dd, "z", "m"), _series(dd, "f", "N")]
    if not run_completed(m):
        parts.append(f"{m['termination']} at {dd['t_end']:.3f} s")
        return "; ".join(parts), NOT
    zt, ft = 0.05 * dd["dz0"], 0.05 * fmean
    if dd.get("dz_3s", math.inf) <= zt and dd.get("df_3s", math.inf) <= ft:
        return "; ".join(parts), REP
    if dd["dz_final"] <= zt and dd["df_final"] <= ft:
        return "; ".join(parts), PART
    return "; ".join(parts), NOT


def _claims_wall_polish(R: Results) -> list[dict[str, Any]]:
    """Claims of the WallPolish experiment."""
    rows: list[dict[str, Any]] = []
    fmean = 20.0
    for label, gname in (
        ("parra_vega_force_paper", "paper β = 5"),
        ("parra_vega_force_stable", "stable β = 0.05 (retuned/stable gains)"),
    ):
        d = {s: R.d("WallPolish", label, s) or {} for s in SIMS}
        m = {s: R.m("WallPolish", label, s) for s in SIMS}
        conv = {s: _wall_convergence(d[s], m[s], fmean) for s in SIMS}
        rows.append(
            _row(
                f"WallPolish {gname}: Z error (from −0.2 m) and force error converge within a few "
                f"seconds (at {', '.join(f'{w:g}' for w in WALL_TIMES)} s; final)",
                "exponential, a few s",
                {s: conv[s][0] for s in SIMS},
                {s: conv[s][1] for s in SIMS},
                "sampled (one-step-late) force: the J_φ⁺ᵀΔλ term closes an algebraic loop of gain "
                "β·m_n ≈ 38 that only the ideal DAE solves (SPEC §3.4)"
                if label.endswith("paper")
                else "see measured values",
                "converge (3 s, 5 %)",
            )
        )
        for key in ("S_qp", "S_qF"):
            v = {s: d[s].get(f"max_abs_{key}") for s in SIMS}
            rows.append(
                _row(
                    f"WallPolish {gname}: max |{key}| ≈ 0 for all time (threshold δ = 0.01)",
                    "≈ 0",
                    {s: fmt(v[s], ".3g") for s in SIMS},
                    {s: v_below(v[s], 0.01) if run_completed(m[s]) else NOT for s in SIMS},
                    "initial transient / sampled force (SPEC §3.4)",
                    "below δ=0.01",
                )
            )
        ch = {s: (m[s]["chattering"], m[s]["torque_rms"]) if m[s] else (None, None) for s in SIMS}
        rows.append(
            _row(
                f"WallPolish {gname}: smooth torques (chattering index / torque RMS ≤ 0.01)",
                "smooth",
                {s: f"{fmt(ch[s][0], '.3g')} N m/step (RMS {fmt(ch[s][1], '.3g')})" for s in SIMS},
                {s: (v_below(ch[s][0] / ch[s][1], 0.01) if run_completed(m[s]) and ch[s][1] else NOT)
                 for s in SIMS},
                "sat boundary layer γ·dt/δ = 1 at 1 kHz (SPEC §3.4)",
                "below 0.01·RMS",
            )
        )
        vv, txt = {}, {}
        for s in SIMS:
            dd = d[s]
            if "m2_hat_end" in dd:
                txt[s] = f"{dd['m2_hat_start']:.3g} → {dd['m2_hat_end']:.3g} kg"
                closer = abs(dd["m2_hat_end"] - 7.0) < abs(dd["m2_hat_start"] - 7.0)
                vv[s] = REP if run_completed(m[s]) and closer else NOT
            else:
                txt[s], vv[s] = "—", NOT
        rows.append(
            _row(
                f"WallPolish {gname}: m̂2 moves toward the true 7.0 kg",
                "toward 7.0",
                txt,
                vv,
                "run did not complete (diverged / force limit)",
                "|m̂2_end−7| < |m̂2_0−7|",
            )
        )
    sim = "ideal_rk4+delayed_force"
    dd = R.d("WallPolish", "parra_vega_force_paper_delayedforce", sim)
    mm = R.m("WallPolish", "parra_vega_force_paper_delayedforce", sim)
    if dd:
        rows.append(
            _row(
                "WallPolish paper β = 5 with a one-step-late force diverges (SPEC §3.4 statement, "
                "not a paper claim; ideal-RK4 column = ideal DAE with DelayedForce)",
                "diverges (SPEC)",
                {"ideal_rk4": f"{mm['termination']} at {dd['t_end']:.3f} s", "ideal_euler": "not run",
                 "pybullet": "see β = 5 PyBullet row"},
                {"ideal_rk4": REP if not run_completed(mm) else NOT, "ideal_euler": NA, "pybullet": NA},
                "",
                "reproduced iff the run does not complete",
            )
        )
    return rows


def _claims_circle_constraint(R: Results) -> list[dict[str, Any]]:
    """Claims of the CircleConstraint experiment."""
    d = {s: R.d("CircleConstraint", "su_stepanenko", s) or {} for s in SIMS}
    q = {s: d[s].get("q1_err_max_deg") for s in SIMS}
    f = {s: d[s].get("force_err_max_after1s_paper_units") for s in SIMS}
    fn = {s: d[s].get("force_err_max_after1s") for s in SIMS}
    return [
        _row(
            "CircleConstraint su_stepanenko: q1 tracks (max |Δq1|; threshold 5°)",
            "tracks (no number)",
            {s: fmt(q[s], ".3g", "°") for s in SIMS},
            {s: v_below(q[s], 5.0) for s in SIMS},
            "Λ not given by seed 003 (10 chosen)",
            "below 5°",
        ),
        _row(
            "CircleConstraint su_stepanenko: final max force error after 1 s (paper units λ of ψ)",
            "1.5",
            {s: f"{fmt(f[s], '.3g')} ({fmt(fn[s], '.3g', ' N')})" for s in SIMS},
            {s: v_factor(f[s], 1.5) for s in SIMS},
            "J1 = J2 = 0 taken (J = 5 contradicts the printed D_ij); the force error is only "
            "bounded, ∝ (K_λ+1)⁻¹ (SPEC §3.6)",
            "factor",
        ),
    ]


def _claims_fine_motion(R: Results) -> list[dict[str, Any]]:
    """Claims of the FineMotion experiment."""
    rows: list[dict[str, Any]] = []
    for label, nm in (
        ("parra_vega_fine_sliding", "parra_vega_fine (sliding-mode stabiliser)"),
        ("parra_vega_fine_baumgarte", "parra_vega_fine (Baumgarte)"),
    ):
        m = {s: R.m("FineMotion", label, s) for s in SIMS}
        rows.append(
            _row(
                f"FineMotion {nm}: never touches the mirror in 2 s",
                "never collides",
                {
                    s: f"collision steps {fmt(m[s]['collision_steps'], '.0f')}, min clearance "
                    f"{_mm(m[s]['min_clearance'])}"
                    if m[s]
                    else "—"
                    for s in SIMS
                },
                {s: (REP if m[s] and m[s]["collision_steps"] == 0 and run_completed(m[s]) else NOT) for s in SIMS},
                "estimator excursions (SPEC §3.5)",
                "0 collision steps",
            )
        )
    first = {}
    for label, nm, tp in (
        ("computed_torque", "computed torque (poles −240, −250)", 0.3),
        ("slotine_li", "Slotine-Li", 0.1),
    ):
        m = {s: R.m("FineMotion", label, s) for s in SIMS}
        vv, txt = {}, {}
        for s in SIMS:
            ft = m[s]["first_collision_time"] if m[s] else None
            first[(label, s)] = ft
            txt[s] = (
                f"first collision {fmt(ft, '.3g', ' s')}, min clearance "
                f"{_mm(m[s]['min_clearance'] if m[s] else None)}"
            )
            vv[s] = NOT if ft is None else v_factor(ft, tp) if v_factor(ft, tp) == REP else PART
        rows.append(
            _row(
                f"FineMotion {nm}: touches the mirror",
                f"at t ≈ {tp:g} s",
                txt,
                vv,
                "from ΔZ = −0.1 m both comparisons leave the growth surface within ms; the paper's "
                "times are not reproduced (SPEC §4.3 measured 4 ms / 12 ms in PyBullet)",
                "collides; time within ×2",
            )
        )
    vv, txt = {}, {}
    for s in SIMS:
        a, b = first.get(("slotine_li", s)), first.get(("computed_torque", s))
        txt[s] = f"SL {fmt(a, '.3g', ' s')}, CT {fmt(b, '.3g', ' s')}"
        vv[s] = REP if a is not None and b is not None and a < b else NOT
    rows.append(
        _row(
            "FineMotion: Slotine-Li touches before computed torque",
            "0.1 s < 0.3 s",
            txt,
            vv,
            "computed torque's high gains (K_P = 60000) hit the torque limit at once",
            "ordering",
        )
    )
    return rows


#: Each experiment and the function that turns its results into claim rows (report order).
CLAIMS_BY_EXPERIMENT = (
    ("PayloadTracking", _claims_payload_tracking),
    ("PayloadSines", _claims_payload_sines),
    ("PayloadLine", _claims_payload_line),
    ("Identification", _claims_identification),
    ("IdentifiedStart", _claims_identified_start),
    ("FreeMotion", _claims_free_motion),
    ("WallPolish", _claims_wall_polish),
    ("CircleConstraint", _claims_circle_constraint),
    ("FineMotion", _claims_fine_motion),
)


def claims(R: Results) -> list[dict[str, Any]]:
    """Every claim row of the experiments present in ``R``, in report order."""
    rows: list[dict[str, Any]] = []
    for experiment, claims_of in CLAIMS_BY_EXPERIMENT:
        if R.has(experiment):
            rows += claims_of(R)
    return rows


def write_csv(results: list[dict[str, Any]], path: Path) -> None:
    cols = ["experiment", "controller", "gain_set", "simulation", *METRIC_COLUMNS, "termination", "diverged", "wall_s"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in results:
            w.writerow({k: ("" if r["row"][k] is None else r["row"][k]) for k in cols})


#: Numbers the gaps section shows per simulation: (quantity, experiment, label, derived key, factor, unit).
GAP_NUMBERS = (
    *((f"PayloadTracking max joint error, {lab}", "PayloadTracking", lab, "joint_err_componentwise_max_deg",
       1.0, "°") for lab in PAYLOAD_LABELS),
    ("PayloadLine max path error (x or y)", "PayloadLine", "slotine_li_cartesian",
     "task_err_componentwise_max", 1e3, " mm"),
    ("FreeMotion |Δq| at 10 s (error floor), parra_vega_free", "FreeMotion", "parra_vega_free",
     "joint_err_final_rad", math.degrees(1.0), "°"),
    ("FreeMotion |Δq| at 10 s, slotine_li", "FreeMotion", "slotine_li", "joint_err_final_rad",
     math.degrees(1.0), "°"),
    ("WallPolish stable |Δz| at 3 s", "WallPolish", "parra_vega_force_stable", "dz_3s", 1e3, " mm"),
    ("CircleConstraint max |Δq1|", "CircleConstraint", "su_stepanenko", "q1_err_max_deg", 1.0, "°"),
)


def _cell(text: str) -> str:
    """``text`` as a Markdown table cell (pipes escaped)."""
    return text.replace("|", "\\|")


def _rel(a: float | None, b: float | None) -> str:
    """``a / b − 1`` in % (``—`` when either is missing or b is 0)."""
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "—"
    return f"{100.0 * (a / b - 1.0):+.1f} %"


def _gaps_section(R: Results, rows: list[dict[str, Any]]) -> list[str]:
    """Which gap is integration (ideal-RK4 vs ideal-Euler) and which contact/sensing (ideal-Euler vs PyBullet)."""
    L = [
        "",
        "## Integration gap and contact gap",
        "",
        "ideal-RK4 and ideal-Euler share the ideal constraint and the exact, same-instant force; they differ "
        "only in the integration of the plant over each 1 ms control period (RK4 vs PyBullet's semi-implicit "
        "Euler), so their difference is the integration gap. ideal-Euler and PyBullet share the "
        "integration; their difference is the contact model and force sensing (PyBullet's force is solved "
        "in the previous step, its torques are clipped).",
        "",
        "| quantity | ideal-RK4 | ideal-Euler | PyBullet | Euler vs RK4 (integration) | "
        "PyBullet vs Euler (contact/sensing) |",
        "|---|---|---|---|---|---|",
    ]
    for title, exp, label, key, factor, unit in GAP_NUMBERS:
        v = {}
        for s in SIMS:
            x = (R.d(exp, label, s) or {}).get(key)
            v[s] = x * factor if x is not None and math.isfinite(x) else None
        if all(x is None for x in v.values()):
            continue
        L.append(f"| {_cell(title)} | " + " | ".join(fmt(v[s], ".3g", unit) for s in SIMS)
                 + f" | {_rel(v['ideal_euler'], v['ideal_rk4'])} | {_rel(v['pybullet'], v['ideal_euler'])} |")
    for gap, a, b in (("integration", "ideal_rk4", "ideal_euler"), ("contact/sensing", "ideal_euler", "pybullet")):
        changed = [r for r in rows if gap in r["gap"]]
        L += ["", f"Verdicts that change with {gap} ({SIM_TITLES[a]} → {SIM_TITLES[b]}): "
              + (f"{len(changed)}:" if changed else "none.")]
        if changed:
            L += [""] + [f"* {r['claim']}: {r['verdicts'][a]} → {r['verdicts'][b]}" for r in changed]
    return L


def _theta_table(R: Results) -> list[str]:
    lines = []
    for exp, lab in (
        ("PayloadSines", "slotine_li"),
        ("Identification", "mean"),
        ("FreeMotion", "parra_vega_free"),
        ("WallPolish", "parra_vega_force_paper"),
        ("WallPolish", "parra_vega_force_stable"),
    ):
        for s in SIMS:
            d = R.d(exp, lab, s)
            if not d or "theta_err_start" not in d:
                continue
            lines.append(
                f"| {exp} | {lab} | {s} | "
                + " | ".join(f"{a:.3g} → {b:.3g}" for a, b in zip(d["theta_err_start"], d["theta_err_end"]))
                + " |"
            )
    if not lines:
        return []
    head = [
        "",
        "### |θ̂ − θ| at start → end per parameter",
        "",
        "| experiment | controller | sim | " + " | ".join(THETA_NAMES) + " |",
        "|---|---|---|" + "---|" * len(THETA_NAMES),
    ]
    return head + lines


def _run_seconds(results: list[dict[str, Any]]) -> dict[str, float]:
    """Wall-clock seconds summed over the runs of each simulation (``+delayed_force`` counted with its sim)."""
    return {s: sum(r["row"]["wall_s"] for r in results if r["row"]["simulation"].split("+")[0] == s) for s in SIMS}


def write_report(results: list[dict[str, Any]], out: Path, runtime_s: float, figs: list[Path]) -> list[dict[str, Any]]:
    R = Results(results)
    rows = claims(R)
    L = [
        "# Paper reproduction report",
        "",
        'Generated by `scripts/reproduce.py` (do not edit by hand). Paper gains (`gain_set="paper"` where the '
        "YAML has labelled sets), the tasks' parameter errors and durations. Three simulations of each run: "
        "ideal-RK4 = `simulate_ideal` (the papers' ideal-constraint DAE, bilateral for WallPolish / "
        "CircleConstraint; controller sampled at 1 kHz, torque held, plant integrated by RK4: the "
        "continuous-time system of the papers' claims), ideal-Euler = the same with PyBullet's semi-implicit "
        "Euler, PyBullet = `ConstrainedArmEnv` with the controller as prior and zero residual. The overall "
        "verdict is taken from ideal-RK4 and PyBullet; the gap column says whether the verdict changes with "
        "the integration (ideal-RK4 → ideal-Euler) or with contact/sensing (ideal-Euler → PyBullet). "
        "Per-run metrics: `metrics.csv`; traces: `traces/`.",
        "",
        f"Wall-clock of this run: {runtime_s:.1f} s; summed over its runs (both workers): "
        + ", ".join(f"{SIM_TITLES[s]} {t:.1f} s" for s, t in _run_seconds(results).items()) + ".",
        "",
        "## Claims",
        "",
        "| claim | paper | " + " | ".join(f"{SIM_TITLES[s]} measured" for s in SIMS)
        + " | verdict | gap | reason (if not reproduced) | rule |",
        "|---|---|" + "---|" * len(SIMS) + "---|---|---|---|",
    ]
    for r in rows:
        cells = [r["claim"], r["paper"], *(r["measured"][s] for s in SIMS), r["verdict"], r["gap"], r["reason"],
                 r["rule"]]
        L.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    L += _gaps_section(R, rows)
    L += _theta_table(R)
    import baselines.reproduction as rep

    L += [
        "",
        "## Documented choices",
        "",
        "```",
        (rep.__doc__ or "").split("Documented choices\n------------------")[-1].strip(),
        "```",
        "",
        "* The ideal simulations apply the controller's torque unclipped; PyBullet clips it to the task's "
        "torque limit (see `torque_saturation_frac` in metrics.csv: e.g. computed torque on FineMotion).",
        "* `θ̂(0)` in the tables is the task's estimated model (parra_vega_free: its first recorded estimate, "
        "started at zero). Identification: the best guess is the mean of the final θ̂ over the runs.",
        "* PyBullet runs end early on the env's terminations (force limit, unstable, workspace); such a run "
        "fails every convergence claim. FineMotion PyBullet runs use `terminate_on_collision=False`, but "
        "the force limit still ends them.",
    ]
    L += [
        "",
        "## Verdict rules",
        "",
        "```",
        (__doc__ or "")
        .split("Verdict rules (explicit; applied to each simulation's run separately):")[-1]
        .strip(),
        "```",
        "",
        "## Runs",
        "",
        "| experiment | controller | gain set | sim | termination | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        w = r["row"]
        L.append(
            "| " + " | ".join(str(w[k]) for k in ("experiment", "controller", "gain_set", "simulation", "termination",
                                                  "wall_s")) + " |"
        )
    L += ["", "## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figs]
    (out / "REPORT.md").write_text("\n".join(L) + "\n")
    return rows
