"""The reward variants (constrained_envs/tasks/reward.py): closed forms, the termination bound, no flat region.

The no-flat-region tests put the tool at points along a straight approach to the task's surface and
along the surface toward the reference, from starts drawn over (and beyond) the study's start
distribution, and require the reward the task computes there to increase strictly. They fail on a
flat reward: the clipped variant, kept for the ablation, is shown to fail them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.model.planar import tool_point
from constrained_envs.scenarios.runtime import start_state
from constrained_envs.tasks import TASK_NAMES, RewardInputs, make_task
from constrained_envs.tasks.reward import log_kernel

SURFACE_TASKS = ("WallPolish", "CircleConstraint", "FineMotion")
FREE_TASKS = ("FreeMotion", "PayloadTracking")
#: Start offsets (rad): the nominal start, the corners of ±0.05 rad (wider than the study's ±0.03) and draws.
_RNG = np.random.default_rng(0)
OFFSETS = [(0.0, 0.0), (0.05, 0.05), (-0.05, -0.05), (0.05, -0.05), (-0.05, 0.05),
           *[tuple(v) for v in _RNG.uniform(-0.05, 0.05, (6, 2))]]


def _rewards(task, points: np.ndarray, x_d: np.ndarray, f_n: float, f_d: float) -> np.ndarray:
    """The reward the task gives a surviving, effortless env step with the tool centre at each point."""
    surface = task.surface
    out = []
    for p in points:
        phi = surface.value_at(*p) if surface is not None else None
        step = RewardInputs(float(np.linalg.norm(p - x_d)), task.surface_error(phi), f_n, f_d, 0.0, 0, 10, False)
        out.append(sum(task.reward_terms(step).values()))
    return np.array(out)


def _strictly_increasing(values: np.ndarray) -> bool:
    return bool(np.all(np.diff(values) > 0.0))


def _start_point(task, offset: tuple[float, float]) -> np.ndarray:
    q, _ = start_state(task, {"start.q1": offset[0], "start.q2": offset[1]})
    return np.array(tool_point(task.arm.l1, task.arm.l2, *q))


def _target_value(task) -> float:
    """φ of the surface the tool should be on: 0 (pressing) or −δ (the growth surface of FineMotion)."""
    return -task.config.growth_offset if task.name == "FineMotion" else 0.0


def _onto_target(task, p: np.ndarray) -> np.ndarray:
    """``p`` moved along the surface normal onto the target surface."""
    n = np.array(task.surface.normal_at(*p))
    return p - (task.surface.value_at(*p) - _target_value(task)) * n


def _along_target(task, a: np.ndarray, b: np.ndarray, n: int = 60) -> np.ndarray:
    """Points on the target surface from ``a`` to ``b`` (both on it): a segment of a plane, an arc of a circle."""
    if task.name != "CircleConstraint":
        return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    r = np.linalg.norm(a)
    angles = np.linspace(math.atan2(a[1], a[0]), math.atan2(b[1], b[0]), n)
    return r * np.column_stack([np.cos(angles), np.sin(angles)])


def _force_levels(task, f_d: float) -> tuple[float, ...]:
    return (0.0, 0.5 * f_d, f_d) if task.contact_desired else (0.0,)


@pytest.mark.parametrize("name", SURFACE_TASKS)
@pytest.mark.parametrize("offset", OFFSETS)
def test_dense_reward_rises_along_a_straight_approach_to_the_surface(name, offset):
    task = make_task(name)
    ref = task.reference(0.0)
    x_d, f_d = np.array([ref.x1, ref.x2]), ref.f_d
    on_target = _onto_target(task, _start_point(task, offset))
    inward = np.array(task.surface.normal_at(*on_target))
    approach = on_target - np.linspace(0.30, 0.0, 61)[:, None] * inward  # from 30 cm on the robot's side
    values = _rewards(task, approach, x_d, 0.0, f_d)  # not touching yet: no force
    assert _strictly_increasing(values), np.diff(values).min()


@pytest.mark.parametrize("name", SURFACE_TASKS)
@pytest.mark.parametrize("offset", OFFSETS)
def test_dense_reward_rises_along_the_surface_toward_the_reference(name, offset):
    task = make_task(name)
    ref = task.reference(0.0)
    x_d, f_d = np.array([ref.x1, ref.x2]), ref.f_d
    start = _onto_target(task, _start_point(task, offset))
    paths = [_along_target(task, start, x_d)]
    tangent = np.array(task.surface.normal_at(*x_d))[::-1] * (1.0, -1.0)  # ⊥ to the normal
    for side in (1.0, -1.0):  # also from 20 cm before and after the reference along the surface
        far = _onto_target(task, x_d + side * 0.2 * tangent)
        paths.append(_along_target(task, far, x_d))
    for path in paths:
        if np.linalg.norm(path[0] - x_d) < 1e-6:
            continue  # the nominal CircleConstraint start is on the reference
        for f_n in _force_levels(task, f_d):
            values = _rewards(task, path[:-1], x_d, f_n, f_d)
            assert _strictly_increasing(values), (f_n, np.diff(values).min())


@pytest.mark.parametrize("name", FREE_TASKS)
@pytest.mark.parametrize("offset", OFFSETS)
def test_dense_reward_rises_toward_the_reference_on_free_tasks(name, offset):
    task = make_task(name)
    ref = task.reference(0.0)
    x_d = np.array([ref.x1, ref.x2])
    start = _start_point(task, offset)
    if np.linalg.norm(start - x_d) < 1e-6:
        start = x_d + np.array([0.2, -0.1])
    path = start + np.linspace(0.0, 1.0, 60)[:-1, None] * (x_d - start)
    assert _strictly_increasing(_rewards(task, path, x_d, 0.0, 0.0))


def test_the_clipped_reward_is_flat_where_pure_rl_starts_and_the_tests_say_so():
    """The same check fails on the clipped variant: at WallPolish's start (0.2 m behind the
    reference) every non-pressing point of an approach to the wall costs exactly 2.0."""
    task = make_task("WallPolish", reward="clipped")
    ref = task.reference(0.0)
    x_d = np.array([ref.x1, ref.x2])
    start = _start_point(task, (0.0, 0.0))
    approach = start - np.linspace(0.30, 0.10, 21)[:, None] * np.array([1.0, 0.0])
    values = _rewards(task, approach, x_d, 0.0, ref.f_d)
    assert not _strictly_increasing(values)
    np.testing.assert_allclose(values, -2.0, rtol=0, atol=1e-12)


def test_dense_terms_are_the_closed_forms():
    task = make_task("WallPolish")  # σ_p = σ_s = 1 mm, σ_f = 0.5 N, weights 1 (effort 0.05)
    w = task.config.dense_reward
    assert (w.position_scale, w.surface_scale, w.force_scale, w.effort) == (0.001, 0.001, 0.5, 0.05)
    terms = task.reward_terms(RewardInputs(0.02, 0.003, 14.0, 20.0, 0.4, 0, 10, False))
    assert terms["position"] == pytest.approx(-math.log(21.0), rel=1e-12)  # log(1 + 20 mm / 1 mm)
    assert terms["surface"] == pytest.approx(-math.log(4.0), rel=1e-12)
    assert terms["force"] == pytest.approx(-math.log(13.0), rel=1e-12)  # |14 - 20| / 0.5 = 12
    assert terms["contact"] == pytest.approx(0.7, rel=1e-12)  # 14 of 20 N
    assert terms["effort"] == pytest.approx(-0.02, rel=1e-12)
    assert terms["collision"] == 0.0 and terms["termination"] == 0.0
    over = task.reward_terms(RewardInputs(0.0, 0.0, 35.0, 20.0, 0.0, 0, 10, False))
    assert over["contact"] == pytest.approx(1.0) and over["force"] == pytest.approx(-math.log(31.0))


def test_surface_errors_of_each_task():
    wall, circle, fine = make_task("WallPolish"), make_task("CircleConstraint"), make_task("FineMotion")
    assert wall.surface_error(-0.004) == pytest.approx(0.004) and wall.surface_error(1e-5) == 0.0  # gap, 0 inside
    assert circle.surface_error(-0.01) == pytest.approx(0.01)
    delta = fine.config.growth_offset
    assert fine.surface_error(-delta) == 0.0 and fine.surface_error(0.0) == pytest.approx(delta)  # either side
    assert fine.surface_error(-3 * delta) == pytest.approx(2 * delta)
    assert make_task("FreeMotion").surface_error(None) is None


@pytest.mark.parametrize("name", TASK_NAMES)
def test_a_termination_costs_more_than_any_surviving_horizon(name):
    """W / (1 − γ) with W the worst surviving per-step cost, written out here from the limits."""
    task = make_task(name)
    cfg, w = task.config, task.config.dense_reward
    dist = cfg.max_tracking_error
    worst = w.position * math.log1p(dist / w.position_scale) + 2 * w.effort + w.collision
    if task.surface_error(0.0) is not None:
        worst += w.surface * math.log1p(dist / w.surface_scale)
    if task.contact_desired:
        worst += w.force * math.log1p(cfg.force_limit / w.force_scale) + w.contact
    terms = task.reward_terms(RewardInputs(0.0, 0.0 if task.surface is not None else None, 0.0, 20.0, 0.0, 0, 10,
                                           True))
    assert terms["termination"] == pytest.approx(-worst / (1 - w.discount), rel=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(200):  # any surviving step costs at most W
        e = rng.uniform(0, dist)
        step = RewardInputs(e, rng.uniform(0, e) if task.surface is not None else None,
                            rng.uniform(0, cfg.force_limit), rng.uniform(15, 30), rng.uniform(0, 2),
                            int(rng.integers(0, 11)), 10, False)
        cost = -sum(v for k, v in task.reward_terms(step).items() if k != "contact")
        assert cost <= worst + 1e-9


def test_the_env_computes_the_configured_variant_from_the_true_state():
    """One env step: the reward is the sum of its terms, the variant's keys, and the position term is
    the log kernel of the tracking error in info."""
    for variant, keys in (("dense", {"position", "surface", "force", "contact", "effort", "collision",
                                     "termination"}),
                          ("clipped", {"position", "force", "effort", "collision", "termination"})):
        env = ConstrainedArmEnv("WallPolish", reward=variant)
        env.reset(seed=0)
        _, r, *_, info = env.step(np.zeros(2))
        env.close()
        assert set(info["reward_terms"]) == keys
        assert r == pytest.approx(sum(info["reward_terms"].values()), rel=1e-12)
        if variant == "dense":
            e = float(np.linalg.norm(info["tool_position"] - info["x_d"]))
            assert info["reward_terms"]["position"] == pytest.approx(-log_kernel(e, 0.001), rel=1e-9)


def test_clipped_terms_are_the_closed_forms():
    # distinct weights, so that every weight and sign shows in the numbers
    w = {"position": 1.5, "force": 2.5, "effort": 0.3, "collision": 4.0, "position_scale": 0.01, "force_scale": 2.0,
         "clip": 10.0, "discount": 0.9}
    task = make_task("WallPolish", reward="clipped", clipped_reward=w)
    terms = task.reward_terms(RewardInputs(0.03, None, 14.0, 20.0, 0.4, 3, 10, False))
    assert terms["position"] == pytest.approx(-1.5 * 3.0 / 10.0, rel=1e-12)   # 3 cm = 3 units of 10
    assert terms["force"] == pytest.approx(-2.5 * 3.0 / 10.0, rel=1e-12)      # |14 − 20| / 2 N = 3 units
    assert terms["effort"] == pytest.approx(-0.3 * 0.4, rel=1e-12)
    assert terms["collision"] == pytest.approx(-4.0 * 3 / 10, rel=1e-12)      # 3 of 10 physics steps
    assert terms["termination"] == 0.0
    clipped = task.reward_terms(RewardInputs(5.0, None, 500.0, 20.0, 0.0, 0, 10, True))
    assert clipped["position"] == pytest.approx(-1.5) and clipped["force"] == pytest.approx(-2.5)  # at the clip
    assert clipped["termination"] == pytest.approx(-(1.5 + 2.5 + 0.3 + 4.0) / (1.0 - 0.9), rel=1e-12)


def test_the_contact_bonus_at_its_edges():
    task = make_task("WallPolish")
    w = task.config.dense_reward.contact
    light = task.reward_terms(RewardInputs(0.0, 0.0, 0.5, 2.0, 0.0, 0, 10, False))
    assert light["contact"] == pytest.approx(w * 0.25, rel=1e-12)             # 0.5 of 2 N, below 1 N
    pulling = task.reward_terms(RewardInputs(0.0, 0.0, -3.0, 2.0, 0.0, 0, 10, False))
    assert pulling["contact"] == 0.0                                          # no bonus for a negative force
    assert task.reward_terms(RewardInputs(0.0, 0.0, 1.0, 0.0, 0.0, 0, 10, False))["contact"] == 0.0  # f_d = 0
    small = task.reward_terms(RewardInputs(0.0, 0.0, 0.25, 0.5, 0.0, 3, 10, False))     # f_d below 1 N
    assert small["contact"] == pytest.approx(w * 0.5, rel=1e-12)
    assert small["collision"] == pytest.approx(-task.config.dense_reward.collision * 0.3, rel=1e-12)  # 3 of 10


def test_no_surface_value_means_no_surface_error():
    for name in ("WallPolish", "CircleConstraint", "FineMotion"):
        assert make_task(name).surface_error(None) is None
