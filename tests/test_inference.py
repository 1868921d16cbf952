"""agents.inference.fast_predict: the same actions as SB3's predict, and everything restored after."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC

import constrained_envs  # noqa: F401  (registers the envs)
from agents.inference import fast_predict


def _model(cls: type) -> tuple[object, list[np.ndarray]]:
    env = gym.make("constrained_envs/WallPolish-v0")
    torch.manual_seed(0)
    model = cls("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [64, 64]})
    space = env.observation_space
    space.seed(3)
    return model, [space.sample() for _ in range(50)]


@pytest.mark.parametrize("cls", [SAC, PPO])
def test_same_actions_bit_for_bit(cls: type) -> None:
    model, observations = _model(cls)
    plain = np.array([model.predict(o, deterministic=True)[0] for o in observations])
    with fast_predict(model):
        fast = np.array([model.predict(o, deterministic=True)[0] for o in observations])
    assert plain.dtype == fast.dtype and np.array_equal(plain, fast)
    assert not np.allclose(plain, plain[0])  # the observations do change the action


def test_mode_and_validation_restored_even_after_an_error() -> None:
    model, observations = _model(SAC)
    model.policy.set_training_mode(True)
    validate = torch.distributions.Distribution._validate_args
    with pytest.raises(KeyboardInterrupt), fast_predict(model):
        assert model.policy.training is False
        assert torch.distributions.Distribution._validate_args is False
        model.policy.actor.train(True)  # a module flipped by hand: only SB3's per-call walk would reset it
        model.predict(observations[0], deterministic=True)
        assert model.policy.actor.training is True  # so the walk was skipped
        model.policy.actor.train(False)
        raise KeyboardInterrupt  # e.g. a user stopping a sweep mid-episode
    assert model.policy.training is True and model.policy.actor.training is True
    assert "set_training_mode" not in vars(model.policy)
    assert torch.distributions.Distribution._validate_args is validate


def test_bad_input() -> None:
    with pytest.raises(TypeError, match="SB3 algorithm"), fast_predict(object()):
        pass
    model, _ = _model(PPO)
    with fast_predict(model), pytest.raises(RuntimeError, match="already active"), fast_predict(model):
        pass
