"""Atomic checkpoints, resume from the newest intact one, agents.training.train, statistics without pickle."""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from crash_callback import Crash
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from agents.callbacks import list_checkpoints
from agents.config_resolution import RunOptions, resolve_config
from agents.factory import make_env
from agents.loading import load_agent
from agents.normalization import (
    NormalizationStats,
    convert_trusted_pickle,
    load_normalization,
    save_normalization,
)
from agents.run_dir import load_config
from agents.training import TrainingFailed, train

ROOT = Path(__file__).resolve().parents[1]
WALL = "constrained_envs/WallPolish-v0"
FAST = ["env_kwargs.duration=0.3", "policy_kwargs.net_arch=[16,16]"]
SAC_FAST = ["learning_starts=50", "batch_size=32"]
PPO_FAST = ["n_envs=1", "n_steps=100", "batch_size=50", "n_epochs=2"]  # one env: rollouts of 100 steps




class _Stop(Crash):
    def _on_step(self) -> bool:
        return self.model.num_timesteps < self.at


def _config(algo, *extra, timesteps=300):
    fast = SAC_FAST if "sac" in algo else PPO_FAST
    return resolve_config(algo, WALL, RunOptions(overrides=[*FAST, *fast, *extra], n_timesteps=timesteps,
                                                 eval_freq=100, checkpoint_freq=100))


def _crashed(tmp_path, algo, *extra, crash_at=250, name="run"):
    """A run killed at ``crash_at`` env steps (checkpoints at 100 and 200)."""
    run_dir = tmp_path / name
    with pytest.raises(TrainingFailed):
        train(_config(algo, *extra), run_dir, extra_callbacks=[Crash(crash_at)])
    return run_dir


def _evaluation_steps(run_dir):
    with np.load(run_dir / "eval" / "evaluations.npz") as d:
        return d["timesteps"].tolist()


@pytest.fixture(scope="module")
def crashed_ppo(tmp_path_factory):
    """residual_ppo with VecNormalize, crashed at 250 steps: checkpoints 100 and 200 (model + normaliser)."""
    return _crashed(tmp_path_factory.mktemp("ppo"), "residual_ppo", "env_kwargs.prior=pd")


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


@pytest.mark.parametrize("damage", ["truncated zip", "garbage zip", "truncated normaliser", "missing normaliser"])
def test_a_damaged_newest_checkpoint_resumes_from_the_previous_one(crashed_ppo, tmp_path, capsys, damage):
    run_dir = tmp_path / "run"
    shutil.copytree(crashed_ppo, run_dir)
    newest = list_checkpoints(run_dir / "checkpoints")[0]
    assert newest.steps == 200 and newest.vecnormalize.is_file()
    if damage == "truncated zip":
        _truncate(newest.model)
    elif damage == "garbage zip":
        newest.model.write_bytes(b"PK\x03\x04" + os.urandom(1000))
    elif damage == "truncated normaliser":
        _truncate(newest.vecnormalize)
    else:
        newest.vecnormalize.unlink()
    result = train(load_config(run_dir), run_dir, resume=True)
    err = capsys.readouterr().err
    assert result.resumed_from == run_dir / "checkpoints" / "rl_model_100_steps.zip" and result.start == 100
    assert result.complete and result.num_timesteps == 300 and len(result.skipped_checkpoints) == 1
    assert "skipped damaged checkpoint rl_model_200_steps.zip" in err
    assert "from checkpoints/rl_model_100_steps.zip at 100 of 300 steps" in err
    assert load_agent(run_dir).policy.num_timesteps == 300
    assert _evaluation_steps(run_dir) == [0, 100, 200, 300]  # the same schedule as an uninterrupted run


