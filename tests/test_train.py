"""scripts/train.py end to end: run directory contents, resume to the exact total, bad input, zoo route."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from crash_callback import Crash

from agents.callbacks import list_checkpoints
from agents.config_resolution import RunOptions, resolve_config
from agents.factory import make_env
from agents.loading import load_agent, make_eval_env
from agents.training import TrainingFailed
from agents.training import train as train_run

REPO = Path(__file__).resolve().parents[1]
WALL = "constrained_envs/WallPolish-v0"
_spec = importlib.util.spec_from_file_location("train_script", REPO / "scripts" / "train.py")
train = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(train)

FAST = ["--eval-freq", "100", "--checkpoint-freq", "100", "--no-progress-bar",
        "--set", "env_kwargs.duration=0.3", "--set", "policy_kwargs.net_arch=[16,16]"]
SAC_FAST = ["--set", "learning_starts=50", "--set", "batch_size=32"]
PPO_FAST = ["--set", "n_envs=1", "--set", "n_steps=100", "--set", "batch_size=50", "--set", "n_epochs=2"]


def _run(tmp_path, algo, *extra, timesteps=300, name="run"):
    run_dir = tmp_path / name
    argv = ["--algo", algo, "--env", WALL, "--timesteps", str(timesteps), "--run-dir", str(run_dir), *FAST]
    fast = SAC_FAST if "sac" in algo else PPO_FAST
    return train.main([*argv, *fast, *extra]), run_dir


def _evaluations(run_dir):
    with np.load(run_dir / "eval" / "evaluations.npz") as d:
        return d["timesteps"].tolist(), d["results"], d["ep_lengths"]


def _prior_return(loaded):
    """Return of one episode of the agent's env with action 0 (the prior alone)."""
    env = make_eval_env(loaded)
    env.reset(seed=0)
    ret, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(np.zeros(2))
        ret, done = ret + r, term or trunc
    return ret


def test_sac_run_directory(tmp_path):
    rc, run_dir = _run(tmp_path, "sac", "--seed", "4")
    assert rc == 0
    for name in ("config.yaml", "command.txt", "model.zip", "summary.yaml", "checkpoints/rl_model_100_steps.zip",
                 "checkpoints/rl_model_200_steps.zip", "checkpoints/rl_model_replay_buffer_200_steps.pkl",
                 "checkpoints/rl_model_state_100_steps.pkl", "checkpoints/rl_model_state_200_steps.pkl"):
        assert (run_dir / name).is_file(), name
    # the newest two checkpoints keep their replay buffers (a torn newest one falls back); no temporaries
    buffers = sorted(p.name for p in (run_dir / "checkpoints").glob("*replay_buffer*"))
    assert buffers == ["rl_model_replay_buffer_100_steps.pkl", "rl_model_replay_buffer_200_steps.pkl"]
    assert not list(run_dir.rglob(".*.tmp*"))
    assert not (run_dir / "vecnormalize.npz").exists()  # sac.yaml: normalize false
    assert list((run_dir / "tensorboard").glob("sac_1/events.out.tfevents.*"))
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert cfg["algo"] == "sac" and cfg["env_id"] == WALL and cfg["seed"] == 4 and cfg["n_timesteps"] == 300
    assert cfg["env_kwargs"] == {"duration": 0.3}
    hp = cfg["hyperparameters"]
    assert hp["ent_coef"] == "auto_0.01" and hp["policy_kwargs"] == {"net_arch": [16, 16]}
    assert hp["learning_starts"] == 50 and hp["gamma"] == 0.99 and "n_timesteps" not in hp
    assert cfg["config_file"].endswith("configs/agents/sac.yaml")
    assert "--seed 4" in (run_dir / "command.txt").read_text()
    steps, results, lengths = _evaluations(run_dir)
    assert steps == [0, 100, 200, 300]
    assert np.all(np.isfinite(results)) and np.all(results < 0)  # every reward term is a cost
    assert np.all((lengths >= 1) & (lengths <= 30))
    summary = yaml.safe_load((run_dir / "summary.yaml").read_text())
    assert summary["num_timesteps"] == 300 and summary["segments"][0]["steps_per_second"] > 0
    loaded = load_agent(run_dir)
    assert loaded.algo == "sac" and loaded.seed == 4 and loaded.vecnormalize is None
    assert loaded.policy.num_timesteps == 300 and loaded.env_kwargs == {"duration": 0.3}


