"""The two reward variants of every task: ``dense`` (the default, for training) and ``clipped``.

Both are negative per-step costs (a pressing task's contact term is the one
bonus) computed by the task from the *true* state of one env step
(:class:`RewardInputs`); each term is in ``info["reward_terms"]`` and they sum
to the reward. Evaluation and every verdict use the episode metrics
(:mod:`constrained_envs.metrics`), never the reward.

**dense** (:class:`DenseReward`): every distance and error enters through the
kernel ``L(e; σ) = log(1 + e / σ)``, which is strictly increasing for every
``e ≥ 0`` and never saturates: halving an error gains ``log 2`` per unit weight
whether it is 20 cm or 2 mm (for ``e ≫ σ``), so a policy far from the goal and
one close to it both see a gradient. Terms (weights ``w``, scales ``σ``)::

    position  −w_p L(|x − x_d|; σ_p)              tool centre to the reference (m)
    surface   −w_s L(d; σ_s)                      d: the task's surface error (m), see below
    force     −w_f L(|f_n − f_d|; σ_f)            pressing tasks (N, env-step mean of the true f_n)
    contact   +w_c min(f_n, f_d) / f_d            pressing tasks: pressing, up to the desired force
    effort    −w_u mean Σ (τ / limit)²
    collision −w_col (collision physics steps) / (physics steps)
    termination  −W / (1 − γ) on an early termination

``d`` is the gap ``max(0, −φ)`` to the surface a pressing task presses on (0
in contact), ``|φ + δ|`` off the growth surface for FineMotion (the tool should
glide ``δ`` in front of the mirror), and absent for the free-motion tasks; φ is
the true surface's unit-gradient value at the tool centre (negative on the
robot's side). ``W`` is the worst per-step cost a surviving episode can have:
every distance at the task's ``max_tracking_error``, the force error at its
``force_limit``, the contact bonus lost, effort 2 (both joints at the limit),
a collision on every physics step. So ending an episode early never pays.

**clipped** (:class:`ClippedReward`, the reward of the earlier releases)::

    −(w_p min(|x − x_d| / σ_p, c) + w_f min(|f_n − f_d| / σ_f, c)) / c − w_u effort − w_col collision

with the termination cost ``−(w_p + w_f + w_u + w_col) / (1 − γ)``. Both
terms clip at ``c`` units (10 cm and 20 N by default): at WallPolish's start,
0.2 m behind the reference, every non-pressing state costs exactly 2.0, so
pure RL sees no gradient there. It is kept for the ablation of the study.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from constrained_envs.schema import StrictModel, real

#: The reward variants a task YAML's ``reward`` may name.
REWARD_VARIANTS = ("dense", "clipped")


class RewardInputs(NamedTuple):
    """What one env step hands the reward (true state; SI units).

    ``tracking_error`` |x − x_d| (m); ``surface_error`` the task's surface error d (m, ``None``
    for a task without one); ``normal_force`` the step-mean normal force and ``f_d`` the desired
    force (N); ``effort`` the step mean of Σ(τ/limit)²; ``collision_steps`` of the step's
    ``substeps`` physics steps; ``terminated`` True on an early termination.
    """

    tracking_error: float
    surface_error: float | None
    normal_force: float
    f_d: float
    effort: float
    collision_steps: int
    substeps: int
    terminated: bool


class DenseReward(StrictModel):
    """Weights and scales of the dense reward (module docstring). Scales in m and N."""

    position: real(0.0, 1000.0)
    position_scale: real(0.0, 10.0, low_open=True, unit="m")
    surface: real(0.0, 1000.0)
    surface_scale: real(0.0, 10.0, low_open=True, unit="m")
    force: real(0.0, 1000.0)
    force_scale: real(0.0, 1e4, low_open=True, unit="N")
    contact: real(0.0, 1000.0)
    effort: real(0.0, 1000.0)
    collision: real(0.0, 1000.0)
    discount: real(0.0, 1.0, high_open=True)


class ClippedReward(StrictModel):
    """Weights and scales of the clipped reward (module docstring).

    ``position_scale`` (m) and ``force_scale`` (N) are the errors that cost
    one unit before the weight; each normalised error is clipped at ``clip``.
    ``discount`` γ ∈ [0, 1) sets the termination penalty.
    """

    position: real(0.0, 1000.0)
    force: real(0.0, 1000.0)
    effort: real(0.0, 1000.0)
    collision: real(0.0, 1000.0)
    position_scale: real(0.0, 10.0, low_open=True, unit="m")
    force_scale: real(0.0, 1e4, low_open=True, unit="N")
    clip: real(0.0, 1000.0, low_open=True)
    discount: real(0.0, 1.0, high_open=True)


def log_kernel(error: float, scale: float) -> float:
    """``log(1 + error / scale)``: 0 at no error, strictly increasing, unbounded (error, scale ≥ 0 / > 0)."""
    return math.log1p(error / scale)


def dense_terms(w: DenseReward, step: RewardInputs, *, contact_desired: bool, worst: float) -> dict[str, float]:
    """The dense reward's terms of one env step (module docstring); ``worst`` is W (:func:`dense_worst`)."""
    terms = {"position": -w.position * log_kernel(step.tracking_error, w.position_scale)}
    if step.surface_error is not None:
        terms["surface"] = -w.surface * log_kernel(step.surface_error, w.surface_scale)
    if contact_desired:
        terms["force"] = -w.force * log_kernel(abs(step.normal_force - step.f_d), w.force_scale)
        terms["contact"] = w.contact * min(max(step.normal_force, 0.0), step.f_d) / step.f_d if step.f_d > 0 else 0.0
    terms["effort"] = -w.effort * step.effort
    terms["collision"] = -w.collision * step.collision_steps / step.substeps
    terms["termination"] = -worst / (1.0 - w.discount) if step.terminated else 0.0
    return terms


def dense_worst(w: DenseReward, *, max_distance: float, force_limit: float, has_surface: bool,
                contact_desired: bool) -> float:
    """W: the largest per-step cost of a surviving step (distances at ``max_distance`` m, the force
    error at ``force_limit`` N, the contact bonus lost, effort 2, a collision on every physics step)."""
    worst = w.position * log_kernel(max_distance, w.position_scale) + 2.0 * w.effort + w.collision
    if has_surface:
        worst += w.surface * log_kernel(max_distance, w.surface_scale)
    if contact_desired:
        worst += w.force * log_kernel(force_limit, w.force_scale) + w.contact
    return worst


def clipped_terms(w: ClippedReward, step: RewardInputs, *, contact_desired: bool) -> dict[str, float]:
    """The clipped reward's terms of one env step (module docstring)."""
    pos = min(step.tracking_error / w.position_scale, w.clip) / w.clip
    terms = {"position": -w.position * pos, "effort": -w.effort * step.effort}
    if contact_desired:
        terms["force"] = -w.force * min(abs(step.normal_force - step.f_d) / w.force_scale, w.clip) / w.clip
    terms["collision"] = -w.collision * step.collision_steps / step.substeps
    worst = w.position + w.force + w.effort + w.collision
    terms["termination"] = -worst / (1.0 - w.discount) if step.terminated else 0.0
    return terms


__all__ = ["REWARD_VARIANTS", "ClippedReward", "DenseReward", "RewardInputs", "clipped_terms", "dense_terms",
           "dense_worst", "log_kernel"]
