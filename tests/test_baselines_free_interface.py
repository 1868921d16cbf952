"""Free-motion baselines: gains, YAML configs, reset and signals (SPEC §3.1–§3.3, §4.4).

Controllers: ``pd``, ``pd_ff``, ``computed_torque`` (baselines.classic),
``slotine_li`` (baselines.slotine_li), ``parra_vega_free``
(baselines.parra_vega_free). Checks that ``reset`` clears every controller's state,
that the ``configs/baselines/*.yaml`` gains build and track on every task's arm (closed
loop on the numpy model of SPEC §1, harness in ``baselines_free_helpers``), that bad
gains are rejected, that gains are frozen and normalised, and the ``signals()`` names.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from baselines_free_helpers import (
    ERR25,
    FREE_ARM,
    PAYLOAD_EST,
    PAYLOAD_TRUE,
    amax_deg,
    context,
    elbow_up,
    make,
    simulate,
    sinusoid,
)
from pydantic import ValidationError
from spec_arm import SPEC_ARM, spec_arm

from baselines.base import THETA_HAT_KEYS, load_gains

ROOT = Path(__file__).resolve().parents[1]


# --- reset ---------------------------------------------------------------------------------
RESET_CASES = [
    ("pd", dict(gravity_compensation=True)),
    ("pd_ff", {}),
    ("computed_torque", {}),
    ("slotine_li", dict(k=2.0, Phi=0.02)),
    ("slotine_li", dict(space="cartesian")),
    ("parra_vega_free", dict(estimator="enhanced", parametrization="physical")),
    ("parra_vega_free", dict(initial_estimate="zero", parametrization="base")),
]


@pytest.mark.parametrize("name,gains", RESET_CASES)
def test_reset_clears_state(name: str, gains: dict) -> None:
    """Two episodes with one controller instance give identical torques and signals."""
    est = FREE_ARM.with_error(ERR25)
    ctrl = make(name, **gains)
    keep = tuple(ctrl.signals())  # {} before the first call
    assert keep == ()
    r1 = simulate(ctrl, FREE_ARM, est, elbow_up, 0.5, q0=(1.1, 1.0))
    sig1 = ctrl.signals()
    r2 = simulate(ctrl, FREE_ARM, est, elbow_up, 0.5, q0=(1.1, 1.0))
    assert np.array_equal(r1["u"], r2["u"])
    assert ctrl.signals() == sig1
    ctrl.reset(context(est))
    assert ctrl.signals() == {}


# --- configs and default gains on every task arm ----------------------------------------
TASK_ARMS = {
    # SPEC §4.1 / §4.3 arm (vertical), WallPolish 25 % and FineMotion −10 % model error
    "WallPolish": (SPEC_ARM, dict(m1=0.25, m2=0.25, I1=0.25, I2=0.25)),
    "FineMotion": (SPEC_ARM, dict(m1=-0.1, m2=-0.1, I1=-0.1, I2=-0.1)),
    # SPEC §4.2: point masses at the link ends, J = 0
    "CircleConstraint": (spec_arm(l1=1.0, l2=0.8, lc1=1.0, lc2=0.8, m1=0.5, m2=0.5, I1=0.0,
                                   I2=0.0), {}),
    "FreeMotion": (FREE_ARM, ERR25),
    "PayloadTracking": (PAYLOAD_TRUE, None),
}
NAMES = ("pd", "pd_ff", "computed_torque", "slotine_li", "parra_vega_free")


def slow_wave(t: float):
    """A slow joint motion around an elbow-up pose inside every task's workspace."""
    c, s = math.cos(t), math.sin(t)
    return (-0.3 + 0.2 * s, 1.5 + 0.2 * c), (0.2 * c, -0.2 * s), (-0.2 * s, -0.2 * c)


@pytest.mark.parametrize("task", list(TASK_ARMS))
@pytest.mark.parametrize("name", NAMES)
def test_yaml_gains_work_on_every_task(name: str, task: str) -> None:
    """The YAML entry of each task (or `default`) builds and tracks on that task's arm.

    Measured max |Δq| over 2 s (pd / pd_ff / computed_torque / slotine_li / parra_vega_free):
    WallPolish (25 % heavy model) 2.26 / 2.05 / 0.35 / 0.81 / 0.11°; FineMotion (−10 %)
    0.72 / 0.83 / 1.3e-3 / 0.10 / 0.030°; CircleConstraint (exact) 0.020 / 3.4e-5 / 2.5e-4 /
    2.5e-5 / 7.1e-6°; FreeMotion (±25 %; parra_vega_free from zero estimates) 0.033 / 0.028 /
    0.17 / 0.18 / 0.79°; PayloadTracking 0.11 / 0.044 / 0.020 / 7.1e-3 / 2.9e-3°.
    PD-type errors on the heavy vertical arm are the gravity-model error over K_P.
    """
    true, err = TASK_ARMS[task]
    model = PAYLOAD_EST if err is None else true.with_error(err)
    ctrl = make(name, **load_gains(name, task))
    r = simulate(ctrl, true, model, slow_wave, 2.0, task=task)
    assert amax_deg(r["e"]) < (3.0 if name in ("pd", "pd_ff") else 1.5)
    assert np.all(np.isfinite(r["u"]))


