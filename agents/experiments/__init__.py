"""Experiments built on the envs, baselines and agents: the RL-vs-adaptive study (:mod:`.study`)."""
