"""Make the episode videos of the documentation site: per task its prior alone, and for the trained tasks the
prior, its residual SAC and a pure SAC side by side on one episode.

    .venv/bin/python scripts/docs_videos.py [--agents main|study] [--runs DIR] [--out runs/docs_videos]
                                            [--update-committed]

For every task (the Panda's too, with the ``panda`` extra) one MP4 (real time, 640x480) of its paper
controller (default gains) alone, and for each
trained task (WallPolish, CircleConstraint, FineMotion) one MP4 of three 320x240 panels: the prior, the
residual SAC trained on it and the pure SAC, on the same episode (the `control` scenario, seed 0, episode 0;
training seed 0 of each agent). ``--agents main`` takes the agents of the main job (``bash scripts/main.sh``:
SAC through SBX, run directories in ``<--runs>/runs/``, default ``runs/main/fresh``); ``--agents study``
those of the fair study (``constrained-study fair``, default ``runs/study/fair``). Says, file by file,
whether each matches the committed ``docs/videos/`` (byte for byte: the same code and models on the same
machine); only ``--update-committed`` copies them there.
"""

from __future__ import annotations

import sys
from pathlib import Path

from agents.cli.errors import Parser, check_not_committed, exits_on_bad_input

COMMITTED = Path("docs") / "videos"
TRAINED_TASKS = ("WallPolish", "CircleConstraint", "FineMotion")
#: Per source of agents: the default working folder, and the residual and pure SAC run of a task (seed 0)
#: inside its ``runs/`` folder.
SOURCES = {
    "main": (Path("runs") / "main" / "fresh",
             lambda task, prior: (f"residual_sbx_sac/{task}_0", f"sbx_sac/{task}_0")),
    "study": (Path("runs") / "study" / "fair",
              lambda task, prior: (f"residual_sac/{task}_{prior}_0", f"sac/{task}_0")),
}


def _trained_runs(source: str, runs: Path, task: str, prior: str) -> list[Path]:
    """The residual and the pure SAC run directory of ``task`` (an error naming what is missing)."""
    dirs = [runs / "runs" / name for name in SOURCES[source][1](task, prior)]
    missing = [str(d) for d in dirs if not (d / "model.zip").is_file()]
    if missing:
        made_by = "bash scripts/main.sh" if source == "main" else "constrained-study fair"
        raise ValueError(f"--runs: no trained agent at {missing}: run `{made_by}` first (or give --runs)")
    return dirs


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="scripts/docs_videos.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--agents", choices=sorted(SOURCES), default="main",
                   help="where the trained agents come from: the main job or the fair study (default main)")
    p.add_argument("--runs", type=Path, default=None,
                   help="that job's working folder (default runs/main/fresh or runs/study/fair)")
    p.add_argument("--out", type=Path, default=Path("runs") / "docs_videos",
                   help="output folder (default runs/docs_videos)")
    p.add_argument("--update-committed", action="store_true", help=f"copy the videos into {COMMITTED}/")
    args = p.parse_args(argv)
    check_not_committed(args.out, "--out")
    from agents.atomic import atomic_write_bytes
    from agents.specs import parse_policy
    from agents.video import TASK_PRIORS, pictured_tasks, record_videos

    runs = args.runs if args.runs is not None else SOURCES[args.agents][0]
    reports = []
    for task in pictured_tasks():
        prior = parse_policy(TASK_PRIORS[task])
        reports += record_videos([prior], task, 0, 0, args.out, scenario="control", width=640, height=480)
        if task in TRAINED_TASKS:
            specs = [prior] + [parse_policy(str(r)) for r in _trained_runs(args.agents, runs, task,
                                                                              TASK_PRIORS[task])]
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
