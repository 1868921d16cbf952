"""Reproduce the papers' claims on the 7-joint Franka Panda (PyBullet, 3-D).

    constrained-reproduce-panda [--out DIR] [--update-committed]

Writes ``metrics.csv``, ``REPORT.md``, ``panda_runs.png`` and ``panda_frame.png`` under ``--out``
(default a fresh ``runs/reproduce_panda/<UTC time>``; see
:mod:`agents.experiments.reproduction.panda`), then says, file by file, whether the committed
``results/panda/`` is reproduced (``<out>/reproduction.md``). Only ``--update-committed`` writes
into the committed folder. Paths are relative to the current directory. Needs the ``panda`` extra.
Bad input exits with status 2 and one line ``error: ...``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from agents.experiments.committed_check import report_reproduction, update_committed

COMMITTED = Path("results") / "panda"
REPORT_FILES = ("REPORT.md", "metrics.csv", "*.png")


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="output directory (default: a fresh runs/reproduce_panda/<UTC time>)")
    ap.add_argument("--committed", type=Path, default=COMMITTED,
                    help=f"committed results to check against and to update (default {COMMITTED})")
    ap.add_argument("--update-committed", action="store_true", help="copy the report files over --committed")
    args = ap.parse_args(argv)
    out = args.out if args.out is not None else Path("runs") / "reproduce_panda" / time.strftime(
        "%Y%m%d-%H%M%S", time.gmtime())
    if out.resolve() == args.committed.resolve():
        raise ValueError(f"--out {out} is the committed folder: work elsewhere and use --update-committed")
    from agents.experiments.reproduction.panda import reproduce_panda

    start = time.perf_counter()
    for claim, text, verdict in reproduce_panda(out):
        print(f"[{verdict:>10}] {claim.statement}: {text}")
    print(f"done in {time.perf_counter() - start:.1f} s -> {out}")
    report_reproduction(out, args.committed, REPORT_FILES)
    if args.update_committed:
        copied = update_committed(out, args.committed, REPORT_FILES)
        print(f"updated {len(copied)} file(s) in {args.committed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
