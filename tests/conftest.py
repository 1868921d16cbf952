"""Fixtures shared by several test modules."""

from __future__ import annotations

import pytest

from constrained_envs.sim import ArmSimulation


@pytest.fixture
def sims():
    """A factory of ArmSimulation instances (test_sim_*.py); each one made is closed at teardown."""
    made = []

    def make(*args, **kwargs):
        sim = ArmSimulation(*args, **kwargs)
        made.append(sim)
        return sim

    yield make
    for sim in made:
        sim.close()
