"""``constrained-study``: run an RL-vs-adaptive study on Ray and write its report.

    constrained-study standard                       # configs/studies/standard.yaml -> results/study/standard/
    constrained-study my_study.yaml --out results/study/mine
    constrained-study standard --address ray://head:10001   # an existing Ray cluster (shared --out)
    constrained-study standard --report-only          # re-make summary.md and figures from the stored results

The study resumes: run the same command again after an interruption and it
trains no trial twice and evaluates no episode twice. Exit status 0 when every
trial and evaluation finished, 1 when some failed (reported in summary.md), 2 on
bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="constrained-study", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("study", help="a study name of configs/studies/ (e.g. standard, full, tiny) or a YAML path")
    p.add_argument("--out", type=Path, help="output folder (default: results/study/<study name>, relative to the "
                                            "current directory)")
    p.add_argument("--address", help="address of an existing Ray cluster (default: an embedded local Ray)")
    p.add_argument("--num-cpus", type=int, help="CPUs of the embedded local Ray (default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="no live display")
    p.add_argument("--report-only", action="store_true", help="only re-make the report from stored results")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from agents.experiments.study.build import make_report
    from agents.experiments.study.config import load_study

    try:
        study = load_study(args.study)
        out = args.out if args.out is not None else Path("results") / "study" / study.name
        if args.num_cpus is not None and args.num_cpus < 1:
            raise ValueError(f"--num-cpus must be >= 1, got {args.num_cpus}")
        failed = 0
        if not args.report_only:
            from agents.experiments.study.runner import run_study

            run = run_study(study, out, address=args.address, num_cpus=args.num_cpus,
                            progress=not args.no_progress)
            failed = len(run.failed) + len(run.eval_errors)
            print(f"study {study.name}: {len(run.trials)} trial(s) run, {len(run.failed)} failed, "
                  f"{run.rows_written} evaluation rows written in {run.wall_s / 60:.1f} min")
        summary = make_report(study, out)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"report: {summary}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
