"""The project's main job (``constrained-compare``): every baseline on every task, then SAC, PPO and residual SAC.

1. Every registered baseline on all five tasks (a baseline that cannot serve
   a task is listed as skipped), plus ``name@paper`` wherever the baseline's
   gain file has labelled ``paper``/``stable`` sets (the paper's gains are
   reported beside the stable ones): :mod:`~agents.experiments.compare.plan`.
2. Unless ``skip_training``: trains ``ppo``, ``sbx_sac`` and ``residual_sbx_sac``
   (SAC through SBX) with three training seeds on WallPolish,
   CircleConstraint and FineMotion with ``python -m agents.cli.train`` (the
   ``constrained-train`` command; one subprocess per worker, torch and JAX at
   one thread; residual priors from ``configs/agents/residual_sbx_sac.yaml``)
   into ``<out>/runs/<algo>/<Task>_<seed>``,
   under the ``varied_start`` scenario (the task's start perturbed at every
   reset). A finished run (``model.zip``) is reused, an interrupted one
   resumed. Progress, with each run's and the total ETA, is the study's
   display (:mod:`~agents.experiments.compare.training`).
3. Evaluates everything (on each evaluation scenario, default
   ``varied_start``, so that evaluation seeds give different episodes) into
   ``<out>/episodes.csv``, ``summary.md`` (post-transient errors and
   termination counts beside returns, one verdict line per agent:
   :mod:`~agents.experiments.compare.verdicts`) and ``*.png``; traces of the
   first episode of each policy and task go to ``<out>/traces/`` for the plots.
4. Compares its report files with the committed ones and says, file by file,
   whether they are reproduced (``<out>/reproduction.md``); only
   ``update_committed`` copies them over the committed folder
   (:mod:`~agents.experiments.compare.job`).

Budgets (:data:`~agents.experiments.compare.plan.BUDGETS`): ``small`` (the
default; three training seeds, so the agents of a fresh run are judged against
the committed run's interval over seeds), ``full`` (the step counts a fair
comparison needs and five training seeds) and ``smoke`` (a seconds-long check of the plumbing).
"""

from agents.experiments.compare.job import MainJobOptions, run_main_job
from agents.experiments.compare.plan import BUDGETS, Budget

__all__ = ["BUDGETS", "Budget", "MainJobOptions", "run_main_job"]