def test_the_old_code_failure_a_truncated_newest_zip_fails_with_every_reason_when_nothing_is_intact(
        crashed_ppo, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(crashed_ppo, run_dir)
    for c in list_checkpoints(run_dir / "checkpoints"):
        _truncate(c.model)
    before = sorted(p.name for p in run_dir.rglob("*"))
    with pytest.raises(ValueError, match="no intact checkpoint.*rl_model_200_steps.zip.*rl_model_100_steps.zip"):
        train(load_config(run_dir), run_dir, resume=True)
    assert sorted(p.name for p in run_dir.rglob("*")) == before


def test_sac_killed_while_writing_a_checkpoint_resumes_from_the_last_complete_one(tmp_path, capsys):
    run_dir = _crashed(tmp_path, "residual_sac", "env_kwargs.prior=pd")
    ckpt = run_dir / "checkpoints"
    assert sorted(p.name for p in ckpt.glob("*replay_buffer*")) == ["rl_model_replay_buffer_100_steps.pkl",
                                                                   "rl_model_replay_buffer_200_steps.pkl"]
    # what a kill during the next checkpoint leaves: a buffer renamed in place, a truncated temporary zip
    buffer = (ckpt / "rl_model_replay_buffer_200_steps.pkl").read_bytes()
    (ckpt / "rl_model_replay_buffer_300_steps.pkl").write_bytes(buffer)
    (ckpt / ".rl_model_300_steps.zip.99999.tmp").write_bytes((ckpt / "rl_model_200_steps.zip").read_bytes()[:500])
    rc = _cli(["--algo", "residual_sac", "--env", WALL, "--run-dir", str(run_dir), "--resume", "--no-progress-bar"])
    assert rc == 0
    assert "from checkpoints/rl_model_200_steps.zip at 200 of 300" in capsys.readouterr().err
    assert load_agent(run_dir).policy.num_timesteps == 300
    assert not list(ckpt.glob(".*.tmp")) and [p.name for p in ckpt.glob("*replay_buffer*")] == [
        "rl_model_replay_buffer_200_steps.pkl"]


def test_a_torn_newest_sac_checkpoint_resumes_from_the_previous_one(tmp_path, capsys):
    """The previous checkpoint keeps its replay buffer until a newer one is complete (issue 20 item 5)."""
    run_dir = _crashed(tmp_path, "residual_sac", "env_kwargs.prior=pd")
    _truncate(run_dir / "checkpoints" / "rl_model_replay_buffer_200_steps.pkl")
    rc = _cli(["--algo", "residual_sac", "--env", WALL, "--run-dir", str(run_dir), "--resume", "--no-progress-bar"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "skipped damaged checkpoint rl_model_200_steps.zip (replay buffer does not load" in err
    assert "from checkpoints/rl_model_100_steps.zip at 100 of 300 steps, exactly" in err
    assert load_agent(run_dir).policy.num_timesteps == 300


def test_sac_without_any_intact_checkpoint_names_why(tmp_path, capsys):
    run_dir = _crashed(tmp_path, "residual_sac", "env_kwargs.prior=pd")
    for steps in (100, 200):
        _truncate(run_dir / "checkpoints" / f"rl_model_replay_buffer_{steps}_steps.pkl")
    rc = _cli(["--algo", "residual_sac", "--env", WALL, "--run-dir", str(run_dir), "--resume", "--no-progress-bar"])
    err = capsys.readouterr().err
    assert rc == 2 and "no intact checkpoint" in err and err.count("replay buffer does not load") == 2


def _cli(argv):
    from agents.cli.train import main

    return main(argv)


def test_train_library_fresh_complete_early_stop_and_config_mismatch(tmp_path):
    config = _config("ppo", timesteps=200)
    run_dir = tmp_path / "run"
    stopped = train(config, run_dir, extra_callbacks=[_Stop(150)])  # a callback ends training early
    assert not stopped.complete and stopped.num_timesteps < 200 and stopped.resumed_from is None
    assert not (run_dir / "model.zip").exists() and (run_dir / "config.yaml").is_file()
    assert not (run_dir / "command.txt").exists()  # the command is the caller's: none given
    with pytest.raises(FileExistsError):
        train(config, run_dir)
    other = _config("ppo", "gamma=0.9", timesteps=200)
    with pytest.raises(ValueError, match=r"differs from .*config.yaml in \['hyperparameters', 'overrides'\]"):
        train(other, run_dir, resume=True)
    done = train(config, run_dir, resume=True, command=["again"])
    assert done.complete and done.num_timesteps == 200 and done.start == 100 and done.seconds > 0
    assert (run_dir / "command.txt").read_text() == "again\n"
    again = train(config, run_dir, resume=True)
    assert again.already_complete and again.seconds == 0 and again.num_timesteps == 200
    summary = yaml.safe_load((run_dir / "summary.yaml").read_text())
    assert summary["num_timesteps"] == 200 and [s["end"] for s in summary["segments"]][-1] == 200
    with pytest.raises(ValueError, match="nothing to resume"):
        train(config, tmp_path / "absent", resume=True)


# --- normalisation statistics without pickle --------------------------------------------------
def _vec_normalize(steps=200):
    venv = VecNormalize(DummyVecEnv([lambda: make_env(WALL, duration=0.3)]), gamma=0.95, clip_obs=5.0)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps):
        venv.step(rng.uniform(-1, 1, (1, 2)))
    return venv


def test_statistics_round_trip_exactly_and_normalise_as_vecnormalize(tmp_path):
    venv = _vec_normalize()
    stats = NormalizationStats.from_vec_normalize(venv)
    path = save_normalization(stats, tmp_path / "vn.npz")
    back = load_normalization(path)
    for name in ("obs_rms_mean", "obs_rms_var", "ret_rms_mean", "ret_rms_var"):
        np.testing.assert_array_equal(getattr(back, name), getattr(stats, name))
    assert (back.obs_rms_count, back.gamma, back.clip_obs, back.norm_reward) == (venv.obs_rms.count, 0.95, 5.0, True)
    obs = np.random.default_rng(1).normal(0, 3, (50, *stats.obs_rms_mean.shape))
    np.testing.assert_array_equal(back.normalize_obs(obs), venv.normalize_obs(obs))  # bit for bit
    rewrapped = back.wrap(DummyVecEnv([lambda: make_env(WALL, duration=0.3)]))
    np.testing.assert_array_equal(rewrapped.normalize_obs(obs), venv.normalize_obs(obs))
    np.testing.assert_array_equal(rewrapped.normalize_reward(np.ones(3)), venv.normalize_reward(np.ones(3)))
    assert rewrapped.training and rewrapped.ret_rms.count == venv.ret_rms.count
    pkl = tmp_path / "vn.pkl"
    venv.save(str(pkl))
    converted = load_normalization(convert_trusted_pickle(pkl, tmp_path / "converted.npz"))
    np.testing.assert_array_equal(converted.obs_rms_var, stats.obs_rms_var)
    venv.close()
    rewrapped.close()


class _Evil:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.parametrize("crafted", ["pickle", "object array", "missing field", "wrong dtype"])
def test_crafted_statistics_in_a_run_directory_are_refused_and_never_executed(crashed_ppo, tmp_path, crafted):
    run_dir = tmp_path / "runs" / "residual_ppo" / "WallPolish_0"
    shutil.copytree(crashed_ppo, run_dir)
    train(load_config(run_dir), run_dir, resume=True)
    marker = tmp_path / "EXECUTED"
    npz = run_dir / "vecnormalize.npz"
    fields = dict(np.load(npz))
    if crafted == "pickle":
        npz.unlink()
        (run_dir / "vecnormalize.pkl").write_bytes(pickle.dumps(_Evil(marker)))
        message = "vecnormalize.pkl is a pickle and is not loaded"
    elif crafted == "object array":
        np.savez(npz, **{**fields, "obs_rms_mean": np.array([_Evil(marker)], dtype=object)})
        message = "Object arrays cannot be loaded"
    elif crafted == "missing field":
        np.savez(npz, **{k: v for k, v in fields.items() if k != "epsilon"})
        message = "holds fields"
    else:
        np.savez(npz, **{**fields, "norm_obs": np.array("yes")})
        message = "field 'norm_obs' has dtype <U3, expected bool"
    with pytest.raises(ValueError, match=message):
        load_agent(run_dir)
    assert not marker.exists()
    if crafted == "pickle":  # the command line refuses it too (exit 2), and runs nothing
        proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "evaluate.py"), "--policies", str(run_dir),
                               "--tasks", "WallPolish", "--out", str(tmp_path / "out"), "--no-progress", "--no-plots"],
                              capture_output=True, text=True, timeout=120, cwd=ROOT)
        assert proc.returncode == 2 and "is not loaded" in proc.stderr and not marker.exists()
