"""The SPEC §5 episode metrics on synthetic traces, each column against its definition written out here
with plain numpy (np.sqrt(np.mean(e²)), np.max, counts), on every kind of task: free motion, a desired
contact (WallPolish) and a surface not to touch (FineMotion)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from constrained_envs.metrics import CONTACT_THRESHOLD, METRIC_COLUMNS, episode_metrics
from constrained_envs.tasks import make_task

RNG = np.random.default_rng(7)


def _trace(task, n: int, dq_err: float = 0.01) -> dict[str, np.ndarray]:
    t = 0.05 + np.arange(n) * 1e-3 * 50  # 50 ms rows from t = 0.05 s: the episode spans the transient time
    ref = task.reference_table(t)
    q = ref.q + dq_err * np.column_stack([np.sin(3 * t), np.cos(2 * t)])
    return {"t": t, "q": q, "dq": np.zeros_like(q), "f_n": RNG.uniform(0.0, 30.0, n),
            "tau": RNG.normal(0.0, 10.0, (n, 2)), "saturated": RNG.random(n) < 0.3,
            "force": np.zeros((n, 2))}


def _fk(task, q):
    a = task.arm
    return np.column_stack([a.l1 * np.cos(q[:, 0]) + a.l2 * np.cos(q[:, 0] + q[:, 1]),
                            a.l1 * np.sin(q[:, 0]) + a.l2 * np.sin(q[:, 0] + q[:, 1])])


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def _common(task, tr, m):
    ref = task.reference_table(tr["t"])
    post = tr["t"] >= task.config.transient_time
    assert 0 < post.sum() < len(post)
    for name, err in (("joint_err", np.linalg.norm(tr["q"] - ref.q, axis=1)),
                      ("task_err", np.linalg.norm(_fk(task, tr["q"]) - ref.x, axis=1))):
        expected = {f"{name}_rms": _rms(err), f"{name}_max": err.max(), f"{name}_final": err[-1],
                    f"{name}_rms_post": _rms(err[post]), f"{name}_max_post": err[post].max()}
        for key, value in expected.items():
            assert m[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    tau = tr["tau"][1:]
    assert m["torque_rms"] == pytest.approx(_rms(np.linalg.norm(tau, axis=1)), rel=1e-12)
    assert m["torque_saturation_frac"] == pytest.approx(np.mean(tr["saturated"][1:]), rel=1e-12)
    assert m["chattering"] == pytest.approx(np.mean(np.linalg.norm(np.diff(tau, axis=0), axis=1)), rel=1e-12)
    assert m["physics_steps"] == len(tr["t"]) and m["sim_time"] == pytest.approx(tr["t"][-1] - tr["t"][0])
    assert m["force_max"] == pytest.approx(tr["f_n"].max(), rel=1e-15)
    assert set(m) == set(METRIC_COLUMNS)
    return ref, post


def test_free_motion_metrics():
    task = make_task("FreeMotion")
    tr = _trace(task, 80)
    m = episode_metrics(task, tr)
    _common(task, tr, m)
    for key in ("force_err_rms", "force_err_max", "force_err_rms_post", "force_err_max_post", "out_of_contact_frac",
                "first_collision_time", "min_clearance", "constraint_violation_max"):
        assert m[key] is None, key  # not applicable: None, not NaN
    assert (m["collision_steps"], m["contact_collision_steps"], m["clearance_collision_steps"]) == (0.0, 0.0, 0.0)


def test_contact_task_metrics():
    task = make_task("WallPolish")
    tr = _trace(task, 90)
    tr["f_n"][:5] = 0.0  # out of contact at the start
    tr["f_n"][5] = CONTACT_THRESHOLD  # at the threshold counts as out of contact
    m = episode_metrics(task, tr)
    ref, post = _common(task, tr, m)
    fe = np.abs(tr["f_n"] - ref.f_d)
    assert m["force_err_rms"] == pytest.approx(_rms(fe), rel=1e-12)
    assert m["force_err_max"] == pytest.approx(fe.max(), rel=1e-12)
    assert m["force_err_rms_post"] == pytest.approx(_rms(fe[post]), rel=1e-12)
    assert m["force_err_max_post"] == pytest.approx(fe[post].max(), rel=1e-12)
    assert m["out_of_contact_frac"] == pytest.approx(6 / 90, rel=1e-12)
    phi = task.controller_constraint.surface_values(_fk(task, tr["q"])) + task.controller_constraint.offset
    assert m["constraint_violation_max"] == pytest.approx(np.abs(phi).max(), rel=1e-12)
    assert m["collision_steps"] == 0.0 and m["min_clearance"] is None  # contact is the task here


def test_collisions_with_a_surface_not_to_touch():
    task = make_task("FineMotion")
    tr = _trace(task, 60, dq_err=0.0)
    x = _fk(task, tr["q"])
    wall = task.surface
    clearance = -wall.surface_values(x)
    assert clearance.min() > 0  # on the reference: clear of the mirror
    tr["contact_f_n"] = np.zeros(60)
    tr["contact_f_n"][[20, 21]] = 0.5  # two steps PyBullet reports contact (any normalForce > 0)
    m = episode_metrics(task, tr)
    assert (m["collision_steps"], m["contact_collision_steps"], m["clearance_collision_steps"]) == (2.0, 2.0, 0.0)
    assert m["first_collision_time"] == pytest.approx(tr["t"][20]) and m["min_clearance"] == pytest.approx(
        clearance.min(), rel=1e-12)
    moved = type(wall)(dependent_joint=wall.dependent_joint, offset=wall.offset, normal=wall.normal,
                       distance=wall.distance - clearance[40] - 1e-9)  # a true surface that row 40 touches (−φ ≤ 0)
    m = episode_metrics(task, tr, surface=moved)
    kinematic = -moved.surface_values(x) <= 0.0
    assert m["clearance_collision_steps"] == float(kinematic.sum()) >= 1
    assert m["collision_steps"] == float((kinematic | (tr["contact_f_n"] > 0)).sum())
    first = np.flatnonzero(kinematic | (tr["contact_f_n"] > 0))[0]
    assert m["first_collision_time"] == pytest.approx(tr["t"][first])
    touching = type(wall)(dependent_joint=wall.dependent_joint, offset=wall.offset, normal=(1.0, 0.0),
                          distance=float(x[30, 0]))  # φ = x − distance is exactly 0 at row 30
    assert -touching.surface_values(x)[30] == 0.0
    m = episode_metrics(task, {**tr, "contact_f_n": np.zeros(60)}, surface=touching)
    gap = -(x @ np.array([1.0, 0.0]) - float(x[30, 0]))  # −φ of that surface, row by row
    assert gap[30] == 0.0 and m["clearance_collision_steps"] == float(np.count_nonzero(gap <= 0.0))  # −φ ≤ 0 touches
    assert m["first_collision_time"] <= tr["t"][30]
    phi = task.controller_constraint.surface_values(x) + task.controller_constraint.offset  # the growth surface
    assert task.controller_constraint.offset > 0
    assert m["constraint_violation_max"] == pytest.approx(np.abs(phi).max(), rel=1e-12)
    del tr["contact_f_n"]  # a simulation without a contact solver
    m = episode_metrics(task, tr)
    assert m["contact_collision_steps"] is None and m["collision_steps"] == m["clearance_collision_steps"] == 0.0


def test_an_episode_that_ends_before_the_transient_has_no_post_transient_errors():
    task = make_task("WallPolish")
    tr = {k: v[:10] for k, v in _trace(task, 90).items()}
    m = episode_metrics(task, tr)
    assert all(m[f"{q}_err_{s}_post"] is None for q in ("joint", "task", "force") for s in ("rms", "max"))
    one = {k: v[:1] for k, v in tr.items()}
    m = episode_metrics(task, one)
    assert (m["torque_rms"], m["torque_saturation_frac"], m["chattering"]) == (0.0, 0.0, 0.0)
    assert m["sim_time"] == 0.0 and m["physics_steps"] == 1.0
    two = {k: v[:2] for k, v in tr.items()}
    two["saturated"] = np.array([False, True])
    m = episode_metrics(task, two)  # the first row is the reset: only the second counts
    assert m["torque_rms"] == pytest.approx(np.linalg.norm(two["tau"][1]), rel=1e-12)
    assert (m["torque_saturation_frac"], m["chattering"]) == (1.0, 0.0)
    three = {k: v[:3] for k, v in tr.items()}
    assert episode_metrics(task, three)["chattering"] == pytest.approx(np.linalg.norm(tr["tau"][2] - tr["tau"][1]),
                                                                       rel=1e-12)


def test_metrics_do_not_overflow_on_huge_finite_torques():
    task = make_task("FreeMotion")
    tr = _trace(task, 30)
    tr["tau"] = np.tile([1e200, 3e200], (30, 1))  # each row's squares overflow: its norm by hypot
    tr["tau"][::2] *= -1
    m = episode_metrics(task, tr)
    assert m["torque_rms"] == pytest.approx(math.sqrt(10) * 1e200, rel=1e-12)
    assert m["chattering"] == pytest.approx(math.sqrt(10) * 2e200, rel=1e-12)
    tr["tau"] = np.tile([6e307, 0.0], (30, 1))  # the step changes 1.2e308 each: their sum overflows
    tr["tau"][::2] *= -1
    m = episode_metrics(task, tr)
    assert m["chattering"] == pytest.approx(1.2e308, rel=1e-12) and m["torque_rms"] == pytest.approx(6e307)
