"""Reproduce the papers' experiments in the ideal simulation (RK4 and Euler) and PyBullet.

    constrained-reproduce [--out DIR] [--only NAME ...] [--workers 2] [--check] [--update-committed]

Writes ``traces/*.npz``, ``metrics.csv``, one PNG per experiment,
``REPORT.md`` and ``timing.md`` under ``--out`` (default a fresh
``runs/reproduce/<UTC time>``; see :mod:`agents.experiments.reproduction`),
then says, file by file and column by column, whether the committed
``results/reproduce/`` (``--committed``) is reproduced: identical, within
the tolerance declared for each metric (:mod:`agents.experiments.tolerances`,
figures through the data they draw), or differs (``<out>/reproduction.md``;
run time aside). ``--check`` exits with status 1 when anything differs
beyond tolerance (or nothing is committed to compare with). Only
``--update-committed`` writes into the committed folder. Paths are
relative to the current directory. Bad input exits with status 2 and one
line ``error: ...``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from agents.cli.errors import Parser, at_least, check_not_committed, exits_on_bad_input

#: The committed reproduction (relative to the current directory) and its report files (traces are not committed).
COMMITTED = Path("results") / "reproduce"
REPORT_FILES = ("REPORT.md", "metrics.csv", "*.png")


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    from agents.experiments.reproduction.runs import experiment_runs

    names = list(experiment_runs())
    ap = Parser(prog="constrained-reproduce", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="output directory (default: a fresh runs/reproduce/<UTC time>)")
    ap.add_argument("--committed", type=Path, default=COMMITTED,
                    help=f"committed results to check against and to update (default {COMMITTED})")
    ap.add_argument("--update-committed", action="store_true", help="copy the report files over --committed")
    ap.add_argument("--only", nargs="+", choices=sorted(names), metavar="NAME",
                    help=f"experiments (default: all): {', '.join(names)}")
    ap.add_argument("--workers", type=at_least(1), default=2, help="worker processes (default: 2)")
    ap.add_argument("--check", action="store_true",
                    help="exit with status 1 when the run does not reproduce --committed within tolerance")
    args = ap.parse_args(argv)
    if args.check and args.only is not None:
        raise ValueError("--check needs a complete run (no --only)")
    from agents.experiments.committed_check import report_reproduction, update_committed
    from agents.experiments.reproduction.runner import reproduce

    out = args.out if args.out is not None else Path("runs") / "reproduce" / time.strftime("%Y%m%d-%H%M%S",
                                                                                             time.gmtime())
    if out.resolve() == args.committed.resolve():
        raise ValueError(f"--out {out} is the committed folder: work elsewhere and use --update-committed")
    check_not_committed(out, "--out")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    done = reproduce(out, args.only or names, args.workers)
    for v in done.verdicts:
        print(f"[{v.overall:>10}] {v.claim.statement}")
    print(f"done in {done.seconds:.1f} s -> {out}")
    if args.only is None:  # only a complete run is comparable with (and may replace) the committed one
        check = report_reproduction(out, args.committed, REPORT_FILES, ignore_columns=("wall_s",))
        if args.update_committed:
            copied = update_committed(out, args.committed, REPORT_FILES + ("timing.md",))
            print(f"updated {len(copied)} file(s) in {args.committed}")
        if args.check and (check is None or not check.passed):
            print("check failed: the run does not reproduce the committed results within tolerance")
            return 1
    elif args.update_committed:
        raise ValueError("--update-committed needs a complete run (no --only)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
