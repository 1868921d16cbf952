"""Make the task GIFs of the documentation site and the README: each task's prior on the nominal task.

    .venv/bin/python scripts/docs_gifs.py [--out runs/docs_gifs] [--update-committed]

Writes ``<out>/<Task>.gif`` (320x240, 10 frames per second, the whole episode in real time) and says, file by
file, whether it matches the committed ``docs/images/``; only ``--update-committed`` copies them there.
"""

from __future__ import annotations

import sys
from pathlib import Path

from agents.cli.errors import Parser, check_not_committed, exits_on_bad_input

COMMITTED = Path("docs") / "images"


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="scripts/docs_gifs.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("runs") / "docs_gifs",
                   help="output folder (default runs/docs_gifs)")
    p.add_argument("--update-committed", action="store_true", help=f"copy the GIFs into {COMMITTED}/")
    args = p.parse_args(argv)
    check_not_committed(args.out, "--out")
    from agents.atomic import atomic_write_bytes
    from agents.video import task_gifs

    for report in task_gifs(args.out):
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
