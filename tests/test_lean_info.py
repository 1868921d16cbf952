"""info="lean": the same trajectory as the full info, only what learners read in each step's info,
and training envs built with it (evaluation envs keep the full info)."""

import gymnasium as gym
import numpy as np
import pytest

import constrained_envs  # noqa: F401  (registers the IDs)
from agents.factory import make_training_env
from constrained_envs.env_options import check_env_kwargs

WALL = "constrained_envs/WallPolish-v0"
#: The end of an episode adds these to the last info (the trace only with record_trace).
EPISODE_END = {"episode_metrics", "scenario"}


def _rollout(info_mode, **kwargs):
    """Observations, rewards, flags and infos of two episodes under one fixed random action sequence."""
    env = gym.make(WALL, info=info_mode, duration=0.2, **kwargs)
    rng = np.random.default_rng(0)
    out = {"obs": [], "rewards": [], "flags": [], "infos": [], "reset_infos": []}
    for seed in (0, 1):
        obs, info = env.reset(seed=seed)
        out["obs"].append(obs)
        out["reset_infos"].append(info)
        done = False
        while not done:
            obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
            done = term or trunc
            for key, value in (("obs", obs), ("rewards", reward), ("flags", (term, trunc)), ("infos", info)):
                out[key].append(value)
    env.close()
    return out


@pytest.mark.parametrize("kwargs", [{}, {"prior": "parra_vega_force", "scenario": "sensor_all",
                                         "record_trace": True}])
def test_lean_info_keeps_the_trajectory_and_what_learners_read(kwargs):
    full, lean = _rollout("full", **kwargs), _rollout("lean", **kwargs)
    np.testing.assert_array_equal(np.array(lean["obs"]), np.array(full["obs"]))
    assert lean["rewards"] == full["rewards"] and lean["flags"] == full["flags"]
    assert [i["scenario"] for i in lean["reset_infos"]] == [i["scenario"] for i in full["reset_infos"]]
    assert all(set(i) == {"scenario"} for i in lean["reset_infos"])
    ends = 0
    for f, li, (term, trunc) in zip(full["infos"], lean["infos"], lean["flags"]):
        end = term or trunc
        extra = EPISODE_END | ({"trace"} if kwargs.get("record_trace") else set())
        assert set(li) == {"termination"} | (extra if end else set())
        assert li["termination"] == f["termination"]
        if end:
            ends += 1
            assert li["episode_metrics"] == f["episode_metrics"] and li["scenario"] == f["scenario"]
            if "trace" in li:
                assert li["trace"].keys() == f["trace"].keys()
                assert all(np.array_equal(li["trace"][k], f["trace"][k], equal_nan=True) for k in li["trace"])
    assert ends == 2
    assert {"q", "force", "reward_terms", "x_d"} <= set(full["infos"][0])  # the full info is the default


def test_info_argument_is_validated():
    with pytest.raises(ValueError, match=r"ConstrainedArmEnv.info.*full.*lean"):
        gym.make(WALL, info="slim")
    with pytest.raises(ValueError, match=r"info"):
        check_env_kwargs("WallPolish", {"info": True})
    check_env_kwargs("WallPolish", {"info": "lean"})


def test_training_envs_are_lean_and_evaluation_twins_full():
    train = make_training_env(WALL, {"duration": 0.05}, n_envs=2)
    assert train.get_attr("lean_info") == [True, True]
    train.reset()
    for _ in range(5):  # one 5-step episode: Monitor and the VecEnv add their keys to the lean info
        _, _, dones, infos = train.step(np.zeros((2, 2)))
    assert dones.all() and {"termination", "episode", "terminal_observation", "episode_metrics"} <= set(infos[0])
    assert "q" not in infos[0]
    twin = make_training_env(WALL, {"duration": 0.05}, eval_env=True, normalize={})
    assert twin.get_attr("lean_info") == [False]
    explicit = make_training_env(WALL, {"duration": 0.05, "info": "full"})  # a config's own choice wins
    assert explicit.get_attr("lean_info") == [False]
    other = make_training_env("Pendulum-v1", {})  # not one of ours: no info argument
    assert other.num_envs == 1
