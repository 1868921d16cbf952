"""Experiments built on the envs, baselines and agents: the papers' claims reproduced (:mod:`.reproduction`),
the RL-vs-adaptive study (:mod:`.study`), and the check of a fresh run against committed results
(:mod:`.committed_check`)."""
