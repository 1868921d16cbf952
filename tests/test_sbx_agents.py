"""SAC through SBX: the factory picks it, residual starts at the prior, same seed same parameters,
save/load keeps the replay buffer and the random streams, run directories load and evaluate."""

from fractions import Fraction

import jax
import numpy as np
import pytest
import sbx
from stable_baselines3.common.logger import configure

from agents.callbacks import RolloutCheckpointCallback
from agents.config_resolution import RunOptions, resolve_config
from agents.factory import SBX_ALGOS, algo_class, check_hyperparameters, make_env, make_model, make_training_env
from agents.inference import fast_predict
from agents.loading import load_agent, make_eval_env
from agents.residual import init_residual_policy, initial_log_std
from agents.sb3_introspection import update_to_data
from agents.sbx_agents import ResidualSbxSAC, SbxSAC, actor_output_layers, parameter_arrays
from agents.threads import jax_single_threaded
from agents.training import train

WALL = "constrained_envs/WallPolish-v0"
SHORT = {"duration": 0.3}  # 30 env steps per episode
RESIDUAL = {"prior": "pd", "residual_scale": 0.2, **SHORT}
#: A few hundred steps: 2 envs, a rollout of 2 x 4 env steps, then 2 gradient steps (UTD 1/4).
TINY = {"learning_starts": 32, "batch_size": 32, "train_freq": 4, "gradient_steps": 2, "buffer_size": 2000,
        "policy_kwargs": {"net_arch": [16, 16]}}


def _model(algo="sbx_sac", seed=0, env_kwargs=None, **hyper):
    venv = make_training_env(WALL, env_kwargs or (RESIDUAL if algo.startswith("residual") else SHORT), n_envs=2,
                             seed=seed)
    return make_model(algo, venv, {**TINY, **hyper}, seed=seed)


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


# --- the factory -------------------------------------------------------------------------------------
def test_factory_builds_sbx_on_one_jax_thread():
    assert algo_class("sbx_sac") is SbxSAC and algo_class("residual_sbx_sac") is ResidualSbxSAC
    model = _model()
    assert isinstance(model, sbx.SAC) and type(model) is SbxSAC and model.n_envs == 2
    assert jax_single_threaded()  # make_model set XLA_FLAGS before SBX's first JAX op
    with pytest.raises(ValueError, match="learning_rat'"):
        check_hyperparameters("sbx_sac", {"learning_rat": 1e-3})
    with pytest.raises(ValueError, match="activation_fn must be one of"):
        check_hyperparameters("sbx_sac", {"policy_kwargs": {"activation_fn": "swish"}})
    tanh = make_model("sbx_sac", model.get_env(), {**TINY, "policy_kwargs": {"net_arch": [8], "activation_fn": "tanh"}})
    assert tanh.policy.activation_fn is jax.nn.tanh or tanh.policy.activation_fn.__name__ == "tanh"


@pytest.mark.parametrize("algo", sorted(SBX_ALGOS))
def test_configs_state_the_update_to_data_ratio(algo):
    config = resolve_config(algo, WALL)
    assert config.n_envs == 8 and config.hyperparameters["train_freq"] == 8
    assert update_to_data(algo_class(algo), config.hyperparameters, config.n_envs) == Fraction(1, 8)
    assert config.n_timesteps % 64 == 0  # whole rollouts of train_freq * n_envs
    assert {"sbx", "jax", "flax"} <= set(config.versions)
    faster = resolve_config(algo, WALL, RunOptions(overrides=["gradient_steps=32"]))
    assert update_to_data(algo_class(algo), faster.hyperparameters, faster.n_envs) == Fraction(1, 2)
    sb3 = resolve_config("sac", WALL)
    assert update_to_data(algo_class("sac"), sb3.hyperparameters, sb3.n_envs) == 1
    with pytest.raises(ValueError, match="on-policy"):
        update_to_data(algo_class("ppo"), {}, 1)


# --- residual: starts at the prior ---------------------------------------------------------------------
def test_fresh_residual_sbx_agent_acts_exactly_zero_and_reproduces_the_prior():
    config = resolve_config("residual_sbx_sac", WALL, RunOptions(overrides=["env_kwargs.prior=pd"]))
    model = _model("residual_sbx_sac", **{k: v for k, v in config.hyperparameters.items() if k != "policy_kwargs"},
                   policy_kwargs={"net_arch": [16, 16], "log_std_init": -3.0})
    assert isinstance(model, ResidualSbxSAC)
    mean, spread = actor_output_layers(model)
    assert not np.any(mean["kernel"]) and not np.any(mean["bias"]) and not np.any(spread["kernel"])
    assert initial_log_std(model) == -3.0
    hidden = model.policy.actor_state.params["params"]["Dense_0"]["kernel"]
    assert np.count_nonzero(hidden) == hidden.size  # random hidden layers: the zeroed ones get gradients
    space = model.observation_space
    space.seed(0)
    observations = np.array([space.sample() for _ in range(64)])
    np.testing.assert_array_equal(model.predict(observations, deterministic=True)[0], np.zeros((64, 2)))
    # one episode of the residual env: the agent's rewards are the prior's (action 0), step for step
    env, prior_env = make_env(WALL, **RESIDUAL), make_env(WALL, **RESIDUAL)
    obs, _ = env.reset(seed=0)
    prior_env.reset(seed=0)
    done = False
    while not done:
        obs, reward, term, trunc, _ = env.step(model.predict(obs, deterministic=True)[0])
        _, prior_reward, *_ = prior_env.step(np.zeros(2))
        assert reward == prior_reward
        done = term or trunc


