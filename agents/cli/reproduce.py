"""Reproduce the papers' experiments (SPEC §4) in the ideal simulation (RK4 and Euler) and PyBullet.

    constrained-reproduce [--out results/reproduce] [--only NAME ...] [--workers 2]

Experiments (``--only`` names): PayloadTracking, PayloadSines, PayloadLine,
Identification, FreeMotion, WallPolish, CircleConstraint, FineMotion.
Writes ``traces/*.npz``, ``metrics.csv``, one PNG per experiment and
``REPORT.md`` under ``--out`` (relative to the current directory; see
baselines/reproduction*.py). Bad input exits with status 2 and one line
``error: ...``.
"""

from __future__ import annotations

import argparse
import time
from multiprocessing import Pool
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from baselines.reproduction import execute, experiment_runs, identified_runs
from baselines.reproduction_figures import figures
from baselines.reproduction_report import write_csv, write_report


def _execute(args):
    run, out = args
    return execute(run, out)


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    exps = experiment_runs()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/reproduce",
                    help="output directory (default: results/reproduce, relative to the current directory)")
    ap.add_argument("--only", nargs="+", choices=sorted(exps), metavar="NAME", help="experiments (default: all)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default: 2)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(exps)
    runs = [r for n in names for r in exps[n]]
    # longest runs first so the two workers finish together
    order = sorted(range(len(runs)), key=lambda i: -(runs[i].task in ("FreeMotion", "WallPolish", "CircleConstraint")))
    t0 = time.perf_counter()
    jobs = [(runs[i], str(out)) for i in order]
    if args.workers > 1:
        with Pool(args.workers) as pool:
            res = pool.map(_execute, jobs, chunksize=1)
    else:
        res = [_execute(j) for j in jobs]
    results = [None] * len(runs)
    for i, r in zip(order, res):
        results[i] = r
    # Stage 2 (seed 000 Remark 3): the constrained controllers started from the identified θ̂.
    follow = identified_runs(results) if "Identification" in names else []
    if follow:
        jobs = [(r, str(out)) for r in follow]
        if args.workers > 1:
            with Pool(args.workers) as pool:
                results += pool.map(_execute, jobs, chunksize=1)
        else:
            results += [_execute(j) for j in jobs]
    write_csv(results, out / "metrics.csv")
    figs = figures(results, out)
    rows = write_report(results, out, time.perf_counter() - t0, figs)
    for r in rows:
        print(f"[{r['overall']:>10}] {r['claim']}")
    print(f"done in {time.perf_counter() - t0:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
