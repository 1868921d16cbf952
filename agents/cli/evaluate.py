"""Evaluate baselines and trained agents into a tidy CSV, a summary and plots.

    constrained-evaluate --policies pd parra_vega_force runs/sac/WallPolish_0 \\
        --tasks WallPolish FineMotion --seeds 0 1 --episodes 2 --out runs/eval \\
        [--workers 2] [--traces] [--scenario nominal friction sensor_noise] [--no-plots] [--no-progress]
    constrained-evaluate --policies parra_vega_force runs/residual_sac/WallPolish_parra_vega_force_0 \\
        runs/sac/WallPolish_0 --tasks WallPolish --video --side-by-side

A policy is a baseline name (``name@paper`` for the paper gain set) or a run
directory; tasks are task names (or env IDs). ``--scenario`` takes one or more
scenario names or suite names (a suite runs each of its members; names of
``configs/scenarios/*.yaml``, default ``nominal``); every (policy, task, seed,
episode, scenario) is one job, and a scenario that only perturbs a surface is
not run on a task without one. Writes ``<out>/episodes.csv``
(one row per episode, see :mod:`agents.results`), ``summary.md``, ``*.png``,
``skipped.csv`` when a baseline cannot serve a task (or a scenario is not run), and with ``--traces``
one ``traces/*.npz`` per episode; ``--out`` (default ``runs/eval``) is
relative to the current directory and never inside ``results/`` or
``docs/``. Rerunning the same command resumes: finished episodes are not
re-run. ``--video`` then records episode 0 of every seed into
``<out>/videos/`` (MP4 in real time, or ``--video-format gif``): one file
per policy, task and scenario, or with ``--side-by-side`` the policies of a
task next to each other on the same episode (:mod:`agents.video`; needs the
``video`` extra). ``--committed DIR`` compares the report files with a committed
folder at the end (file by file, ``<out>/reproduction.md``);
``--update-committed`` then copies them over it. Bad input exits with status 2
and one line ``error: ...`` before anything is written; status 1 when some
episodes failed (the others are kept).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.cli.errors import Parser, at_least, check_not_committed, exits_on_bad_input, positive_number
from agents.specs import known_scenarios, task_names

#: Default output folder (relative to the current directory).
DEFAULT_OUT = Path("runs") / "eval"


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="constrained-evaluate", description=__doc__.split("\n\n")[0],
               formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--policies", nargs="+", required=True,
                   help="baseline names (name@paper for the paper gain set) or run directories")
    p.add_argument("--tasks", nargs="+", default=list(task_names()),
                   help=f"task names (default: all of {', '.join(task_names())})")
    p.add_argument("--seeds", nargs="+", type=at_least(0), default=[0], help="evaluation seeds (default: 0)")
    p.add_argument("--episodes", type=at_least(1), default=1, help="episodes per seed (default: 1)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"output directory (default: {DEFAULT_OUT}, relative to the current directory)")
    p.add_argument("--workers", type=at_least(1), default=1, help="worker processes (default: 1)")
    p.add_argument("--traces", action="store_true", help="save a physics-rate trace per episode (plots)")
    p.add_argument("--scenario", "--scenarios", dest="scenario", nargs="+", default=["nominal"],
                   help="scenario or suite names (a suite expands to its members; default nominal); "
                        + known_scenarios())
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--committed", type=Path,
                   help="a committed result folder this run should reproduce: say, file by file, whether it does")
    p.add_argument("--update-committed", action="store_true", help="copy the report files over --committed")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    video = p.add_argument_group("videos (the 'video' extra)")
    video.add_argument("--video", action="store_true", help="record episode 0 of every seed into <out>/videos/")
    video.add_argument("--side-by-side", action="store_true",
                       help="one video per task and scenario with the policies next to each other")
    video.add_argument("--video-fps", type=positive_number, default=25.0, help="frames per second (default: 25)")
    video.add_argument("--video-size", type=frame_size, default=(640, 480), metavar="WxH",
                       help="size of each policy's picture in pixels (default: 640x480)")
    video.add_argument("--video-format", choices=("mp4", "gif"), default="mp4", help="file type (default: mp4)")
    return p


def frame_size(text: str) -> tuple[int, int]:
    """``WxH`` (pixels, each 16 to 8192) as ``(width, height)``."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT in pixels, e.g. 640x480, got {text!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"width and height must be 16 to 8192 pixels, got {text!r}")
    return width, height


