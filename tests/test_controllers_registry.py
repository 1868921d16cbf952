"""prior="name": the env finds controllers through the entry-point group, never by importing baselines."""

from __future__ import annotations

import subprocess
import sys
from types import SimpleNamespace

import pytest

import baselines
from constrained_envs import controllers
from constrained_envs.env import ConstrainedArmEnv


def test_the_entry_point_group_offers_every_baseline():
    assert set(controllers.providers()) == {"baselines"}
    assert controllers.controller_names() == baselines.controller_names()
    prior = controllers.make_controller("pd", "FreeMotion")
    assert type(prior) is baselines.controller_class("pd")
    assert prior.gains == baselines.make_controller("pd", task="FreeMotion").gains


def test_an_env_without_a_prior_loads_no_controller_package():
    code = ("import sys; from constrained_envs.env import ConstrainedArmEnv; env = ConstrainedArmEnv('FreeMotion'); "
            "env.reset(seed=0); assert 'baselines' not in sys.modules, 'baselines imported'; env.close(); "
            "env = ConstrainedArmEnv('FreeMotion', prior='pd'); assert 'baselines' in sys.modules; "
            "assert type(env.prior).__module__ == 'baselines.classic'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_unknown_names_and_clashing_providers_are_value_errors(monkeypatch):
    with pytest.raises(ValueError, match=r"ConstrainedArmEnv.prior: unknown controller 'nope'; known: \[.*'pd'"):
        ConstrainedArmEnv("FreeMotion", prior="nope")
    with pytest.raises(ValueError, match="must be a controller name or a Controller"):
        ConstrainedArmEnv("FreeMotion", prior=3)
    other = SimpleNamespace(controller_names=lambda: ["pd"], make_controller=lambda name, task: None)
    monkeypatch.setattr(controllers, "providers", lambda: {"baselines": baselines, "other": other})
    with pytest.raises(ValueError, match="'pd' is offered by both 'baselines' and 'other'"):
        controllers.controller_names()
    monkeypatch.setattr(controllers, "providers", lambda: {})
    with pytest.raises(ValueError, match="unknown controller 'pd'; known: \\[\\]"):
        controllers.make_controller("pd", "FreeMotion")


def test_no_installed_provider_says_how_to_install_one(monkeypatch):
    monkeypatch.setattr(controllers.metadata, "entry_points", lambda group: [])
    controllers.providers.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"no controller package is installed .*pip install -e \."):
            controllers.providers()
    finally:
        monkeypatch.undo()
        controllers.providers.cache_clear()
    assert "baselines" in controllers.providers()
