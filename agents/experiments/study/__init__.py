"""The RL-vs-adaptive study: a YAML definition, trials and evaluations on Ray, rliable statistics, a report."""
