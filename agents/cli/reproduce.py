"""Reproduce the papers' experiments (SPEC §4) in the ideal simulation (RK4 and Euler) and PyBullet.

    constrained-reproduce [--out DIR] [--only NAME ...] [--workers 2] [--update-committed]

Writes ``traces/*.npz``, ``metrics.csv``, one PNG per experiment,
``REPORT.md`` and ``timing.md`` under ``--out`` (default a fresh
``runs/reproduce/<UTC time>``; see :mod:`agents.experiments.reproduction`),
then says, file by file, whether the committed ``results/reproduce/``
(``--committed``) is reproduced (``<out>/reproduction.md``; run time aside).
Only ``--update-committed`` writes into the committed folder. Paths are
relative to the current directory. Bad input exits with status 2 and one
line ``error: ...``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from agents.experiments.committed_check import report_reproduction, update_committed
from agents.experiments.reproduction.runner import reproduce
from agents.experiments.reproduction.runs import experiment_runs

#: The committed reproduction (relative to the current directory) and its report files (traces are not committed).
COMMITTED = Path("results") / "reproduce"
REPORT_FILES = ("REPORT.md", "metrics.csv", "*.png")


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    names = list(experiment_runs())
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="output directory (default: a fresh runs/reproduce/<UTC time>)")
    ap.add_argument("--committed", type=Path, default=COMMITTED,
                    help=f"committed results to check against and to update (default {COMMITTED})")
    ap.add_argument("--update-committed", action="store_true", help="copy the report files over --committed")
    ap.add_argument("--only", nargs="+", choices=sorted(names), metavar="NAME",
                    help=f"experiments (default: all): {', '.join(names)}")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default: 2)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    out = args.out if args.out is not None else Path("runs") / "reproduce" / time.strftime("%Y%m%d-%H%M%S",
                                                                                             time.gmtime())
    if out.resolve() == args.committed.resolve():
        raise ValueError(f"--out {out} is the committed folder: work elsewhere and use --update-committed")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    done = reproduce(out, args.only or names, args.workers)
    for v in done.verdicts:
        print(f"[{v.overall:>10}] {v.claim.statement}")
    print(f"done in {done.seconds:.1f} s -> {out}")
    if args.only is None:  # only a complete run is comparable with (and may replace) the committed one
        report_reproduction(out, args.committed, REPORT_FILES, ignore_columns=("wall_s",))
        if args.update_committed:
            copied = update_committed(out, args.committed, REPORT_FILES + ("timing.md",))
            print(f"updated {len(copied)} file(s) in {args.committed}")
    elif args.update_committed:
        raise ValueError("--update-committed needs a complete run (no --only)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