def test_residual_sbx_warm_up_samples_the_near_zero_policy():
    residual = _model("residual_sbx_sac", learning_starts=1000, policy_kwargs={"net_arch": [16, 16],
                                                                             "log_std_init": -3.0})
    residual._last_obs = residual.get_env().reset()
    actions = np.array([residual._sample_action(residual.learning_starts, n_envs=2)[0] for _ in range(100)])
    assert np.abs(actions).max() < 0.3 and actions.std() == pytest.approx(np.exp(-3.0), rel=0.3)
    plain = _model("sbx_sac", learning_starts=1000)
    plain._last_obs = residual._last_obs
    uniform = np.array([plain._sample_action(plain.learning_starts, n_envs=2)[0] for _ in range(100)])
    assert np.abs(uniform).max() > 0.8  # SB3's uniform random warm-up
    # the zoo route's callback initialises an SBX model too
    fresh = sbx.SAC("MlpPolicy", plain.get_env(), policy_kwargs={"net_arch": [16, 16]})
    assert np.any(actor_output_layers(fresh)[0]["kernel"])
    init_residual_policy(fresh)
    assert not np.any(actor_output_layers(fresh)[0]["kernel"]) and initial_log_std(fresh) == -3.0


# --- determinism -------------------------------------------------------------------------------------
def test_same_seed_gives_bitwise_identical_parameters():
    runs = []
    for _ in range(2):
        model = _model(seed=3)
        model.learn(192)
        runs.append(parameter_arrays(model))
    assert _same(runs[0], runs[1])
    assert not _same(runs[0], parameter_arrays(_model(seed=3)))  # training moved them
    assert not _same(parameter_arrays(_model(seed=3)), parameter_arrays(_model(seed=4)))  # the seed reaches them


# --- save / load ------------------------------------------------------------------------------------
def test_checkpoint_keeps_replay_buffer_and_random_streams(tmp_path):
    model = _model(seed=5)
    model.learn(160)
    checkpoint = RolloutCheckpointCallback(100, tmp_path)
    checkpoint.init_callback(model)
    files = checkpoint.save(model.num_timesteps)
    loaded = SbxSAC.load(files.model, env=make_training_env(WALL, SHORT, n_envs=2), device="cpu")
    loaded.load_replay_buffer(files.replay_buffer)
    assert loaded.num_timesteps == 160 and loaded.replay_buffer.pos == model.replay_buffer.pos
    for name in ("observations", "actions", "rewards", "next_observations", "dones"):
        np.testing.assert_array_equal(getattr(loaded.replay_buffer, name), getattr(model.replay_buffer, name))
    assert _same(parameter_arrays(loaded), parameter_arrays(model))
    np.testing.assert_array_equal(loaded.key, model.key)
    np.testing.assert_array_equal(loaded.policy.key, model.policy.key)
    # both continue with the same streams: updates (model.key), exploration (policy.key), action space
    obs = model.get_env().reset()
    np.testing.assert_array_equal(loaded.predict(obs)[0], model.predict(obs)[0])
    np.testing.assert_array_equal(loaded.action_space.sample(), model.action_space.sample())
    for m in (model, loaded):
        m.set_logger(configure(None, []))  # train() logs; a loaded model gets its logger from learn()
        np.random.seed(11)  # replay sampling draws from numpy's global generator
        m.train(gradient_steps=2, batch_size=32)
    assert _same(parameter_arrays(loaded), parameter_arrays(model))
    np.testing.assert_array_equal(loaded.key, model.key)
    # SBX's own load re-seeds the update key from `seed`: what SbxSAC puts right
    plain = sbx.SAC.load(files.model, device="cpu")
    assert not np.array_equal(plain.key, loaded.key)


def test_sbx_run_directory_loads_and_evaluates(tmp_path):
    config = resolve_config("residual_sbx_sac", WALL, RunOptions(
        n_timesteps=128, n_envs=2, eval_freq=64, checkpoint_freq=64,
        overrides=["env_kwargs.prior=pd", "env_kwargs.duration=0.3", "learning_starts=32", "batch_size=32",
                   "train_freq=4", "gradient_steps=2", "policy_kwargs.net_arch=[16,16]"]))
    result = train(config, tmp_path / "run")
    assert result.complete and result.num_timesteps == 128
    loaded = load_agent(tmp_path / "run")
    assert type(loaded.policy) is ResidualSbxSAC and loaded.policy.num_timesteps == 128
    env = make_eval_env(loaded)
    assert not env.unwrapped.lean_info  # evaluation keeps the full info
    obs, _ = env.reset(seed=0)
    plain = loaded.policy.predict(obs, deterministic=True)[0]
    with fast_predict(loaded.policy):  # accepted; SBX's predict has no per-call module walk to skip
        fast = loaded.policy.predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(plain, fast)
    _, _, _, _, info = env.step(plain)
    assert "q" in info and "reward_terms" in info