def test_residual_ppo_run_with_vecnormalize_and_eval_env(tmp_path):
    rc, run_dir = _run(tmp_path, "residual_ppo", "--set", "env_kwargs.prior=pd", timesteps=250)
    assert rc == 0
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert cfg["n_timesteps"] == 300  # rounded up to whole rollouts of n_steps = 100
    assert cfg["normalize"] == {"norm_obs": True, "norm_reward": True}
    assert cfg["env_kwargs"] == {"prior": "pd", "residual_scale": 0.2, "duration": 0.3}
    assert cfg["hyperparameters"]["policy_kwargs"]["log_std_init"] == -2.0
    assert (run_dir / "vecnormalize.npz").is_file() and not list(run_dir.rglob("*vecnormalize*.pkl"))
    assert (run_dir / "checkpoints" / "rl_model_vecnormalize_100_steps.npz").is_file()
    assert not list((run_dir / "checkpoints").glob("*replay_buffer*"))
    steps, results, _ = _evaluations(run_dir)
    assert steps[0] == 0 and steps[-1] == 300

    loaded = load_agent(run_dir)
    vn = loaded.vecnormalize
    assert loaded.algo == "residual_ppo" and loaded.env_kwargs["prior"] == "pd"
    assert vn.norm_reward and vn.norm_obs and vn.obs_rms_count > 300 and not vn.obs_rms_mean.flags.writeable
    env = make_eval_env(loaded)
    raw = make_env(loaded.env_id, **loaded.env_kwargs)
    obs, _ = env.reset(seed=0)
    raw_obs, _ = raw.reset(seed=0)
    expected = np.clip((raw_obs - vn.obs_rms_mean) / np.sqrt(vn.obs_rms_var + vn.epsilon), -vn.clip_obs, vn.clip_obs)
    np.testing.assert_allclose(obs, expected, rtol=1e-5, atol=1e-6)
    assert not np.allclose(obs, raw_obs)
    action, _ = loaded.policy.predict(obs, deterministic=True)
    obs2, reward, *_ = env.step(action)
    raw_obs2, raw_reward, *_ = raw.step(action)
    assert obs2.shape == (21,) and reward == raw_reward  # rewards are the env's own
    np.testing.assert_allclose(obs2, vn.normalize_obs(raw_obs2), rtol=1e-6)
    assert env.vecnormalize is vn  # frozen statistics, shared
    # the step-0 evaluation is the prior's return (residual starts at the prior)
    assert results[0][0] == pytest.approx(_prior_return(loaded), abs=1e-6)  # Monitor rounds to 6 decimals
    longer = make_eval_env(loaded, duration=0.5)
    assert longer.unwrapped.max_steps == 50 and longer.spec.max_episode_steps is None




def crash_run(tmp_path, algo, *extra, timesteps=300, crash_at=150, name="run"):
    """Train like :func:`_run` through the library, crashing at ``crash_at`` env steps; returns the run dir."""
    fast = SAC_FAST if "sac" in algo else PPO_FAST
    overrides = [a for a in [*FAST, *fast, *extra] if "=" in a]
    config = resolve_config(algo, WALL, RunOptions(overrides=overrides, n_timesteps=timesteps, eval_freq=100,
                                                   checkpoint_freq=100))
    run_dir = tmp_path / name
    with pytest.raises(TrainingFailed, match="simulated crash"):
        train_run(config, run_dir, extra_callbacks=[Crash(crash_at)], command=["test"])
    return run_dir


