"""Mutation testing of the core (mutmut): ``python scripts/mutation.py MODULE [MODULE ...]``.

Each MODULE (a file or folder of :data:`MODULE_TESTS`, e.g.
``constrained_envs/sensing.py``) is mutated by mutmut and every mutant is run
against the tests declared for it in :data:`MODULE_TESTS` (only those that
execute the mutated function, which mutmut finds by tracing a clean run).
The run works in ``runs/mutation/<module>/`` (mutmut's ``mutants/`` copy),
never in the source tree, and writes ``results/mutation/<module>.md``: the
counts, the score over non-equivalent mutants, each surviving mutant's diff
and every mutant judged equivalent (:data:`EQUIVALENT`) with why. Mutants of
:data:`EXCLUDED` functions are not run (code being replaced elsewhere).
``results/mutation/summary.md`` gathers the per-module lines.

    nice -n 10 .venv/bin/python scripts/mutation.py constrained_envs/sensing.py --max-children 2

It is CPU-heavy (each mutant re-runs its tests): run it niced. The wall time
of each module is in its report. ``--rejudge`` rewrites the reports from the
last run's verdicts without running a mutant again (after judging a survivor
equivalent in :data:`EQUIVALENT`); ``--recheck`` first runs the last run's
survivors again (after adding the tests that kill them).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The tests run against the mutants of each module (the module's own tests: targeted, so that a run
#: takes minutes, not hours). A module not listed here is an error.
MODULE_TESTS: dict[str, tuple[str, ...]] = {
    "constrained_envs/model": ("tests/test_model.py", "tests/test_planar.py", "tests/test_model_properties.py",
                               "tests/test_model_oracles.py", "tests/test_model_validation.py",
                               "tests/test_tasks_reference.py"),
    "constrained_envs/sensing.py": ("tests/test_sensing.py", "tests/test_scenarios_effects.py",
                                    "tests/test_physics_loop.py"),
    "constrained_envs/physics_loop.py": ("tests/test_physics_loop.py", "tests/test_scenarios_effects.py",
                                         "tests/test_hardening_env.py", "tests/test_start_scenario.py"),
    "constrained_envs/observation.py": ("tests/test_observation.py",),
    "constrained_envs/metrics.py": ("tests/test_metrics.py",),
    "constrained_envs/tasks": ("tests/test_tasks_reference.py", "tests/test_tasks_contract.py",
                               "tests/test_terminations.py",
                               "tests/test_start_scenario.py", "tests/test_config_schema.py", "tests/test_reward.py",
                               "tests/test_tasks_checks.py"),
    "agents/experiments/reproduction/rules.py": ("tests/test_reproduce.py", "tests/test_reproduction_rules.py"),
    # the planar and the n-joint controllers (baselines/ndof: the planar-equal and Panda tests), their gains
    "baselines": ("tests/test_baselines_free_interface.py", "tests/test_baselines_free_tracking.py",
                  "tests/test_baselines_constrained_contracts.py", "tests/test_baselines_constrained_ideal_sim.py",
                  "tests/test_initial_theta.py", "tests/test_baselines_ndof_equal.py",
                  "tests/test_panda_controllers.py", "tests/test_controllers_registry.py",
                  "tests/test_baselines_mutation_oracles.py"),
    # (not tests/test_study.py: it runs whole tiny studies, 4.5 min per mutant)
    "agents/experiments/study/statistics.py": ("tests/test_study_statistics.py",
                                               "tests/test_study_statistics_oracles.py",
                                               "tests/test_study_report.py"),
}

#: Functions whose mutants are not run, with why (mutant names contain the function name).
EXCLUDED: dict[str, dict[str, str]] = {}
#: Files of a module that are not mutated at all, with why.
EXCLUDED_FILES: dict[str, dict[str, str]] = {}

#: Equivalent mutants (the behaviour cannot change), by mutant name, with why. Kept here beside the
#: command so that the report names each one; a name that no longer exists is an error.
_M = "constrained_envs.model."
_S = "agents.experiments.study.statistics."
EQUIVALENT: dict[str, str] = {
    # observation.py
    "constrained_envs.observation.x_observation__mutmut_50":
        "np.fromiter without its count: the count only preallocates; the array is the same",
    "constrained_envs.observation.x_step_info__mutmut_12":
        "np.fromiter without its count: the count only preallocates; the array is the same",
    "constrained_envs.observation.x_step_info__mutmut_8":
        "np.fromiter dtype None is numpy's default float64, which float names",
    # metrics.py: NaN and None both become None (episode_metrics maps NaN to None); every reduced array is 1-D
    **{f"constrained_envs.metrics.x__error_stats__mutmut_{i}": "NaN written otherwise (None, 'NAN', the RMS of "
       "no rows): episode_metrics reports None either way" for i in (2, 5, 9)},
    **{f"constrained_envs.metrics.x__metrics__mutmut_{i}": "NaN written as None: episode_metrics reports None "
       "either way" for i in (55, 58, 171)},
    "constrained_envs.metrics.x__metrics__mutmut_13": "the reference recomputed although given: the same table",
    "constrained_envs.metrics.x_episode_metrics__mutmut_8": "the reference recomputed although given: the same table",
    "constrained_envs.metrics.x__rescaled__mutmut_3": "the rescaled form also where nothing overflowed: m·f(x/m) "
                                                      "equals f(x) to an ulp (and traces are finite)",
    **{f"constrained_envs.metrics.x__mean__mutmut_{i}": "axis or dtype dropped: _mean only reduces 1-D float64 "
       "or bool arrays, whose default sum is the same" for i in (4, 6, 7)},
    "constrained_envs.metrics.x_episode_metrics__mutmut_1": "without errstate only numpy's overflow warning differs",
    "constrained_envs.metrics.x__row_norms__mutmut_12": "hypot also for rows that did not overflow: equal to the "
                                                       "sum-of-squares norm to an ulp (no tolerance tells them apart)",
    **{f"constrained_envs.metrics.x__row_norms__mutmut_{i}": "isfinite over the whole array: differs only for a "
       "trace holding a non-finite row, which the loop never records" for i in (14, 16)},
    # model/
    _M + "constraints.xǁCircleConstraintǁhessian_at__mutmut_12": "0.0 / rho and 0.0 * rho are both 0",
    **{_M + n: "< for ≤ (or the reverse) at a tolerance: differs only for a value equal to it to the last bit "
       "(|J_dep| = 1e-9, |det J| = 1e-9, |sin q2| = 1e-3, | |n| − 1 | = 1e-9, c2 = −1)"
       for n in ("constraints.xǁConstraintǁ_Q_from__mutmut_5", "constraints.xǁPlaneConstraintǁ__post_init____mutmut_8",
                 "kinematics.x_joint_reference__mutmut_16", "kinematics.x_joint_reference_batch__mutmut_38",
                 "planar.x_constraint_geometry__mutmut_73", "kinematics.x_inverse_kinematics__mutmut_28")},
    _M + "kinematics.x_joint_reference_batch__mutmut_19": "|c2| ≥ 1 refused here instead of a step later: a point "
        "at |c2| = 1 exactly has sin q2 = 0 and is refused as singular either way",
    **{_M + n: "np.asarray or astype without float: the inputs are float arrays (or float sequences) already"
       for n in ("constraints.xǁPlaneConstraintǁsurface_values__mutmut_3",
                 "constraints.xǁPlaneConstraintǁsurface_values__mutmut_5", "dynamics.x_forward_dynamics__mutmut_22",
                 "dynamics.x_forward_dynamics__mutmut_24", "dynamics.x_rk4_step__mutmut_14",
                 "kinematics.x_tool_velocity__mutmut_6", "kinematics.x_tool_velocity__mutmut_8")},
    **{_M + n: "a longer vector than needed: the function reads its first two entries only"
       for n in ("dynamics.x_forward_dynamics__mutmut_11", "dynamics.x_rk4_step__mutmut_11")},
    _M + "kinematics.x__rows_2x2__mutmut_13": "reshape(-2, 2, 2): numpy infers any negative dimension like −1",
    **{f"{_M}kinematics.x_jacobian__mutmut_{i}": "J_x does not depend on the rates passed with it (only dJ does)"
       for i in (18, 19)},
    **{_M + n: "a slice end past the tuple's 10 entries: the same 4 entries"
       for n in ("kinematics.x_jacobian_dot__mutmut_28", "kinematics.x_joint_reference_batch__mutmut_114")},
    _M + "kinematics.x_joint_reference_batch__mutmut_128": "einsum subscripts in capitals: the same labels",
    _M + "kinematics.x_joint_reference_batch__mutmut_30": "the elbow of a call that only raises for a point out of "
                                                            "reach: its message does not name the elbow",
    _M + "kinematics.x_joint_reference_batch__mutmut_66": "zeros_like(None) is a scalar 0 that broadcasts like the "
                                                            "zero column",
    # tasks/
    "constrained_envs.tasks.base.xǁReferenceTableǁ__post_init____mutmut_2": "writeable None is writeable False",
    "constrained_envs.tasks.base.xǁReferenceTableǁpacked__mutmut_9": "np.column_stack stacks a 1-D column as a "
                                                                      "column already: the reshape changes nothing",
    **{f"constrained_envs.tasks.{m}__mutmut_{i}": "np.asarray without dtype float: the config's values are "
       "validated floats already" for m, i in (("base.xǁTaskǁ__init__", 13), ("base.xǁTaskǁ__init__", 15),
                                               ("free_motion.xǁFreeMotionTaskǁinitial_state", 2),
                                               ("free_motion.xǁFreeMotionTaskǁinitial_state", 4),
                                               ("free_motion.xǁFreeMotionTaskǁreference_table", 4),
                                               ("free_motion.xǁFreeMotionTaskǁreference_table", 6),
                                               ("payload_tracking.xǁPayloadTrackingTaskǁreference_table", 9),
                                               ("payload_tracking.xǁPayloadTrackingTaskǁreference_table", 11),
                                               ("payload_tracking.xǁPayloadTrackingTaskǁreference_table", 13),
                                               ("payload_tracking.xǁPayloadTrackingTaskǁreference_table", 15))},
    **{f"constrained_envs.tasks.base.xǁTaskǁcheck_reference__mutmut_{i}": "≤ for < at the check's threshold: "
       "differs only for a path whose |sin q2| or |J_dep| equals it to the last bit" for i in (17, 34)},
    **{f"constrained_envs.tasks.config.x__plain__mutmut_{i}": "the dataclass handed back unconverted: pydantic "
       "serialises a dataclass a serializer returns into the same dict (asdict)" for i in (1, 4)},
    "constrained_envs.tasks.wall_polish.xǁWallPolishTaskǁinitial_state__mutmut_11": "the elbow argument dropped: "
        "inverse_kinematics defaults to elbow 1, and a WallPolish task with elbow −1 is refused (its dependent "
        "joint is singular on the path) before its start is ever computed",
    # agents/experiments/study/statistics.py
    **{f"{_S}{n}": "np.asarray or astype without float: every result is the same float for float or integer "
       "input (divisions, comparisons and np.where with 0.0 promote), and the callers pass float scores"
       for n in ("x_holm__mutmut_3", "x_holm__mutmut_5", "x_ratio__mutmut_7", "x_ratio__mutmut_9",
                 "x_ratio__mutmut_11", "x_ratio__mutmut_13", "x_run_means__mutmut_3", "x_run_means__mutmut_5",
                 "x_wins__mutmut_3", "x_wins__mutmut_5", "x_wins__mutmut_7", "x_wins__mutmut_9",
                 "x_wins__mutmut_19", "xǁEstimateǁof__mutmut_3", "xǁEstimateǁof__mutmut_5",
                 "xǁResamplerǁrun_means__mutmut_3", "xǁResamplerǁrun_means__mutmut_5",
                 "xǁResamplerǁrun_means__mutmut_42")},
    **{f"{_S}{n}": "None written into a float array is NaN" for n in ("x_run_means__mutmut_26",
                                                                       "xǁResamplerǁrun_means__mutmut_48")},
    **{f"{_S}xǁResamplerǁrun_means__mutmut_{i}": "einsum subscripts in capitals: the same labels" for i in (25, 41)},
    **{f"{_S}x_fmt__mutmut_{i}": "the sign test of an infinite x: > 1 and ≥ 0 split ±inf as > 0 does"
       for i in (9, 10)},
    f"{_S}x_holm__mutmut_23": "statsmodels' multipletests lowercases the method name",
    f"{_S}xǁResamplerǁseed_indices__mutmut_11": "Generator.integers(runs) is integers(0, runs): the same draws "
                                                  "from the same stream",
    # sensing.py
    **{f"constrained_envs.sensing.x_normal_force_of__mutmut_{i}": "a plane's normal_at ignores the point (the "
       "normal is constant): any point gives the same normal" for i in (5, 6, 9, 10)},
    "constrained_envs.sensing.xǁDelayLineǁclear__mutmut_7": "a ring one longer than steps + 1: push indexes it "
                                                            "modulo steps + 1, the extra slot is never read",
    "constrained_envs.sensing.xǁDelayLineǁclear__mutmut_9": "the ring starts at another slot: a ring's output "
                                                            "does not depend on where it starts",
    **{f"constrained_envs.sensing.xǁSensorǁ__init____mutmut_{i}": "an initial value that start() overwrites "
       "before any read (the loop always starts a sensor)" for i in (10, 11, 12, 13, 14, 15)},
    "constrained_envs.sensing.xǁSensorǁ__init____mutmut_4": "a zero-step delay line where none was: DelayLine(0) "
                                                            "returns each sample as pushed",
    "constrained_envs.sensing.xǁSensorǁload__mutmut_12": "one noise row more than the step reads: never indexed",
    "constrained_envs.sensing.xǁSensorǁstart__mutmut_10": "one noise row more than row 0 reads: never indexed",
    "constrained_envs.sensing.xǁSensorǁstart__mutmut_3": "the delay line filled by the first push instead: start's "
                                                         "first push is the same reset reading",
    # physics_loop.py
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁ__init____mutmut_{i}": "an initial value that start() "
       "overwrites before any read (the env starts the loop at every reset)" for i in range(18, 30)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁ_physics_steps__mutmut_{i}": "≥ for > in a running max/min: "
       "an equal value changes neither" for i in (114, 116, 118, 120)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁ_physics_steps__mutmut_{i}": "finite None for False: "
       "StepStats.finite is only tested for truth" for i in (26, 86)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁ_physics_steps__mutmut_{i}": "a sign in the sum that detects a "
       "non-finite reading: NaN and inf propagate whatever the signs; they differ only when finite readings "
       "near 1e308 overflow one way and not the other" for i in (80, 81, 82, 83, 84, 85)},
    "constrained_envs.physics_loop.xǁPhysicsLoopǁ_physics_steps__mutmut_136": "> for ≥ on the clearance: differs "
        "only with the tool centre exactly on the surface (φ = 0.0 bit for bit)",
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁstart__mutmut_{i}": "the payload jump of a nominal episode: "
       "step −2 or mass 1 instead of −1 and 0, never reached (no physics step has index < 0)" for i in (25, 26)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁscenario_trace__mutmut_{i}": "the trace view's default rows "
       "(start 0, stop the filled rows) given explicitly or not: the same rows" for i in (8, 9, 12)},
    "constrained_envs.physics_loop.xǁPhysicsLoopǁscenario_trace__mutmut_6": "the sensor's record is never None "
        "here: scenario_trace runs only with a recorded trace, and then the env gives the sensor one",
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁstart__mutmut_{i}": "_prior_k before the first prior call: "
       "with a prior, start's torque_of_prior sets it; without one it is never read" for i in (73, 74, 75)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁstart__mutmut_{i}": "prior_torque without a prior: read only "
       "when there is a prior (the loop and the env's observation)" for i in (96, 97)},
    **{f"constrained_envs.physics_loop.xǁPhysicsLoopǁtorque_of_prior__mutmut_{i}": "np.asarray without dtype float: "
       "the result feeds float sums at once (p + u, τ/limit), so an integer torque gives the same floats"
       for i in (3, 5)},
    # baselines/: initial values that the first torque call overwrites before any read
    **{f"baselines.classic.xǁ{f}__mutmut_{i}": "the errors' and the called flag's initial values: signals() "
       "reports nothing until a torque call has set both (None is falsy like False)"
       for f, ids in (("PDǁ_reset", range(16, 22)), ("JointErrorControllerǁ_reset_gains", range(8, 14)))
       for i in ids},
    **{f"baselines.slotine_li.xǁSlotineLiǁtorque__mutmut_{i}": "Δx, Δz of the joint-space form: signals() "
       "reports them only in Cartesian space, where they are computed" for i in (27, 28)},
    **{f"baselines.ndof.{m}__mutmut_{i}": "an empty record None instead of () or {}: signals() tests it for truth "
       "only, and the first torque call replaces it" for m, i in (("parra_vega_fine.xǁParraVegaFineǁ_reset", 36),
                                                                 ("slotine_li.xǁSlotineLiǁ_reset", 95))},
    "baselines.ndof.parra_vega_force.xǁ_Surfacesǁ__init____mutmut_8": "S_p(t0)'s initial value: the first call "
        "(t = t0) sets it before it is read",
    **{f"baselines.ndof.parra_vega_free.xǁParraVegaFreeǁ_reset__mutmut_{i}": "t0's initial value: the first call "
       "sets it (with S(t0)) before it is read" for i in (93, 94)},
    "baselines.ndof.parra_vega_free.xǁParraVegaFreeǁtorque__mutmut_56": "the enhanced flag None for False: it is "
        "only tested for truth",
    **{f"baselines.parra_vega_free.xǁParraVegaFreeǁ{m}__mutmut_{i}": "the enhanced flag None for False: it is "
       "only tested for truth" for m, i in (("torque", 118),)},
    **{f"baselines.parra_vega_free.xǁParraVegaFreeǁ_reset__mutmut_{i}": "S(t0), t0 and the started flag's initial "
       "values: the first call sets them before any read (None is falsy like False)" for i in (81, 82, 83, 84, 85)},
    "baselines.parra_vega_free.xǁParraVegaFreeǁ_reset__mutmut_87": "an empty record None instead of (): signals() "
        "tests it for truth only, and the first torque call replaces it",
    "baselines.parra_vega_free.xǁParraVegaFreeǁ_reset__mutmut_69": "θ̂'s placeholder before θ̂ = D p̂: "
        "_theta_from_p overwrites all seven entries at once",
    "baselines.parra_vega_free.xǁParraVegaFreeǁ_reset__mutmut_71": "p̂ of the base parametrisation: read only "
        "with the physical one",
    # baselines/: comparisons at a tie, zip's strictness, dtypes
    **{n: "< for ≤ (or the reverse) at a threshold: differs only for a value equal to it to the last bit "
       "(|det J_x| = 1e-9, |S_q,i| = δ)"
       for n in ("baselines.slotine_li.xǁSlotineLiǁtorque__mutmut_46",
                 "baselines.ndof.slotine_li.xǁSlotineLiǁ_references__mutmut_17",
                 "baselines.ndof.parra_vega_free.xǁParraVegaFreeǁtorque__mutmut_63",
                 "baselines.parra_vega_free.xǁParraVegaFreeǁtorque__mutmut_140",
                 "baselines.parra_vega_free.xǁParraVegaFreeǁtorque__mutmut_142")},
    **{f"baselines.{m}__mutmut_{i}": "zip without strict=True: the names and the values zipped always have the "
       "same length (7 θ̂, 4 p̂, the 15 recorded signals)"
       for m, ids in (("slotine_li.xǁSlotineLiǁsignals", (25, 28, 29)),
                      ("parra_vega_fine.xǁParraVegaFineǁsignals", (24, 27, 28)),
                      ("parra_vega_free.xǁParraVegaFreeǁsignals", (43, 46, 47, 51, 54, 55, 59, 62, 66)),
                      ("parra_vega_force.xǁParraVegaForceǁsignals", (39, 42, 43)))
       for i in ids},
    **{f"baselines.{m}__mutmut_{i}": "adaptation switched on by Γ ≥ 0 instead of > 0: with every Γ entry 0 the "
       "update adds dt·0·(Yᵀs) = 0, so θ̂ stays as it was"
       for m, i in (("slotine_li.xǁSlotineLiǁ_reset", 29), ("ndof.slotine_li.xǁSlotineLiǁ_reset", 84),
                    ("parra_vega_free.xǁParraVegaFreeǁ_reset", 17),
                    ("ndof.parra_vega_free.xǁParraVegaFreeǁ_reset", 82))},
    **{f"baselines.classic.xǁPDǁtorque__mutmut_{i}": "the test that skips adding Ĝ(q): it is skipped only when "
       "the gravity terms g θ4, g θ5 are both 0 (compensation off, or g = 0), and adding them then adds 0; when "
       "one is nonzero both are (θ4 = m1 lc1 + m2 l1 > 0 and θ5 = m2 lc2 > 0 for every arm)" for i in range(19, 24)},
    **{f"baselines.{m}__mutmut_{i}": "± S_dF, or S_dF's exponential changed: S_dF = ΔF(t0) e^{−η(t−t0)} ≡ 0 since "
       "ΔF(t0) = 0 (the exponential stays finite over any episode: η t < 709)"
       for m, ids in (("ndof.parra_vega_force.xǁParraVegaForceǁtorque", (53, 66, 77)),
                      ("parra_vega_force.xǁParraVegaForceǁtorque", (61, 72)),
                      ("parra_vega_force.xǁParraVegaForceǁ_force_surface", (8, 11, 12, 14))) for i in ids},
    **{f"baselines.parra_vega_force.xǁParraVegaForceǁ_reset__mutmut_{i}": "S_p(t0)'s initial value: the first "
       "call (t = t0) sets it before it is read" for i in (12, 13)},
    **{f"baselines.ndof.{m}__mutmut_{i}": "np.array without dtype float: its entries are floats already (the "
       "validated gains, ArmParams' masses and frictions)" for m, i in (("parra_vega_free.x_physical_map", 12),
                                                                         ("parra_vega_free.x_physical_map", 14))},
    "baselines.policy.xǁControllerPolicyǁpredict__mutmut_1": "deterministic's default: the argument is ignored "
        "(controllers are deterministic; SB3's signature)",
    **{f"baselines.policy.xǁControllerPolicyǁpredict__mutmut_{i}": "np.asarray without dtype float: the torque is "
       "divided by the float torque limit at once, so an integer torque gives the same action" for i in (16, 18)},
}

STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 34: "skipped", 36: "timeout",
          24: "timeout", -24: "timeout", 152: "timeout", 255: "timeout", 37: "caught by type check",
          -11: "segfault", -9: "segfault", None: "not checked"}


def module_key(path: str) -> str:
    """The :data:`MODULE_TESTS` key of ``path`` (a file or folder of the repository)."""
    key = path.rstrip("/")
    if key not in MODULE_TESTS:
        raise SystemExit(f"error: unknown module {path!r}; known: {', '.join(MODULE_TESTS)}")
    return key


def slug(key: str) -> str:
    return key.replace("/", ".").removesuffix(".py")


def _config_toml(key: str) -> str:
    """The repository's pyproject.toml with a ``[tool.mutmut]`` section for ``key`` (tests read the file)."""
    top = key.split("/")[0]
    only = f"{key}/*" if not key.endswith(".py") else key
    tests = json.dumps(list(MODULE_TESTS[key]))
    skip = json.dumps(list(EXCLUDED_FILES.get(key, {})))
    copy = json.dumps([n for n in ("configs", "results", "agents", "baselines", "scripts", "docs", "README.md",
                                   "mkdocs.yml") if n != top])  # the mutated package is mutmut's own copy
    return ((ROOT / "pyproject.toml").read_text()
            + f'\n[tool.mutmut]\nsource_paths = ["{top}"]\nonly_mutate = ["{only}"]\ndo_not_mutate = {skip}\n'
            f"pytest_add_cli_args_test_selection = {tests}\n"
            'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]\n'
            f"also_copy = {copy}\n")


