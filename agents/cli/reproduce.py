"""Reproduce the papers' experiments (SPEC §4) in the ideal simulation (RK4 and Euler) and PyBullet.

    constrained-reproduce [--out results/reproduce] [--only NAME ...] [--workers 2]

Writes ``traces/*.npz``, ``metrics.csv``, one PNG per experiment and
``REPORT.md`` under ``--out`` (relative to the current directory; see
:mod:`agents.experiments.reproduction`). Bad input exits with status 2 and
one line ``error: ...``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from agents.experiments.reproduction.runner import reproduce
from agents.experiments.reproduction.runs import experiment_runs


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    names = list(experiment_runs())
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/reproduce",
                    help="output directory (default: results/reproduce, relative to the current directory)")
    ap.add_argument("--only", nargs="+", choices=sorted(names), metavar="NAME",
                    help=f"experiments (default: all): {', '.join(names)}")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default: 2)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    done = reproduce(out, args.only or names, args.workers)
    for v in done.verdicts:
        print(f"[{v.overall:>10}] {v.claim.statement}")
    print(f"done in {done.seconds:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