@pytest.mark.parametrize("algo", ["residual_sac", "ppo"])
def test_resume_continues_to_exactly_the_total(tmp_path, algo):
    extra = ["--set", "env_kwargs.prior=pd"] if algo == "residual_sac" else []
    run_dir = crash_run(tmp_path, algo, *extra)  # crashed after the 100-step checkpoint
    assert not (run_dir / "model.zip").exists()
    assert [c.steps for c in list_checkpoints(run_dir / "checkpoints")] == [100]
    rc = train.main(["--algo", algo, "--env", WALL, "--run-dir", str(run_dir), "--resume", "--no-progress-bar"])
    assert rc == 0
    loaded = load_agent(run_dir)
    assert loaded.policy.num_timesteps == 300
    summary = yaml.safe_load((run_dir / "summary.yaml").read_text())
    assert [(s["start"], s["end"]) for s in summary["segments"]] == [(100, 300)]
    steps, *_ = _evaluations(run_dir)
    assert steps == [0, 100, 200, 300]  # kept up to the checkpoint, then continued; no duplicates
    assert len((run_dir / "command.txt").read_text().splitlines()) == 2
    # the same run uninterrupted: same schedule, same total
    rc, whole = _run(tmp_path, algo, *extra, name="whole")
    assert rc == 0 and _evaluations(whole)[0] == steps and load_agent(whole).policy.num_timesteps == 300
    # a finished run: --resume has nothing to do
    rc = train.main(["--algo", algo, "--env", WALL, "--run-dir", str(run_dir), "--resume"])
    assert rc == 0 and load_agent(run_dir).policy.num_timesteps == 300


def test_resume_without_checkpoint_fails_and_writes_nothing(tmp_path, capsys):
    missing = tmp_path / "nothing"
    rc = train.main(["--algo", "sac", "--env", WALL, "--run-dir", str(missing), "--resume"])
    assert rc == 2 and "nothing to resume" in capsys.readouterr().err
    assert not missing.exists()
    rc, run_dir = _run(tmp_path, "sac", "--checkpoint-freq", "1000", timesteps=100)
    assert rc == 0
    (run_dir / "model.zip").unlink()
    before = sorted(p.name for p in run_dir.rglob("*"))
    rc = train.main(["--algo", "sac", "--env", WALL, "--run-dir", str(run_dir), "--resume"])
    assert rc == 2 and "no checkpoint" in capsys.readouterr().err
    assert sorted(p.name for p in run_dir.rglob("*")) == before
    rc = train.main(["--algo", "sac", "--env", WALL, "--run-dir", str(run_dir), "--resume", "--set", "gamma=0.9"])
    assert rc == 2 and "not allowed" in capsys.readouterr().err
    rc = train.main(["--algo", "ppo", "--env", WALL, "--run-dir", str(run_dir), "--resume"])
    assert rc == 2 and "does not match" in capsys.readouterr().err


