"""The papers' experiments reproduced in the ideal simulation (RK4 and Euler) and in PyBullet (SPEC §4).

* :mod:`.runs` — the experiments as :class:`~.runs.Run` s (controller, gains, task, simulation);
* :mod:`.simulation` — one run simulated: trace, ``metrics.csv`` row, derived numbers (:mod:`.derived`);
* :mod:`.rules` — the verdict rules; :mod:`.claims` — a claim as data and how it is judged;
* :mod:`.paper_claims` — the papers' claims (paper value, rule, the runs read); :mod:`.measures` —
  what a claim reads in its runs;
* :mod:`.report` — ``metrics.csv`` and ``REPORT.md``; :mod:`.figures` — one PNG per experiment;
* :mod:`.runner` — :func:`~.runner.reproduce`, what ``constrained-reproduce`` runs.
"""
