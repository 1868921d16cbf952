"""``constrained-study``: run an RL-vs-adaptive study on Ray, write its report, check it against the committed one.

    constrained-study standard                        # configs/studies/standard.yaml
    constrained-study my_study.yaml --out runs/study/mine
    constrained-study standard --address ray://head:10001   # an existing Ray cluster (--out on a shared FS)
    constrained-study standard --update-committed     # also copy the report into results/study/standard/

The study works in ``--out`` (default ``runs/study/<name>``, relative to the
current directory) and resumes there: run the same command again after an
interruption and it trains no trial twice and evaluates no episode twice.
At the end it compares its report files with the committed ones in
``results/study/<name>/`` (if present) and says, file by file, whether they are
reproduced (``<out>/reproduction.md``); only ``--update-committed`` writes into
``results/``. Exit status 0 when every trial and evaluation finished, 1 when
some failed (reported in summary.md), 2 on bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.cli.errors import exits_on_bad_input

#: The report files of a study folder (what is committed; run directories and stores are not).
REPORT_FILES = ("summary.md", "cost.md", "study.yaml", "episodes.csv", "curves.csv", "trials.csv", "sessions.csv",
                "figures/*.png")
#: Files and CSV columns that hold timing, not results (left out of the reproduction check).
TIMING_FILES = ("cost.md", "trials.csv", "sessions.csv")
TIMING_COLUMNS = ("wall_clock_s",)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="constrained-study", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("study", help="a study name of configs/studies/ (standard, full, tiny) or a YAML path")
    p.add_argument("--out", type=Path, help="working folder (default runs/study/<study name>)")
    p.add_argument("--committed", type=Path, help="committed report to check against and to update "
                                                  "(default results/study/<study name>)")
    p.add_argument("--update-committed", action="store_true", help="copy the report files into --committed")
    p.add_argument("--address", help="address of an existing Ray cluster (default: an embedded local Ray)")
    p.add_argument("--num-cpus", type=int, help="CPUs of the embedded local Ray (default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="no live display")
    p.add_argument("--report-only", action="store_true", help="only re-make the report from the stored results")
    return p


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from agents.experiments.committed_check import report_reproduction, update_committed
    from agents.experiments.study.build import make_report
    from agents.experiments.study.config import load_study

    study = load_study(args.study)
    out = args.out if args.out is not None else Path("runs") / "study" / study.name
    committed = args.committed if args.committed is not None else Path("results") / "study" / study.name
    if args.num_cpus is not None and args.num_cpus < 1:
        raise ValueError(f"--num-cpus must be >= 1, got {args.num_cpus}")
    if out.resolve() == committed.resolve():
        raise ValueError(f"--out {out} is the committed folder: work elsewhere and use --update-committed")
    failed = 0
    if not args.report_only:
        from agents.experiments.study.runner import run_study

        run = run_study(study, out, address=args.address, num_cpus=args.num_cpus,
                        progress=not args.no_progress)
        failed = len(run.failed) + len(run.eval_errors)
        print(f"study {study.name}: {len(run.trials)} trial(s) run, {len(run.failed)} failed, "
              f"{run.rows_written} evaluation rows written in {run.wall_s / 60:.1f} min")
    summary = make_report(study, out)
    print(f"report: {summary}")
    report_reproduction(out, committed, [f for f in REPORT_FILES if f not in TIMING_FILES],
                        keys={"episodes.csv": ("policy", "task", "seed", "episode", "scenario"),
                              "curves.csv": ("policy", "task", "step", "seed", "episode")},
                        ignore_columns=TIMING_COLUMNS)
    if args.update_committed:
        copied = update_committed(out, committed, REPORT_FILES)
        print(f"updated {len(copied)} file(s) in {committed}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