def test_yaml_files_only_known_keys() -> None:
    """Every entry of every YAML file is accepted by its controller (unknown key -> ValueError)."""
    import yaml

    for name in NAMES:
        table = yaml.safe_load((ROOT / "configs" / "baselines" / f"{name}.yaml").read_text())
        assert "default" in table
        for task, entry in table.items():
            assert task in {"default", *TASK_ARMS}
            make(name, **load_gains(name, task))
            assert entry


# --- bad input -----------------------------------------------------------------------------
BAD = [
    ("pd", dict(K_P=[1.0, 2.0, 3.0]), "K_P"),
    ("pd", dict(K_D=-1.0), "K_D"),
    ("pd", dict(K_P=0.0), "K_P"),
    ("pd", dict(gravity_compensation="yes"), "gravity_compensation"),
    ("pd", dict(Kp=1.0), "Kp"),
    ("pd_ff", dict(K_D=[[1.0, 0.0], [0.0, 1.0]]), "K_D"),
    ("computed_torque", dict(K_V=float("nan")), "K_V"),
    ("computed_torque", dict(K_D=1.0), "K_D"),
    ("slotine_li", dict(Gamma=[1.0, 2.0]), "Gamma"),
    ("slotine_li", dict(Gamma=-1.0), "Gamma"),
    ("slotine_li", dict(Lambda=[1.0, -1.0]), "Lambda"),
    ("slotine_li", dict(space="task"), "space"),
    ("slotine_li", dict(sliding=1), "sliding"),
    ("slotine_li", dict(Phi=0.0), "Phi"),
    ("slotine_li", dict(k=-1.0), "k"),
    ("parra_vega_free", dict(estimator="vss"), "estimator"),
    ("parra_vega_free", dict(initial_estimate="true"), "initial_estimate"),
    ("parra_vega_free", dict(parametrization="full"), "parametrization"),
    ("parra_vega_free", dict(parametrization="physical", Gamma=[1.0] * 7), "Gamma"),
    ("parra_vega_free", dict(parametrization="base", Gamma=[1.0] * 4), "Gamma"),
    ("parra_vega_free", dict(kappa=[1.0, 2.0]), "kappa"),
    ("parra_vega_free", dict(delta=-0.05), "delta"),
    ("parra_vega_free", dict(gamma=-1.0), "gamma"),
    ("parra_vega_free", dict(alpha=0.0), "alpha"),
    ("parra_vega_free", dict(Lambda=4.0), "Lambda"),
]


@pytest.mark.parametrize("name,gains,field", BAD)
def test_bad_gains_raise(name: str, gains: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        make(name, **gains)


def test_gains_are_frozen_and_normalised() -> None:
    ctrl = make("parra_vega_free", Gamma=[1, 2, 3, 4], alpha=3)
    assert ctrl.gains.Gamma == (1.0, 2.0, 3.0, 4.0) and ctrl.gains.alpha == (3.0, 3.0)
    with pytest.raises(ValidationError, match="frozen"):
        ctrl.gains.alpha = (1.0, 1.0)  # type: ignore[misc]


def test_signals_names() -> None:
    """signals() exposes Δq, the sliding variables and every θ̂ component by THETA_HAT_KEYS."""
    est = FREE_ARM.with_error(ERR25)
    expected = {
        "pd": {"delta_q1", "delta_q2"},
        "slotine_li": {"s1", "s2", *THETA_HAT_KEYS},
        "parra_vega_free": {"S_q1", "S_r2", "S_d1", "int_sat1", "enhanced_active", *THETA_HAT_KEYS,
                            "p_m1", "p_m2", "p_b1", "p_b2"},
    }
    for name, keys in expected.items():
        ctrl = make(name)
        simulate(ctrl, FREE_ARM, est, sinusoid, 0.01)
        sig = ctrl.signals()
        assert keys <= set(sig) and all(isinstance(v, float) for v in sig.values())
