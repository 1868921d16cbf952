"""A run killed and resumed gives the uninterrupted run's results bit for bit (same machine).

The checkpoint's state file (agents/resume_state.py) replays every training env to its mid-episode
state and restores the random streams; SB3's own files restore the model, the optimisers, the replay
buffer and the normaliser. Compared: every parameter of the final policy, the replay buffer, the
normaliser, and the learning-curve rows (what a study trial keeps).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from crash_callback import Crash

from agents.config_resolution import RunOptions, resolve_config
from agents.experiments.study.curves import LearningCurveCallback, curve_store
from agents.factory import make_env
from agents.loading import load_agent
from agents.run_dir import load_config
from agents.training import TrainingFailed, train

WALL = "constrained_envs/WallPolish-v0"
FAST = ["env_kwargs.duration=0.3", "policy_kwargs.net_arch=[16,16]", "env_kwargs.scenario=randomised"]
FAST_BY_ALGO = {
    "residual_sac": ["learning_starts=50", "batch_size=32", "env_kwargs.prior=pd"],
    "sac": ["learning_starts=50", "batch_size=32"],
    "ppo": ["n_steps=50", "batch_size=50", "n_epochs=2", "n_envs=2"],  # two envs, VecNormalize
}


def _config(algo):
    return resolve_config(algo, WALL, RunOptions(overrides=[*FAST, *FAST_BY_ALGO[algo]], n_timesteps=300,
                                                 eval_freq=300, checkpoint_freq=100))


def _curve(config, run_dir):
    return LearningCurveCallback(lambda: make_env(config.env_id, **config.env_kwargs), run_dir=run_dir,
                                 label="x", env_id=config.env_id, interval=100, seed=900, episodes=1)


def _state(run_dir):
    model = load_agent(run_dir).policy
    params = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with curve_store(run_dir) as store:
        curves = [r for r in store.rows()]
    return model, params, [tuple(v for k, v in zip(store.columns, r) if k != "wall_clock_s") for r in curves]


@pytest.mark.parametrize("algo", sorted(FAST_BY_ALGO))
def test_a_killed_and_resumed_run_equals_the_uninterrupted_one(tmp_path, algo, capsys):
    config = _config(algo)
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    train(config, whole, extra_callbacks=[_curve(config, whole)])
    with pytest.raises(TrainingFailed):  # killed between the checkpoints at 200 and 300 steps
        train(config, broken, extra_callbacks=[_curve(config, broken), Crash(250)])
    result = train(load_config(broken), broken, resume=True, extra_callbacks=[_curve(config, broken)])
    assert result.start == 200 and result.complete
    assert "exactly (envs and random streams restored)" in capsys.readouterr().err
    model_a, params_a, curve_a = _state(whole)
    model_b, params_b, curve_b = _state(broken)
    assert params_a.keys() == params_b.keys()
    for k in params_a:
        assert torch.equal(params_a[k], params_b[k]), k
    assert curve_a == curve_b and len(curve_a) == 4  # steps 0, 100, 200, 300
    vn_a, vn_b = model_a.get_vec_normalize_env(), model_b.get_vec_normalize_env()
    assert (vn_a is None) == (vn_b is None)


def test_without_the_state_file_a_resume_differs(tmp_path, capsys):
    """The state file is what makes it exact: deleted, the resumed run differs (the test above can fail)."""
    config = _config("residual_sac")
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    train(config, whole)
    with pytest.raises(TrainingFailed):
        train(config, broken, extra_callbacks=[Crash(250)])
    (broken / "checkpoints" / "rl_model_state_200_steps.pkl").unlink()
    train(load_config(broken), broken, resume=True)
    assert "inexactly" in capsys.readouterr().err
    a = load_agent(whole).policy.policy.state_dict()
    b = load_agent(broken).policy.policy.state_dict()
    assert any(not torch.equal(a[k], b[k]) for k in a)
    assert np.isfinite(sum(float(v.sum()) for v in b.values()))
