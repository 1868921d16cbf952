"""Atomic file writes: a temporary name in the same directory, fsync, ``os.replace``.

A process killed mid-write leaves the previous file (or none) and a
``.<name>.<pid>.tmp`` temporary, never a truncated file under the final name.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

#: Glob of the temporaries :func:`atomic_write` leaves behind when killed.
TEMPORARY_GLOB = ".*.tmp"


def temporary_path(path: Path) -> Path:
    """``<dir>/.<name>.<pid>.tmp``: the temporary name of ``path`` for this process."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(f)`` on a temporary binary file, fsync it, rename it to ``path`` and fsync the directory.

    If ``write`` raises, ``path`` is untouched and the temporary removed. Returns ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path(path)
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)  # the rename itself survives a crash
    finally:
        os.close(fd)
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_write`)."""
    return atomic_write(path, lambda f: f.write(data))


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_write`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def remove_temporaries(directory: str | Path) -> int:
    """Delete the temporaries killed writers left in ``directory`` (not recursive); returns how many."""
    d = Path(directory)
    n = 0
    if d.is_dir():
        for p in d.glob(TEMPORARY_GLOB):
            p.unlink(missing_ok=True)
            n += 1
    return n


__all__ = ["TEMPORARY_GLOB", "atomic_write", "atomic_write_bytes", "atomic_write_text", "remove_temporaries",
           "temporary_path"]
