"""Controller contracts of the constrained-motion baselines (SPEC §3.4–§3.6).

parra_vega_force, parra_vega_fine and su_stepanenko: ``reset`` clears every integrator and
estimate, each refuses a context without a constraint, bad gains raise naming the gain, and
the gain files hold the SPEC §4.1–§4.3 sets (paper and stable). No rollouts here: the setups
of ``tests/baselines_constrained_helpers.py`` only supply contexts and references.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from baselines_constrained_helpers import DT, LIMITS, circle_setup, fine_setup, wall_setup
from spec_arm import SPEC_ARM

from baselines.base import load_gains, make_controller
from baselines.parra_vega_fine import ParraVegaFine
from baselines.parra_vega_force import ParraVegaForce
from baselines.su_stepanenko import SuStepanenko
from constrained_envs.interfaces import ControllerContext, Measurement

# ---------------------------------------------------------------------------
# reset, needs_constraint, gain validation, configs
# ---------------------------------------------------------------------------


def _controllers() -> list[tuple[object, tuple]]:
    wall = wall_setup()
    return [
        (make_controller("parra_vega_force", "WallPolish", "paper"), wall),
        (make_controller("parra_vega_force", "WallPolish", "paper", estimator="robust"), wall),
        (make_controller("parra_vega_force", "WallPolish", "paper", estimator="vss"), wall),
        (make_controller("parra_vega_fine", "FineMotion"), fine_setup()),
        (make_controller("parra_vega_fine", "FineMotion", stabilizer="baumgarte"), fine_setup()),
        (make_controller("su_stepanenko", "CircleConstraint"), circle_setup()[:1] + circle_setup()[2:]),
    ]


@pytest.mark.parametrize("index", range(6))
def test_reset_clears_every_integrator_and_estimate(index: int) -> None:
    ctrl, (arm, ctx, ref, q0, dq0) = _controllers()[index]

    def rollout() -> np.ndarray:
        rng = np.random.default_rng(3)
        out = []
        for k in range(50):
            t = k * DT
            q = q0 + 0.01 * rng.normal(size=2)
            f = 20.0 + rng.normal()
            out.append(ctrl.torque(Measurement.from_arrays(t, q, rng.normal(size=2) * 0.1,
                                               np.array([-f, 0.0]), f), ref(t)))
        return np.array(out)

    ctrl.reset(ctx)
    first = rollout()
    signals_first = ctrl.signals()
    ctrl.reset(ctx)
    assert ctrl.signals() == {}
    second = rollout()
    np.testing.assert_array_equal(first, second)
    assert ctrl.signals() == signals_first


@pytest.mark.parametrize("name", ["parra_vega_force", "parra_vega_fine", "su_stepanenko"])
def test_needs_constraint(name: str) -> None:
    ctrl = make_controller(name)
    ctx = ControllerContext("FreeMotion", SPEC_ARM, None, DT, LIMITS)
    with pytest.raises(ValueError, match="constraint"):
        ctrl.reset(ctx)


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (ParraVegaForce, {"beta": -1.0}, "beta"),
        (ParraVegaForce, {"gamma1": 0.0}, "gamma1"),
        (ParraVegaForce, {"K_d": [1.0, 2.0, 3.0]}, "K_d"),
        (ParraVegaForce, {"Gamma": [1.0] * 6}, "Gamma"),
        (ParraVegaForce, {"Gamma": -1.0}, "Gamma"),
        (ParraVegaForce, {"delta": math.nan}, "delta"),
        (ParraVegaForce, {"estimator": "newton"}, "estimator"),
        (ParraVegaForce, {"force_feedthrough": "yes"}, "force_feedthrough"),
        (ParraVegaForce, {"Gamma_w": 0.0}, "Gamma_w"),
        (ParraVegaFine, {"K_s": 0.0}, "K_s"),
        (ParraVegaFine, {"stabilizer": "pid"}, "stabilizer"),
        (ParraVegaFine, {"rho": -5.0}, "rho"),
        (ParraVegaFine, {"boundary": 0.0}, "boundary"),
        (SuStepanenko, {"eta": [1.0, 2.0]}, "eta"),
        (SuStepanenko, {"rho0": [1.0, -1.0, 1.0]}, "rho0"),
        (SuStepanenko, {"K_lambda": -0.1}, "K_lambda"),
        (SuStepanenko, {"epsilon": 0.0}, "epsilon"),
        (SuStepanenko, {"Lambda": "ten"}, "Lambda"),
        (SuStepanenko, {"K_lambada": 0.8}, "K_lambada"),
    ],
)
def test_bad_gains_raise_naming_the_gain(cls, kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"{cls.name}.{field} (must be|is not a known field)"):
        make_controller(cls.name, **kwargs)


def test_gain_files_paper_and_stable_sets() -> None:
    paper = load_gains("parra_vega_force", "WallPolish", "paper")
    stable = load_gains("parra_vega_force", "WallPolish")
    assert paper["beta"] == 5.0 and stable["beta"] == 0.05
    assert {k: v for k, v in paper.items() if k != "beta"} == \
        {k: v for k, v in stable.items() if k != "beta"}
    assert (paper["gamma1"], paper["gamma2"], paper["K_d"], paper["alpha"], paper["eta"],
            paper["kappa"], paper["delta"]) == (10.0, 10.0, 10.0, 2.0, 2.0, 2.0, 0.01)
    assert paper["Gamma"][:5] == [12.0] * 5
    fine = load_gains("parra_vega_fine", "FineMotion")
    assert fine["K_s"] == [50.0, 10.0] and fine["alpha"] == 10.0 and fine["boundary"] == 0.01
    assert (fine["a"], fine["b"], fine["gamma"]) == (10.0, 50.0, 10.0)
    assert 10.0 <= fine["rho"] <= 20.0
    su = load_gains("su_stepanenko", "CircleConstraint")
    assert (su["K_d"], su["K_lambda"], su["eta"], su["rho0"], su["epsilon"]) == \
        (5.0, 0.8, [4.5] * 3, [2.0, 1.0, 1.0], 0.05)
    for name in ("parra_vega_force", "parra_vega_fine", "su_stepanenko"):
        make_controller(name)  # the default entry builds
