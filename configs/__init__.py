"""The benchmark's YAML configuration, installed as the package ``constrained_envs.configs``.

``tasks/`` (one file per task), ``baselines/`` (controller gains per task),
``scenarios/`` (perturbation suites) and ``agents/`` (rl-baselines3-zoo
hyperparameters). ``pyproject.toml`` maps this folder to
``constrained_envs.configs`` so that a wheel carries the same files as the
clone; :mod:`constrained_envs.config_files` is the only reader.
"""
