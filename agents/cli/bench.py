"""Throughput benchmarks: raw physics limit, env.step, controllers, construction, the Panda, training, the study on Ray.

    constrained-bench [--quick] [--tasks T ...] [--controllers C ...] [--no-training] [--out DIR]
                      [--update-committed]

Prints a table and writes a CSV (columns: ``group, name, task, metric, value,
unit, repeats``; ``value`` is the median over ``repeats``) and a Markdown page
with the machine described. What each group measures and how:
:mod:`agents.experiments.bench` (simulator rows in CPU seconds of this
process, training rows in env steps per CPU-second beside the defaults they
replaced, in the same rounds); the Panda's rows (:mod:`agents.experiments.bench.panda`) come with
the planar simulator rows when the ``panda`` extra (pinocchio) is installed.

Where (paths relative to the current directory): ``bench.csv`` and
``benchmarks.md`` go to ``--out DIR`` (default a fresh ``runs/bench/<UTC
time>/``; never ``results/`` or ``docs/``). ``--update-committed`` then copies
them over the committed ``results/bench/bench.csv`` and ``docs/benchmarks.md``
(run it from the repository root); it needs a complete run (no ``--quick``,
every task and controller, training included) and is refused, before anything
runs, for any other.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.cli.errors import exits_on_bad_input
from agents.experiments.bench import BenchOptions, all_tasks, run_rows
from agents.experiments.bench.panda import PANDA_EXTRA, panda_available
from agents.experiments.bench.panda import TASKS as PANDA_TASKS
from agents.experiments.bench.report import (
    COMMITTED_CSV,
    COMMITTED_DOC,
    check_out,
    default_out,
    update_committed,
    write_outputs,
)
from baselines import controller_names


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n")[-1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="few steps and repeats (smoke test)")
    parser.add_argument("--tasks", nargs="+", choices=all_tasks(),
                        help="default: all (the Panda tasks when the panda extra is installed)")
    parser.add_argument("--controllers", nargs="+", choices=controller_names(), help="default: all")
    parser.add_argument("--no-training", action="store_true",
                        help="skip the training, inference, evaluation and study rows")
    parser.add_argument("--out", type=Path, help="directory for bench.csv and benchmarks.md (default: a fresh "
                                                 "runs/bench/<UTC time>)")
    parser.add_argument("--update-committed", action="store_true",
                        help=f"after a complete run, copy its files over {COMMITTED_CSV} and {COMMITTED_DOC}")
    return parser


def tasks_of(args: argparse.Namespace) -> tuple[str, ...]:
    """The tasks of the run: ``--tasks``, or every task; without pinocchio the Panda tasks are left out of
    the default (a note says so) and naming one is a ``ValueError``."""
    if args.tasks is not None:
        asked = tuple(dict.fromkeys(args.tasks))
        if not panda_available() and set(asked) & set(PANDA_TASKS):
            raise ValueError(f"--tasks {' '.join(t for t in asked if t in PANDA_TASKS)}: the Panda rows need "
                             f"{PANDA_EXTRA}")
        return asked
    if panda_available():
        return all_tasks()
    print(f"note: no Panda rows: they need {PANDA_EXTRA}", file=sys.stderr)
    return tuple(t for t in all_tasks() if t not in PANDA_TASKS)


def options_of(args: argparse.Namespace) -> BenchOptions:
    return BenchOptions(quick=args.quick, tasks=tasks_of(args),
                        controllers=tuple(args.controllers) if args.controllers else None,
                        training=not args.no_training)


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    options = options_of(args)
    complete = options.complete()
    if args.update_committed and not complete:
        raise ValueError("--update-committed needs a complete run: drop --quick, --tasks, --controllers and "
                         "--no-training" + ("" if panda_available() else f", and install {PANDA_EXTRA}"))
    out = args.out if args.out is not None else default_out()
    check_out(out)
    rows = run_rows(options)
    for r in rows:
        print(f"{r.group:12s} {r.name:22s} {r.task:17s} {r.metric:32s} {r.value:12.4g} {r.unit}")
    csv_path, doc = write_outputs(rows, out, " ".join(["constrained-bench", *argv]), complete)
    print(f"wrote {csv_path} and {doc}" + ("" if complete else " (a quick or partial run)"))
    if args.update_committed:
        print("updated {} and {}".format(*update_committed(out)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
