"""How every command line ends on bad input: status 2 and one line ``error: ...`` on stderr.

Bad input is a ``ValueError`` from anywhere below a command (an unknown name,
a value out of range, an unreadable or invalid config or YAML file: the
library raises ``ValueError`` naming the file or field) or an argparse usage
error (:class:`Parser`: an unknown option, a flag's value out of range,
:func:`at_least`). The command prints the message on one line, without a
traceback, and exits with :data:`EXIT_BAD_INPUT`, the status argparse uses for
its own usage errors. A missing optional dependency (the base install has no
torch, pandas or Ray) is reported the same way, naming the extra that brings
it (:data:`MODULE_EXTRAS`). :func:`check_not_committed` keeps a command's
outputs out of the committed folders ``results/`` and ``docs/``, which only
``--update-committed`` writes.
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable
from pathlib import Path

#: Exit status for bad input (as argparse's usage errors).
EXIT_BAD_INPUT = 2
#: Folders (relative to the current directory) that hold committed files: only --update-committed writes there.
COMMITTED_DIRS = ("results", "docs")
#: Top-level module -> the extra of pyproject.toml that installs it.
MODULE_EXTRAS = {
    "torch": "train", "stable_baselines3": "train", "tqdm": "train", "rich": "train", "tensorboard": "train",
    "pandas": "train", "matplotlib": "train", "rl_zoo3": "zoo", "ray": "study", "rliable": "study",
    "arch": "study", "scipy": "study", "imageio": "video", "imageio_ffmpeg": "video",
}

Main = Callable[[list[str] | None], int]


def one_line(message: str) -> str:
    """``message`` with every run of whitespace (newlines included) collapsed to one space."""
    return " ".join(message.split())


def missing_extra_message(command: str, exc: ModuleNotFoundError) -> str | None:
    """The one-line hint for a module of an extra that is not installed (``None`` for other modules)."""
    top = (exc.name or "").split(".")[0]
    extra = MODULE_EXTRAS.get(top)
    if extra is None:
        return None
    return (f"{command} needs {top}, which the '{extra}' extra installs: "
            f"pip install \"constrained-envs[{extra}]\" (or bash scripts/setup.sh in a clone)")


def exits_on_bad_input(main: Main) -> Main:
    """Wrap a command's ``main(argv) -> status``: a ``ValueError`` or a missing extra's module becomes
    ``error: <message>`` and status 2."""
    command = "constrained-" + main.__module__.rsplit(".", 1)[-1]

    @functools.wraps(main)
    def wrapper(argv: list[str] | None = None) -> int:
        try:
            return main(argv)
        except ValueError as exc:
            print(f"error: {one_line(str(exc)) or type(exc).__name__}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except ModuleNotFoundError as exc:
            message = missing_extra_message(command, exc)
            if message is None:
                raise
            print(f"error: {message}", file=sys.stderr)
            return EXIT_BAD_INPUT

    return wrapper


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line ``error: argument --flag: ...`` (status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"error: {one_line(message)} (see {self.prog} --help)\n")


def at_least(low: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer ``>= low`` (the error names the flag: ``argument --seed: ...``)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {value}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def positive_number(text: str) -> float:
    """An argparse ``type``: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def check_not_committed(path: Path, flag: str) -> None:
    """``ValueError`` when ``path`` lies in ``results/`` or ``docs/`` of the current directory (the committed
    folders, which only ``--update-committed`` writes)."""
    resolved = Path(path).resolve()
    for name in COMMITTED_DIRS:
        folder = (Path.cwd() / name).resolve()
        if resolved == folder or folder in resolved.parents:
            raise ValueError(f"{flag} {path} is inside {name}/, which holds committed files that only "
                             "--update-committed writes: work under runs/ (the default)")