def prepare(key: str, work: Path) -> None:
    """A fresh work folder: links to the sources and tests, and a pyproject.toml with the mutmut config."""
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    for name in ("constrained_envs", "baselines", "agents", "tests", "configs", "results", "scripts", "docs",
                 "README.md", "mkdocs.yml"):
        (work / name).symlink_to(ROOT / name)
    (work / "pyproject.toml").write_text(_config_toml(key))


def mutant_results(work: Path) -> dict[str, int | None]:
    """mutant name -> exit code, from mutmut's ``.meta`` files."""
    out: dict[str, int | None] = {}
    for meta in (work / "mutants").rglob("*.meta"):
        out.update(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def excluded(key: str, name: str) -> str | None:
    for func, why in EXCLUDED.get(key, {}).items():
        if re.search(rf"(^|[.ǁ_]){re.escape(func)}__mutmut_\d+$", name):
            return why
    return None


def mutmut(work: Path, *args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("mutmut")
    return subprocess.run([str(exe), *args], cwd=work, capture_output=True, text=True)


def run_module(key: str, max_children: int) -> dict:
    """Mutate one module, run its mutants, return the counts and the surviving mutants' diffs."""
    work = ROOT / "runs" / "mutation" / slug(key)
    prepare(key, work)
    t0 = time.perf_counter()
    generated = mutmut(work, "run", "--max-children", str(max_children), "no-such-mutant-*")
    names = mutant_results(work)
    if not names:
        raise SystemExit(f"error: mutmut generated no mutants for {key}:\n{generated.stdout}\n{generated.stderr}")
    chosen = sorted(n for n in names if excluded(key, n) is None)
    proc = mutmut(work, "run", "--max-children", str(max_children), *chosen)
    (work / "mutmut.log").write_text(proc.stdout + proc.stderr)
    return judged(key, work, time.perf_counter() - t0, proc.stdout)


def judged(key: str, work: Path, seconds: float, log: str) -> dict:
    """The verdicts of the mutants in ``work`` (a finished run) with :data:`EQUIVALENT` and :data:`EXCLUDED`
    as they are now: the counts and the surviving mutants' diffs."""
    results = mutant_results(work)
    chosen = [n for n in results if excluded(key, n) is None]
    unchecked = [n for n in chosen if results.get(n) is None]
    if unchecked:  # mutmut stopped (a failing clean run, a broken stats run): no verdict to report
        raise SystemExit(f"error: mutmut left {len(unchecked)} of {len(chosen)} mutants of {key} unchecked; "
                         f"see {work / 'mutmut.log'}:\n{log[-1500:]}")
    status = {n: ("excluded" if excluded(key, n) else STATUS.get(results[n], "suspicious")) for n in results}
    unknown = [n for n in EQUIVALENT if n.startswith(slug(key) + ".") and n not in status]
    if unknown:
        raise SystemExit(f"error: EQUIVALENT names mutants that no longer exist: {unknown}")
    diffs = {n: mutmut(work, "show", n).stdout for n, s in status.items() if s not in ("killed", "excluded")}
    return {"key": key, "status": status, "diffs": diffs, "seconds": seconds, "log_tail": log[-2000:]}


def rejudge(key: str, recheck: bool, max_children: int) -> dict:
    """:func:`judged` on the last run's work folder: ``--rejudge`` runs no mutant again (after an entry of
    :data:`EQUIVALENT` was written), ``--recheck`` runs the survivors again first (after tests were added
    to kill them; mutmut traces the new tests). The wall time is the run's (from its files' times) plus
    the re-check's."""
    work = ROOT / "runs" / "mutation" / slug(key)
    metas = list((work / "mutants").rglob("*.meta"))
    if not metas:
        raise SystemExit(f"error: no finished run of {key} in {work}; run it first (without --rejudge/--recheck)")
    seconds = max(m.stat().st_mtime for m in metas) - (work / "pyproject.toml").stat().st_mtime
    log = (work / "mutmut.log").read_text() if (work / "mutmut.log").is_file() else ""
    if recheck:
        t0 = time.perf_counter()
        # every mutant not yet killed, those mutmut reset to unchecked (their function's source changed) too
        again = sorted(n for n, code in mutant_results(work).items()
                       if excluded(key, n) is None and n not in EQUIVALENT
                       and STATUS.get(code, "suspicious") not in ("killed", "timeout", "caught by type check"))
        if again:  # (mutmut run without names would run every mutant)
            # mutmut copied the tests when it generated the mutants: give it the current ones (it traces the new)
            shutil.copytree(ROOT / "tests", work / "mutants" / "tests", dirs_exist_ok=True)
            proc = mutmut(work, "run", "--max-children", str(max_children), *again)
            log = proc.stdout + proc.stderr
            (work / "mutmut-recheck.log").write_text(log)
            seconds += time.perf_counter() - t0
    return judged(key, work, seconds, log)


def report(res: dict) -> tuple[str, str]:
    """(Markdown report of one module, its summary line)."""
    st = res["status"]
    counts: dict[str, int] = {}
    for s in st.values():
        counts[s] = counts.get(s, 0) + 1
    stale = [n for n in st if n in EQUIVALENT and st[n] in ("killed", "timeout", "caught by type check")]
    if stale:  # a killed mutant is no equivalent one: the list names another mutant than it explains
        raise SystemExit(f"error: EQUIVALENT names killed mutants (renumbered?): {stale}")
    equivalent = [n for n in st if n in EQUIVALENT]
    judged = [n for n, s in st.items() if s != "excluded" and n not in equivalent]
    killed = [n for n in judged if st[n] in ("killed", "timeout", "caught by type check")]
    score = len(killed) / len(judged) if judged else float("nan")
    line = (f"| `{res['key']}` | {len(st)} | {len(killed)} | {len(judged) - len(killed)} | {len(equivalent)} | "
            f"{counts.get('excluded', 0)} | {score:.1%} | {res['seconds'] / 60:.1f} |")
    out = [f"# Mutation testing of `{res['key']}`", "",
           f"`python scripts/mutation.py {res['key']}` (mutmut; tests: "
           + ", ".join(f"`{t}`" for t in MODULE_TESTS[res["key"]]) + ")", "",
           f"- mutants: {len(st)}; " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
           f"- equivalent (named below with why): {len(equivalent)}",
           f"- score over non-equivalent, non-excluded mutants: **{score:.1%}** ({len(killed)} of {len(judged)})",
           f"- wall time: {res['seconds'] / 60:.1f} min", ""]
    if equivalent:
        out += ["## Equivalent mutants", ""] + [f"- `{n}`: {EQUIVALENT[n]}" for n in sorted(equivalent)] + [""]
    survivors = [n for n in sorted(res["diffs"]) if n not in equivalent]
    if survivors:
        out += ["## Surviving mutants", ""]
        for n in survivors:
            out += [f"### `{n}` ({st[n]})", "", "```diff", res["diffs"][n].strip(), "```", ""]
    excl = {**EXCLUDED_FILES.get(res["key"], {}), **EXCLUDED.get(res["key"], {})}
    if excl:
        out += ["## Excluded (not mutated)", ""] + [f"- `{f}`: {why}" for f, why in excl.items()] + [""]
    return "\n".join(out), line


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("modules", nargs="+", help=f"modules to mutate: {', '.join(MODULE_TESTS)}")
    ap.add_argument("--max-children", type=int, default=2, help="parallel mutant runs (default 2)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "mutation", help="report folder")
    again = ap.add_mutually_exclusive_group()
    again.add_argument("--rejudge", action="store_true",
                       help="rewrite the reports from the last run's verdicts (no mutant is run again), e.g. "
                            "after judging a survivor equivalent in EQUIVALENT")
    again.add_argument("--recheck", action="store_true",
                       help="run the last run's survivors again (after adding tests to kill them), then report")
    args = ap.parse_args(argv)
    keys = [module_key(m) for m in args.modules]
    args.out.mkdir(parents=True, exist_ok=True)
    summary = args.out / "summary.md"
    header = ["# Mutation testing: summary", "",
              "`python scripts/mutation.py MODULE ...` writes one report per module here; score = killed / "
              "(mutants - equivalent - excluded).", "",
              "| module | mutants | killed | survived | equivalent | excluded | score | minutes |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for key in keys:
        if args.rejudge or args.recheck:
            res = rejudge(key, args.recheck, args.max_children)
        else:
            res = run_module(key, args.max_children)
        text, line = report(res)
        (args.out / f"{slug(key)}.md").write_text(text + "\n")
        # the summary as it is now (another module's run may have written it since this one started)
        lines = summary.read_text().splitlines() if summary.is_file() else []
        rows = {ln.split("|")[1].strip(): ln for ln in lines if ln.startswith("| `")}
        rows[f"`{key}`"] = line
        print(line, flush=True)
        summary.write_text("\n".join(header + [rows[k] for k in sorted(rows)]) + "\n")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    raise SystemExit(main(sys.argv[1:]))
