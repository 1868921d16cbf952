"""Make the episode videos of the documentation site: per task, its prior, residual SAC and pure SAC side by side.

    .venv/bin/python scripts/docs_videos.py [--study-out runs/study/fair] [--out runs/docs_videos] [--update-committed]

For each study task (WallPolish, CircleConstraint, FineMotion) one MP4 (real time, three 320x240 panels)
of the same episode (the `control` scenario, seed 0, episode 0) driven by the task's paper controller
(default gains), the fair study's residual SAC on it and its pure SAC (training seed 0 of each; their run
directories are in ``--study-out``, made by ``constrained-study fair``); and one MP4 per task of the prior
alone (no trained agent needed). Says, file by file, whether each matches the committed ``docs/videos/``
(byte for byte: the same code and models on the same machine); only ``--update-committed`` copies them there.
"""

from __future__ import annotations

import sys
from pathlib import Path

from agents.cli.errors import Parser, check_not_committed, exits_on_bad_input

COMMITTED = Path("docs") / "videos"
TASKS = ("WallPolish", "CircleConstraint", "FineMotion")
#: The residual SAC run of each task in the fair study (its paper controller as the prior), seed 0.
RESIDUAL_RUNS = {"WallPolish": "residual_sac/WallPolish_parra_vega_force_0",
                 "CircleConstraint": "residual_sac/CircleConstraint_su_stepanenko_0",
                 "FineMotion": "residual_sac/FineMotion_parra_vega_fine_0"}


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="scripts/docs_videos.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--study-out", type=Path, default=Path("runs") / "study" / "fair",
                   help="the fair study's working folder, with its run directories (default runs/study/fair)")
    p.add_argument("--out", type=Path, default=Path("runs") / "docs_videos",
                   help="output folder (default runs/docs_videos)")
    p.add_argument("--update-committed", action="store_true", help=f"copy the videos into {COMMITTED}/")
    args = p.parse_args(argv)
    check_not_committed(args.out, "--out")
    from agents.atomic import atomic_write_bytes
    from agents.specs import parse_policy
    from agents.video import TASK_PRIORS, record_videos

    reports = []
    for task in TASKS:
        prior = parse_policy(TASK_PRIORS[task])
        runs = [args.study_out / "runs" / RESIDUAL_RUNS[task], args.study_out / "runs" / "sac" / f"{task}_0"]
        missing = [str(r) for r in runs if not (r / "model.zip").is_file()]
        if missing:
            raise ValueError(f"no trained agent at {missing}: run constrained-study fair first (or give --study-out)")
        specs = [prior] + [parse_policy(str(r)) for r in runs]
        reports += record_videos([prior], task, 0, 0, args.out, scenario="control", width=640, height=480)
        reports += record_videos(specs, task, 0, 0, args.out, scenario="control", side_by_side=True,
                                 width=320, height=240)
    for report in reports:
        committed = COMMITTED / report.path.name
        same = committed.is_file() and committed.read_bytes() == report.path.read_bytes()
        print(f"{report.path} ({report.frames} frames, {report.path.stat().st_size / 1e3:.0f} kB): "
              f"{'identical to' if same else 'differs from'} {committed}")
        if args.update_committed:
            COMMITTED.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(committed, report.path.read_bytes())
    return 0


if __name__ == "__main__":
    sys.exit(main())
