"""The project's main job: every baseline on every task, then SAC, PPO and residual SAC, checked against the
committed results.

    constrained-compare [--budget small|full|smoke] [--skip-training] [--out DIR] [--update-committed]
                        [--workers 2] [--scenario varied_start friction ...] [--no-progress]

What it runs, trains and reports is :mod:`agents.experiments.compare`. It
works in a fresh folder (default ``runs/main/<UTC time>``; give ``--out`` an
existing folder to resume it: every stage resumes) and never reads the
committed results, so it always computes every row. While it trains it shows
each run's progress with its own and the total ETA. At the end it compares
its report files (``episodes.csv``, ``skipped.csv``, ``summary.md``, the
plots) with the committed ones (``--committed``, default ``results/compare``)
and says, file by file, whether they are reproduced (``<out>/reproduction.md``).
Only ``--update-committed`` writes into the committed folder. Paths are
relative to the current directory. Bad input exits with status 2 and one line
``error: ...``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.cli.errors import Parser, at_least, check_not_committed, exits_on_bad_input

#: Budget names (agents.experiments.compare.plan.BUDGETS; named here so that --help imports nothing heavy).
BUDGET_NAMES = ("full", "small", "smoke")
#: Defaults: the evaluation scenario and the committed folder (relative to the current directory).
SCENARIO = "varied_start"
COMMITTED = Path("results") / "compare"


def build_parser() -> argparse.ArgumentParser:
    from agents.specs import known_scenarios

    p = Parser(prog="constrained-compare", description=__doc__.split("\n\n")[0],
               formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--budget", choices=BUDGET_NAMES, default="small", help="training/evaluation budget")
    p.add_argument("--skip-training", action="store_true", help="evaluate the baselines only")
    p.add_argument("--out", type=Path,
                   help="working folder (default: a fresh runs/main/<UTC time>, relative to the current directory; "
                        "give an existing one to resume it)")
    p.add_argument("--committed", type=Path, default=COMMITTED,
                   help=f"committed results to check the run against (default {COMMITTED})")
    p.add_argument("--update-committed", action="store_true",
                   help="copy the run's report files over --committed (nothing else ever writes there)")
    p.add_argument("--workers", type=at_least(1), default=2, help="processes (default 2: one per core)")
    p.add_argument("--scenario", "--scenarios", dest="scenario", nargs="+", default=[SCENARIO],
                   help=f"evaluation scenario or suite names (a suite expands to its members; default {SCENARIO}: "
                        "the task's start perturbed, the agents' training world); " + known_scenarios())
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    return p


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from agents.experiments.compare import MainJobOptions, run_main_job

    out: Path = args.out if args.out is not None else Path("runs") / "main" / time.strftime("%Y%m%d-%H%M%S",
                                                                                          time.gmtime())
    if out.resolve() != args.committed.resolve():
        check_not_committed(out, "--out")
    return run_main_job(MainJobOptions(budget=args.budget, out=out, committed=args.committed,
                                       scenarios=tuple(args.scenario), workers=args.workers,
                                       skip_training=args.skip_training, update_committed=args.update_committed,
                                       progress=not args.no_progress))


if __name__ == "__main__":
    sys.exit(main())
