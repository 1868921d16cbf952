"""Agents: residual env at the prior, factory checks, residual init, configs, save/load, load_agent."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import constrained_envs
from agents.callbacks import ResidualInitCallback
from agents.config_resolution import RunOptions, resolve_config
from agents.factory import ALGOS, algo_class, check_hyperparameters, make_env, make_model, make_training_env
from agents.loading import load_agent
from agents.residual import ResidualSAC, initial_log_std
from agents.run_config import RunConfig, env_name
from agents.run_dir import write_config
from agents.zoo_config import CONFIG_DIR, apply_overrides, parse_override

WALL = "constrained_envs/WallPolish-v0"
SHORT = {"duration": 0.3}  # 30 env steps: keeps every rollout here fast
RESIDUAL = {"prior": "pd", "residual_scale": 0.2, **SHORT}  # pd exists for every task
TINY = {  # a few hundred steps of each algorithm
    "sac": {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}},
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 2, "policy_kwargs": {"net_arch": [16, 16]}},
}
TINY["residual_sac"], TINY["residual_ppo"] = TINY["sac"], TINY["ppo"]
TINY["sbx_sac"] = TINY["residual_sbx_sac"] = TINY["sac"]


def _episode(env, act, seed=0):
    """Return, per-step rewards and observations of one episode with ``act(obs) -> action``."""
    obs, _ = env.reset(seed=seed)
    rewards, observations = [], [obs]
    while True:
        obs, r, term, trunc, info = env.step(act(obs))
        rewards.append(r)
        observations.append(obs)
        if term or trunc:
            return sum(rewards), np.array(rewards), np.array(observations), info


def _env_kwargs(algo):
    return RESIDUAL if algo.startswith("residual") else SHORT


# --- the residual env --------------------------------------------------------------------
def test_zero_residual_equals_the_prior_at_env_level():
    """Action 0 with residual_scale 0.2 == any action with residual_scale 0: the prior alone."""
    rng = np.random.default_rng(0)
    zero = make_env(WALL, **RESIDUAL)
    ret0, r0, obs0, info0 = _episode(zero, lambda o: np.zeros(2))
    only_prior = make_env(WALL, **{**RESIDUAL, "residual_scale": 0.0})
    ret1, r1, obs1, info1 = _episode(only_prior, lambda o: rng.uniform(-1, 1, 2))
    np.testing.assert_array_equal(r0, r1)
    np.testing.assert_array_equal(obs0, obs1)
    assert ret0 == ret1 and info0["episode_metrics"]["return"] == pytest.approx(ret0)
    # the prior actually acts: it differs from the zero-torque pure env
    ret_pure, *_ = _episode(make_env(WALL, **SHORT), lambda o: np.zeros(2))
    assert ret_pure != ret0
    assert obs0.shape[1] == make_env(WALL, **SHORT).observation_space.shape[0] + 2


@pytest.mark.parametrize("env_id", constrained_envs.ENV_IDS)
def test_residual_env_passes_gymnasium_and_sb3_checks(env_id):
    env = make_env(env_id, prior="pd", residual_scale=0.2)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)
    env.close()


def test_make_env_leaves_the_episode_length_to_the_env():
    env = make_env("constrained_envs/FreeMotion-v0", duration=0.05)
    assert env.spec.max_episode_steps is None and env.unwrapped.max_steps == 5
    env = make_env("constrained_envs/FineMotion-v0", duration=3.0)  # longer than the default 2 s
    assert env.spec.max_episode_steps is None and env.unwrapped.max_steps == 300


# --- factory --------------------------------------------------------------------------------
def test_unknown_algorithm_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown algorithm 'td3'.*residual_ppo.*residual_sac"):
        algo_class("td3")


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_unknown_hyperparameter_is_named(algo):
    with pytest.raises(ValueError, match="learning_rat'"):
        check_hyperparameters(algo, {"learning_rat": 1e-3})
    with pytest.raises(ValueError, match="net_arc'"):
        check_hyperparameters(algo, {"policy_kwargs": {"net_arc": [64]}})
    with pytest.raises(ValueError, match="set by the harness"):
        check_hyperparameters(algo, {"seed": 3})
    with pytest.raises(ValueError, match="policy_kwargs must be a mapping"):
        check_hyperparameters(algo, {"policy_kwargs": "dict(net_arch=[64])"})  # zoo would eval this; we never do


def test_sac_only_key_is_rejected_for_ppo_and_vice_versa():
    with pytest.raises(ValueError, match="buffer_size"):
        check_hyperparameters("ppo", {"buffer_size": 1000})
    with pytest.raises(ValueError, match="n_epochs"):
        check_hyperparameters("residual_sac", {"n_epochs": 3})


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_learn_save_load_predict(algo, tmp_path):
    normalize = {"norm_obs": True, "norm_reward": True} if "ppo" in algo else None
    env = make_training_env(WALL, _env_kwargs(algo), normalize=normalize)
    model = make_model(algo, env, TINY[algo], seed=1)
    assert th.get_num_threads() == 1
    model.learn(total_timesteps=192)
    assert model.num_timesteps == 192
    model.save(tmp_path / "m.zip")
    loaded = algo_class(algo).load(tmp_path / "m.zip", device="cpu")
    obs = env.reset()
    action, state = loaded.predict(obs, deterministic=True)
    assert action.shape == (1, 2) and state is None and np.all(np.abs(action) <= 1)
    single, _ = loaded.predict(obs[0], deterministic=True)
    assert single.shape == (2,)
    np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], action, atol=1e-6)
    assert type(loaded) is type(model)
    env.close()


# --- residual initialisation ---------------------------------------------------------------------
@pytest.mark.parametrize("algo", ["residual_sac", "residual_ppo"])
def test_fresh_residual_agent_reproduces_the_prior_return(algo):
    kwargs = {**RESIDUAL, "duration": 0.5}
    prior_return, prior_rewards, *_ = _episode(make_env(WALL, **kwargs), lambda o: np.zeros(2))
    normalize = {"norm_obs": True, "norm_reward": False} if algo == "residual_ppo" else None
    venv = make_training_env(WALL, kwargs, normalize=normalize)
    config = resolve_config(algo, WALL, RunOptions(overrides=["env_kwargs.prior=pd"]))
    model = make_model(algo, venv, config.hyperparameters)
    env = make_env(WALL, **kwargs)
    vn = venv if normalize else None

    def act(obs):
        obs = vn.normalize_obs(obs) if vn is not None else obs
        return model.predict(obs, deterministic=True)[0]

    ret, rewards, *_ = _episode(env, act)
    np.testing.assert_array_equal(rewards, prior_rewards)
    assert ret == pytest.approx(prior_return, rel=1e-12, abs=1e-12)


def test_residual_sac_init_zeroes_the_mean_and_sets_log_std():
    venv = make_training_env(WALL, RESIDUAL)
    model = make_model("residual_sac", venv, {"policy_kwargs": {"net_arch": [16, 16], "log_std_init": -3.0}})
    actor = model.policy.actor
    assert isinstance(model, ResidualSAC)
    assert th.count_nonzero(actor.mu.weight) == 0 and th.count_nonzero(actor.mu.bias) == 0
    assert initial_log_std(model) == pytest.approx(-3.0)
    # the hidden layers keep their random init (so the zeroed layers still get gradients)
    assert th.count_nonzero(actor.latent_pi[0].weight) > 0
    # SAC's entropy weight starts at 0.01 when configured so (SPEC §7)
    cfg = resolve_config("residual_sac", WALL, RunOptions(overrides=["env_kwargs.prior=pd"]))
    model = make_model("residual_sac", venv, cfg.hyperparameters)
    assert th.exp(model.log_ent_coef.detach()).item() == pytest.approx(0.01)


def test_residual_ppo_init():
    venv = make_training_env(WALL, RESIDUAL)
    model = make_model("residual_ppo", venv, {"n_steps": 64, "policy_kwargs": {"log_std_init": -2.0}})
    assert th.count_nonzero(model.policy.action_net.weight) == 0
    assert th.count_nonzero(model.policy.action_net.bias) == 0
    assert initial_log_std(model) == pytest.approx(-2.0)
    plain = make_model("ppo", venv, {"n_steps": 64})
    assert th.count_nonzero(plain.policy.action_net.weight) > 0 and initial_log_std(plain) == 0.0


def test_residual_sac_warm_up_samples_the_near_zero_policy():
    venv = make_training_env(WALL, RESIDUAL)
    hyper = {"learning_starts": 1000, "policy_kwargs": {"net_arch": [16, 16], "log_std_init": -3.0}}
    residual = make_model("residual_sac", venv, hyper)
    residual._last_obs = venv.reset()
    actions = np.array([residual._sample_action(residual.learning_starts)[0][0] for _ in range(200)])
    assert np.abs(actions).max() < 0.3 and actions.std() == pytest.approx(np.exp(-3.0), rel=0.3)
    plain = make_model("sac", venv, {"learning_starts": 1000})
    plain._last_obs = residual._last_obs
    uniform = np.array([plain._sample_action(plain.learning_starts)[0][0] for _ in range(200)])
    assert np.abs(uniform).max() > 0.8  # SB3's uniform random warm-up


def test_residual_init_callback_for_the_zoo_route():
    venv = make_training_env(WALL, RESIDUAL)
    model = SAC("MlpPolicy", venv, learning_starts=100, policy_kwargs={"net_arch": [16, 16]}, device="cpu")
    assert th.count_nonzero(model.policy.actor.mu.weight) > 0
    model.learn(5, callback=ResidualInitCallback())
    assert th.count_nonzero(model.policy.actor.mu.weight) == 0
    assert initial_log_std(model) == pytest.approx(-3.0)
    ppo = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, device="cpu")
    ppo.learn(1, callback=ResidualInitCallback())  # one rollout of 8 steps, then one update
    assert ppo.num_timesteps == 8


# --- configs --------------------------------------------------------------------------------------
@pytest.mark.parametrize("algo", sorted(ALGOS))
@pytest.mark.parametrize("env_id", constrained_envs.ENV_IDS)
def test_every_config_entry_resolves(algo, env_id):
    import baselines

    entry = yaml.safe_load((CONFIG_DIR / f"{algo}.yaml").read_text())[env_id]
    prior = (entry.get("env_kwargs") or {}).get("prior")
    if prior is not None:  # a YAML naming an unknown prior is a broken config, not a test to skip
        assert prior in baselines.controller_names(), f"{algo}.yaml {env_id}: unknown prior {prior!r}"
    cfg = resolve_config(algo, env_id)
    assert cfg.n_timesteps >= entry["n_timesteps"] and cfg.hyperparameters["gamma"] == 0.99
    assert "n_timesteps" not in cfg.hyperparameters and "env_kwargs" not in cfg.hyperparameters
    if algo.startswith("residual"):
        assert cfg.env_kwargs["prior"] and cfg.env_kwargs["residual_scale"] == 0.2
    else:
        assert cfg.env_kwargs == {}
    if "sac" in algo:
        assert cfg.hyperparameters["ent_coef"] == "auto_0.01"
        assert cfg.hyperparameters["policy_kwargs"]["net_arch"] == [64, 64]
    else:  # whole rollouts of n_steps in each of the n_envs envs
        assert cfg.n_timesteps % (cfg.hyperparameters["n_steps"] * cfg.n_envs) == 0


@pytest.mark.parametrize("algo", ["ppo", "residual_ppo"])
def test_ppo_is_vectorised_and_rounds_to_whole_rollouts(algo, tmp_path):
    from agents.training import train

    cfg = resolve_config(algo, WALL, RunOptions(n_timesteps=5000))
    assert cfg.n_envs == 32 and cfg.vec_env == "dummy" and cfg.hyperparameters["batch_size"] == 2048
    assert cfg.n_timesteps == 8192  # 5000 rounded up to rollouts of 128 steps x 32 envs
    small = resolve_config(algo, WALL, RunOptions(
        n_timesteps=40, n_envs=4, checkpoint_freq=32, eval_freq=32,
        overrides=["n_steps=8", "batch_size=16", "n_epochs=1", "env_kwargs.duration=0.3",
                   "policy_kwargs.net_arch=[8]", *(["env_kwargs.prior=pd"] if algo.startswith("residual") else [])]))
    assert small.n_timesteps == 64
    result = train(small, tmp_path / "run")
    assert result.complete and result.num_timesteps == 64  # exactly the recorded total
    assert sorted(p.name for p in (tmp_path / "run" / "checkpoints").glob("*.zip")) == ["rl_model_32_steps.zip"]


def test_config_priors_follow_the_tasks():
    table = yaml.safe_load((CONFIG_DIR / "residual_sac.yaml").read_text())
    assert table["constrained_envs/WallPolish-v0"]["env_kwargs"]["prior"] == "parra_vega_force"
    assert table["constrained_envs/FineMotion-v0"]["env_kwargs"] == {"prior": "parra_vega_fine",
                                                                     "residual_scale": 0.2}
    assert table["default"]["env_kwargs"]["prior"] == "pd"


def test_default_entry_is_used_for_other_envs():
    cfg = resolve_config("sac", "Pendulum-v1", RunOptions(overrides=["n_timesteps=1000"]))
    assert cfg.hyperparameters["ent_coef"] == "auto_0.01" and cfg.n_timesteps == 1000


def test_overrides_are_yaml_never_eval():
    assert parse_override("policy_kwargs.net_arch=[64, 64]") == (["policy_kwargs", "net_arch"], [64, 64])
    assert parse_override("learning_rate=1e-3") == (["learning_rate"], 1e-3)  # PyYAML reads 1e-3 as a string
    assert parse_override("ent_coef=auto_0.01")[1] == "auto_0.01"
    assert parse_override("x=__import__('os').getcwd()")[1] == "__import__('os').getcwd()"
    assert parse_override("normalize={norm_obs: true}")[1] == {"norm_obs": True}
    entry = apply_overrides({"env_kwargs": {"prior": "pd"}}, ["env_kwargs.residual_scale=0.1", "a.b.c=1"])
    assert entry == {"env_kwargs": {"prior": "pd", "residual_scale": 0.1}, "a": {"b": {"c": 1}}}
    for bad in ("no_equals", "=1", "a..b=1", "x=[1, 2"):
        with pytest.raises(ValueError):
            parse_override(bad)
    with pytest.raises(ValueError, match="not a mapping"):
        apply_overrides({"gamma": 0.9}, ["gamma.x=1"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"algo": "a2c"}, "unknown algorithm"),
        ({"env_id": "constrained_envs/Nope-v0"}, "unknown env"),
        ({"overrides": ["learning_rat=0.1"]}, "learning_rat"),
        ({"overrides": ["policy_kwargs.net_arc=[3]"]}, "net_arc"),
        ({"overrides": ["env_kwargs.prior=nope"]}, "unknown prior controller 'nope'"),
        ({"overrides": ["env_kwargs.prior=null"]}, "needs env_kwargs.prior"),
        ({"overrides": ["normalize={norm_ob: true}"]}, "norm_ob"),
        ({"overrides": ["frame_stack=4"]}, "not supported"),
        ({"overrides": ["n_timesteps=-5"]}, "n_timesteps"),
        ({"config": "/nonexistent.yaml"}, "not found"),
        ({"seed": -1}, "seed"),
    ],
)
def test_resolve_config_rejects_bad_input(kwargs, match):
    args = {"algo": "residual_sac", "env_id": WALL, **kwargs}
    with pytest.raises(ValueError, match=match):
        resolve_config(args.pop("algo"), args.pop("env_id"), RunOptions(**args))


def test_ppo_total_is_rounded_to_whole_rollouts():
    cfg = resolve_config("ppo", WALL, RunOptions(n_timesteps=250, overrides=["n_steps=100"], n_envs=2))
    assert cfg.n_timesteps == 400 and cfg.n_envs == 2


def test_env_name():
    assert env_name(WALL) == "WallPolish" and env_name("Pendulum-v1") == "Pendulum"


# --- load_agent errors -----------------------------------------------------------------------------
def test_load_agent_reports_why(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_agent(tmp_path / "missing")
    with pytest.raises(ValueError, match="no config.yaml"):
        load_agent(tmp_path)
    cfg = resolve_config("sac", WALL, RunOptions(n_timesteps=100))
    write_config(tmp_path, cfg)
    with pytest.raises(ValueError, match="no model.zip"):
        load_agent(tmp_path)
    (tmp_path / "model.zip").write_text("not a zip")
    with pytest.raises(ValueError, match="cannot load"):
        load_agent(tmp_path)
    data = cfg.to_dict()
    data["algo"] = "dqn"
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="unknown algorithm"):
        load_agent(tmp_path)
    data = cfg.to_dict()
    data["extra_key"] = 1
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="extra_key"):
        load_agent(tmp_path)


def test_run_config_round_trip(tmp_path):
    cfg = resolve_config("residual_ppo", WALL, RunOptions(overrides=["env_kwargs.prior=pd"], seed=3))
    write_config(tmp_path, cfg)
    assert RunConfig.from_dict(yaml.safe_load((tmp_path / "config.yaml").read_text())) == cfg
    assert cfg.normalize == {"norm_obs": True, "norm_reward": True}
    assert gym.spec(cfg.env_id) is not None


def test_train_command_line_sets_only_what_it_is_given():
    """Every RunOptions field has its option, and an option not given keeps RunOptions' default (one place)."""
    import dataclasses

    from agents.cli.train import DEFAULTS, OPTION_FIELDS, parse_args

    assert set(OPTION_FIELDS.values()) == {f.name for f in dataclasses.fields(RunOptions)}
    args = parse_args(["--algo", "sac", "--env", WALL])
    given = {field: getattr(args, dest) for dest, field in OPTION_FIELDS.items() if getattr(args, dest) is not None}
    assert set(given) == {"overrides"} and DEFAULTS == RunOptions()
    args = parse_args(["--algo", "sac", "--env", WALL, "--torch-threads", "2", "--eval-episodes", "3"])
    assert (args.torch_threads, args.eval_episodes) == (2, 3)
