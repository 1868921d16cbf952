# SAC (pure RL: the policy outputs the whole torque) -- rl-baselines3-zoo format.
#
# Keyed by env ID with a `default` entry. Like zoo 2.9.2 (exp_manager.py,
# read_hyperparameters) scripts/train.py takes the env's own entry if there is
# one, else `default`; entries are NOT merged, so they share the block below
# through the YAML merge key `<<: *sac` (a shallow merge: a nested mapping such
# as policy_kwargs given in an entry replaces the default's whole mapping).
#
# Harness-only keys, popped before the SB3 constructor as zoo does:
# n_timesteps, n_envs, env_kwargs, normalize. Everything else must be a
# stable_baselines3.SAC argument (scripts/train.py rejects other keys).
# policy_kwargs is nested YAML: zoo 2.9.2 eval()s policy_kwargs only when it
# is a string; a mapping is passed to SB3 unchanged (our harness never evals).
#
#   python scripts/train.py --algo sac --env constrained_envs/WallPolish-v0
#   python -m rl_zoo3.train --algo sac --env constrained_envs/WallPolish-v0 \
#       --gym-packages constrained_envs --conf-file configs/agents/sac.yaml
#
# The same SAC through SBX (JAX), with 8 envs at 1/8 gradient step per env step:
# sbx_sac.yaml (--algo sbx_sac), 14x the env steps per CPU-second (docs/benchmarks.md).

default: &sac
  n_timesteps: 100000     # SPEC §7: 30k steps learned nothing; >= 100k for a fair comparison
  policy: MlpPolicy
  learning_rate: 3.0e-4   # write floats with a dot: PyYAML reads 3e-4 as a string
  buffer_size: 200000     # > n_timesteps: nothing is ever overwritten
  learning_starts: 1000   # uniform random warm-up (fine without a prior)
  batch_size: 256
  tau: 0.005
  gamma: 0.99             # the env's terminal penalty is the worst cost over a gamma = 0.99 horizon
  train_freq: 1           # SPEC §7: train_freq/gradient_steps 8 gave no speed-up
  gradient_steps: 1
  ent_coef: auto_0.01     # SPEC §7: the default initial weight 1 dwarfs per-step rewards of ~0.04
  policy_kwargs:
    net_arch: [64, 64]    # SPEC §7: same final result as [256, 256] at 2.3x the speed (~170 steps/s)
  normalize: false        # observations are already O(1)-scaled by the env

constrained_envs/WallPolish-v0:
  <<: *sac
constrained_envs/CircleConstraint-v0:
  <<: *sac
constrained_envs/FineMotion-v0:
  <<: *sac
constrained_envs/FreeMotion-v0:
  <<: *sac
constrained_envs/PayloadTracking-v0:
  <<: *sac