def prepare(args: argparse.Namespace):
    """Validate every input (``ValueError`` with a clear message); writes nothing."""
    from agents.evaluation import check_agent
    from agents.results import EPISODES_CSV, check_header
    from agents.specs import AGENT, expand_scenarios, parse_policy, plan_jobs, resolve_task

    check_not_committed(args.out, "--out")
    scenarios = expand_scenarios(args.scenario)
    tasks = list(dict.fromkeys(resolve_task(t) for t in args.tasks))
    specs = [parse_policy(p) for p in args.policies]
    if len(set(args.seeds)) != len(args.seeds):
        raise ValueError(f"seeds given twice: {args.seeds}")
    if args.side_by_side and not args.video:
        raise ValueError("--side-by-side needs --video")
    if args.video:
        import imageio_ffmpeg  # noqa: F401  (a missing 'video' extra is reported before anything runs)
    if args.out.exists() and not args.out.is_dir():
        raise ValueError(f"--out {args.out} exists and is not a directory")
    check_header(args.out / EPISODES_CSV)
    jobs, not_run = plan_jobs(specs, tasks, list(args.seeds), args.episodes, scenarios,
                              out_dir=args.out, record_trace=args.traces)
    for spec in specs:
        if spec.kind == AGENT:
            check_agent(spec)
    return jobs, not_run


#: The report files of an evaluation folder (what a committed folder holds; traces and the store are not).
REPORT_FILES = ("episodes.csv", "skipped.csv", "summary.md", "*.png")


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.committed is not None and args.out.resolve() == args.committed.resolve():
        raise ValueError(f"--out {args.out} is the committed folder: work elsewhere and use --update-committed")
    if args.update_committed and args.committed is None:
        raise ValueError("--update-committed needs --committed DIR")
    jobs, not_run = prepare(args)  # a ValueError here: status 2, nothing written
    from agents.evaluation import run_jobs
    from agents.results import EPISODES_CSV

    try:
        report = run_jobs(jobs, args.out, workers=args.workers, progress=not args.no_progress, not_run=not_run)
    except KeyboardInterrupt:
        print(f"\ninterrupted: finished rows are kept in {args.out / EPISODES_CSV}; "
              "rerun the same command to resume", file=sys.stderr)
        return 130
    from agents.summary import write_summary

    scenarios = list(dict.fromkeys(j.scenario for j in jobs))
    notes = [f"this run: seeds {list(args.seeds)} x {args.episodes} episode(s); scenarios "
             f"{', '.join(args.scenario)} ({len(scenarios)} scenarios; drawn values per row in `scenario_values`)"]
    summary = write_summary(args.out, errors=report.errors, notes=notes)
    pngs = []
    if not args.no_plots:
        from agents.plots import plot_all

        pngs = plot_all(args.out)
    ran = report.written
    rate = f", {ran / report.seconds:.2f} episodes/s" if ran and report.seconds > 0 else ""
    print(f"{ran} episodes evaluated ({report.already_done} already in the CSV){rate}; "
          f"{len(report.skipped)} policy/task pairs skipped; "
          f"{sum(1 for n in not_run if n.get('scenario'))} policy/task/scenario triples not run (no effect); "
          f"{len(report.errors)} failed")
    print(f"wrote {args.out / EPISODES_CSV}, {summary}" + (f" and {len(pngs)} plots" if pngs else ""))
    for e in report.errors:
        print(f"FAILED {e['policy']} {e['task']} {e['scenario']} seed {e['seed']} episode {e['episode']}: "
              f"{e['error']}",
              file=sys.stderr)
    if args.video:
        record_all_videos(args, jobs)
    if args.committed is not None:
        from agents.experiments.committed_check import report_reproduction, update_committed

        report_reproduction(args.out, args.committed, REPORT_FILES,
                            keys={EPISODES_CSV: ("policy", "task", "seed", "episode", "scenario"),
                                  "skipped.csv": ("policy", "task", "scenario")},
                            ignore_columns=("wall_clock_s",))
        if args.update_committed:
            copied = update_committed(args.out, args.committed, REPORT_FILES)
            print(f"updated {len(copied)} file(s) in {args.committed}")
    return 1 if report.errors else 0


def record_all_videos(args: argparse.Namespace, jobs: list) -> None:
    """``--video``: episode 0 of every seed, per task and scenario (per policy unless ``--side-by-side``)."""
    from agents.video import record_videos

    specs = list(dict.fromkeys(j.spec for j in jobs))
    runs = dict.fromkeys((j.task, j.scenario, j.seed) for j in jobs)
    width, height = args.video_size
    for task, scenario, seed in runs:
        task_specs = [s for s in specs if any(j.spec == s and j.task == task for j in jobs)]
        for report in record_videos(task_specs, task, seed, 0, args.out / "videos", scenario=scenario,
                                    side_by_side=args.side_by_side, fps=args.video_fps, width=width,
                                    height=height, suffix=args.video_format):
            print(f"video {report.path} ({report.seconds:.1f} s, {report.frames} frames; "
                  f"{', '.join(report.endings)})")


if __name__ == "__main__":
    sys.exit(main())
