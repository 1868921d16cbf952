"""``constrained-study``: tune, train and evaluate an RL-vs-adaptive study on Ray, report, check it.

    constrained-study fair                          # configs/studies/fair.yaml into runs/study/fair
    constrained-study fair --update-committed       # continue the committed study in results/study/fair
    constrained-study my_study.yaml --out runs/study/mine
    constrained-study fair --address ray://head:10001   # an existing Ray cluster (folders on a shared FS)
    constrained-study fair --report-only            # re-make the report from the stored rows

A study keeps its rows (evaluation episodes, learning curves, trial outcomes,
Optuna records, tuned values: agents/experiments/study/stores.py) in one folder
and its run directories (models, checkpoints) in ``--out`` (default
``runs/study/<name>``). Without ``--update-committed`` both are ``--out``: a
fresh, independent run, compared at the end with the committed
``results/study/<name>/`` (``<out>/reproduction.md``). With it the rows folder
is the committed one: every finished unit of work is written there as it
finishes, so a study stopped on one machine continues on another from the
committed rows (run the same command again). Run it again after an
interruption and it tunes, trains and evaluates nothing twice. Relative
folders are resolved against the current directory before they reach Ray's
workers. Exit status 0 when every unit finished, 1 when some failed (reported
in summary.md), 2 on bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.cli.errors import Parser, at_least, check_not_committed, exits_on_bad_input

#: The report files of a study folder (what is committed besides the rows' own files).
REPORT_FILES = ("summary.md", "cost.md", "study.yaml", "episodes.csv", "curves.csv", "trials.csv", "sessions.csv",
                "tuning.csv", "tuning.sqlite", "tuned/*.yaml", "figures/*.png", "figures/*.csv", "tables/*.csv")
#: Files and CSV columns that hold timing, not results (left out of the reproduction check).
TIMING_FILES = ("cost.md", "trials.csv", "sessions.csv", "tuning.sqlite")
TIMING_COLUMNS = ("wall_clock_s", "cpu_s")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="constrained-study", description=__doc__.split("\n\n")[0],
               formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("study", help="a study name of configs/studies/ (fair, tiny) or a YAML path")
    p.add_argument("--out", type=Path, help="working folder (default runs/study/<study name>)")
    p.add_argument("--committed", type=Path, help="committed study folder to check against and to update "
                                                  "(default results/study/<study name>)")
    p.add_argument("--update-committed", action="store_true",
                   help="keep the rows in --committed (continue the committed study there)")
    p.add_argument("--address", help="address of an existing Ray cluster (default: an embedded local Ray)")
    p.add_argument("--num-cpus", type=at_least(1), help="CPUs of the embedded local Ray (default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="no live display")
    p.add_argument("--report-only", action="store_true", help="only re-make the report from the stored rows")
    return p


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from agents.experiments.study.config import load_study
    from agents.experiments.study.stores import StudyFolders

    study = load_study(args.study)
    out = (args.out if args.out is not None else Path("runs") / "study" / study.name).resolve()
    committed = (args.committed if args.committed is not None else Path("results") / "study" / study.name).resolve()
    if out == committed:
        raise ValueError(f"--out {out} is the committed folder: run directories do not belong there; use "
                         "--update-committed to keep the rows there")
    check_not_committed(out, "--out")  # run directories never go into results/ or docs/
    folders = StudyFolders(rows=committed if args.update_committed else out, work=out)
    failed = 0
    if not args.report_only:
        from agents.experiments.study.runner import run_study

        run = run_study(study, folders, address=args.address, num_cpus=args.num_cpus,
                        progress=not args.no_progress)
        failed = len(run.failed) + len(run.eval_errors)
        print(f"study {study.name}: {len(run.trials)} trial(s) trained, {len(run.failed)} failed, "
              f"{run.rows_written} evaluation rows written in {run.wall_s / 60:.1f} min")
    from agents.experiments.study.build import make_report

    summary = make_report(study, folders.rows)
    print(f"report: {summary}")
    if folders.rows != committed:
        from agents.experiments.committed_check import report_reproduction
        from agents.experiments.study.agents_check import StudyAgents

        # baselines cell by cell within tolerance; trained agents over training seeds (another machine's
        # agents cannot match cell for cell: training amplifies last-bit differences)
        report_reproduction(folders.rows, committed, [f for f in REPORT_FILES if f not in TIMING_FILES],
                            keys={"episodes.csv": ("policy", "task", "seed", "episode", "scenario"),
                                  "curves.csv": ("policy", "task", "step", "seed", "episode")},
                            ignore_columns=TIMING_COLUMNS, agents=StudyAgents(study))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