def test_existing_run_dir_needs_resume_or_overwrite(tmp_path, capsys):
    rc, run_dir = _run(tmp_path, "sac", timesteps=100)
    assert rc == 0
    config_before = (run_dir / "config.yaml").read_text()
    rc, _ = _run(tmp_path, "sac", timesteps=100)
    assert rc == 2 and "--resume" in capsys.readouterr().err
    assert (run_dir / "config.yaml").read_text() == config_before
    rc, _ = _run(tmp_path, "sac", "--overwrite", "--seed", "1", timesteps=100)
    assert rc == 0 and yaml.safe_load((run_dir / "config.yaml").read_text())["seed"] == 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "td3", "--env", WALL], "unknown algorithm 'td3'"),
        (["--algo", "sac", "--env", "constrained_envs/Nope-v0"], "unknown env"),
        (["--algo", "residual_sac", "--env", WALL, "--set", "env_kwargs.prior=nope"], "unknown prior controller"),
        (["--algo", "sac", "--env", WALL, "--set", "learning_rat=0.1"], "learning_rat"),
        (["--algo", "sac", "--env", WALL, "--set", "policy_kwargs.net_arc=[8]"], "net_arc"),
        (["--algo", "sac", "--env", WALL, "--set", "env_kwargs.bogus_field=1"], "bogus_field"),
        (["--algo", "sac", "--env", WALL, "--set", "ent_coef=lots"], "ent_coef"),
        (["--algo", "sac", "--env", WALL, "--set", "oops"], "key=value"),
        (["--algo", "sac", "--env", WALL, "--config", "/nonexistent.yaml"], "not found"),
    ],
)
def test_bad_input_exits_non_zero_and_leaves_nothing(tmp_path, capsys, argv, message):
    run_dir = tmp_path / "run"
    rc = train.main([*argv, "--timesteps", "100", "--run-dir", str(run_dir), "--no-progress-bar"])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and err.startswith("error:")
    assert not run_dir.exists() and not list(tmp_path.iterdir())


def test_command_line_subprocess(tmp_path):
    """The real CLI from another working directory: exit code and stderr."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    script = str(REPO / "scripts" / "train.py")
    bad = subprocess.run([sys.executable, script, "--algo", "nope", "--env", WALL, "--run-dir", str(tmp_path / "r")],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert bad.returncode == 2 and "unknown algorithm 'nope'" in bad.stderr and not (tmp_path / "r").exists()
    ok = subprocess.run([sys.executable, script, "--algo", "residual_sac", "--env", WALL, "--timesteps", "60",
                         "--set", "env_kwargs.prior=pd", *FAST, *SAC_FAST],
                        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert ok.returncode == 0, ok.stderr
    run_dir = tmp_path / "runs" / "residual_sac" / "WallPolish_0"  # the default layout, relative to the cwd
    assert (run_dir / "model.zip").is_file() and "env steps/s" in ok.stdout
    assert load_agent(run_dir).policy.num_timesteps == 60
    steps, results, _ = _evaluations(run_dir)
    assert steps == [0, 60] and results[0][0] == pytest.approx(_prior_return(load_agent(run_dir)), abs=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize(("conf", "extra"), [
    ("sac.yaml", []),
    ("sbx_sac.yaml", []),  # plain zoo runs it with SB3's SAC: every key is one of both
    ("residual_sac.yaml", ["--env-kwargs", "prior:'pd'", "residual_scale:0.2",
                           "-params", "learning_starts:0", "callback:'agents.callbacks.ResidualInitCallback'"]),
])
def test_rl_zoo3_trains_on_our_config(tmp_path, conf, extra):
    """python -m rl_zoo3.train with our zoo-format configs and env ID (a few hundred steps)."""
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "sac", "--env", WALL, "--gym-packages",
           "constrained_envs", "--conf-file", str(REPO / "configs" / "agents" / conf), "-n", "300", "--seed", "0",
           "--log-folder", str(tmp_path), "--eval-freq", "-1", *extra]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=600,
                         env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Using 'default' hyperparameters" not in out.stdout  # the env ID's own entry was found
    zips = list(tmp_path.glob("sac/constrained_envs-WallPolish-v0_*/constrained_envs-WallPolish-v0.zip"))
    assert len(zips) == 1
    from stable_baselines3 import SAC

    model = SAC.load(zips[0], device="cpu")
    rollout = 64 if conf == "sbx_sac.yaml" else 1  # 8 envs x train_freq 8
    assert model.num_timesteps == -(-300 // rollout) * rollout and model.ent_coef == "auto_0.01"
    assert model.policy.actor.latent_pi[0].out_features == 64
    if conf.startswith("residual"):  # ResidualInitCallback ran: log-std bias -3 (300 Adam steps move it < 0.1)
        assert (model.policy.actor.log_std.bias < -2.8).all()
        assert model.observation_space.shape == (21,)  # the prior's torque is observed
