"""How every command line ends on bad input: status 2 and one line ``error: ...`` on stderr.

Bad input is a ``ValueError`` from anywhere below a command (an unknown name,
a value out of range, an unreadable or invalid config or YAML file: the
library raises ``ValueError`` naming the file or field). The command prints
the message on one line, without a traceback, and exits with
:data:`EXIT_BAD_INPUT`, the status argparse uses for its own usage errors.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable

#: Exit status for bad input (as argparse's usage errors).
EXIT_BAD_INPUT = 2

Main = Callable[[list[str] | None], int]


def one_line(message: str) -> str:
    """``message`` with every run of whitespace (newlines included) collapsed to one space."""
    return " ".join(message.split())


def exits_on_bad_input(main: Main) -> Main:
    """Wrap a command's ``main(argv) -> status``: a ``ValueError`` becomes ``error: <message>`` and status 2."""

    @functools.wraps(main)
    def wrapper(argv: list[str] | None = None) -> int:
        try:
            return main(argv)
        except ValueError as exc:
            print(f"error: {one_line(str(exc)) or type(exc).__name__}", file=sys.stderr)
            return EXIT_BAD_INPUT

    return wrapper
