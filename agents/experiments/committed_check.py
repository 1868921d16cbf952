"""Does a fresh run reproduce the committed results? A file-by-file comparison of two result folders.

:func:`compare_folders` compares every committed file of a result folder
with the fresh run's file of the same name:

* CSV tables (read as text with pandas, rows matched on their key columns
  when given, else by position; columns that are not results, such as
  wall-clock times, left out): *identical*, or the rows only in one of them
  and, per column, the cells that differ with the largest absolute and
  relative difference (numeric columns) or an example (text columns);
* every other file (Markdown, PNG, YAML): *identical* bytes or *differs*
  (for text files, how many lines differ).

The result is a :class:`FolderCheck` whose :meth:`~FolderCheck.lines` are
the report the main job and the study print and write to
``reproduction.md``. Nothing is tuned: identical means byte-for-byte (CSV:
cell-for-cell text) equal.
"""

from __future__ import annotations

import difflib
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from agents.atomic import atomic_write_bytes


@dataclass
class FileCheck:
    name: str
    status: str  # identical | differs | missing in the fresh run | only in the fresh run
    details: list[str] = field(default_factory=list)


@dataclass
class FolderCheck:
    fresh: Path
    committed: Path
    files: list[FileCheck]

    @property
    def reproduced(self) -> bool:
        return all(f.status == "identical" for f in self.files)

    def lines(self) -> list[str]:
        n_same = sum(f.status == "identical" for f in self.files)
        head = (f"Reproduction of `{self.committed}` by `{self.fresh}`: "
                + ("**reproduced** (every file identical)" if self.reproduced
                   else f"**not reproduced** ({n_same} of {len(self.files)} files identical)"))
        out = [head, ""]
        for f in self.files:
            out.append(f"- `{f.name}`: {f.status}")
            out += [f"  - {d}" for d in f.details]
        return out


def _read_csv(path: Path) -> pd.DataFrame:
    text = path.read_text()
    if not text.strip():
        return pd.DataFrame()
    return pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)


def compare_csv(fresh: Path, committed: Path, key: Sequence[str] = (), ignore_columns: Sequence[str] = ()
                ) -> list[str]:
    """Differences between two CSV files (empty list: identical cell for cell, ``ignore_columns`` aside)."""
    a, b = _read_csv(fresh), _read_csv(committed)
    a = a.drop(columns=[c for c in ignore_columns if c in a.columns])
    b = b.drop(columns=[c for c in ignore_columns if c in b.columns])
    if list(a.columns) != list(b.columns):
        return [f"columns differ: fresh {list(a.columns)}, committed {list(b.columns)}"]
    key = [k for k in key if k in a.columns]
    details = []
    if key:
        a, b = a.set_index(key), b.set_index(key)
        only_a, only_b = a.index.difference(b.index), b.index.difference(a.index)
        if len(only_a):
            details.append(f"{len(only_a)} row(s) only in the fresh run, e.g. {list(only_a[:2])}")
        if len(only_b):
            details.append(f"{len(only_b)} row(s) only in the committed file, e.g. {list(only_b[:2])}")
        common = a.index.intersection(b.index)
        a, b = a.loc[common].sort_index(), b.loc[common].sort_index()
    elif len(a) != len(b):
        return [f"{len(a)} rows in the fresh run, {len(b)} committed"]
    for col in a.columns:
        diff = a[col].to_numpy() != b[col].to_numpy()
        if not diff.any():
            continue
        x = pd.to_numeric(a[col][diff], errors="coerce").to_numpy(dtype=float)
        y = pd.to_numeric(b[col][diff], errors="coerce").to_numpy(dtype=float)
        if np.isfinite(x).all() and np.isfinite(y).all():
            d = np.abs(x - y)
            rel = d / np.maximum(np.abs(y), 1e-300)
            details.append(f"`{col}`: {int(diff.sum())} of {len(diff)} cells differ, max |Δ| {d.max():.3g}, "
                           f"max relative {rel.max():.3g}")
        else:
            i = int(np.flatnonzero(diff)[0])
            details.append(f"`{col}`: {int(diff.sum())} of {len(diff)} cells differ, e.g. "
                           f"{a[col].iloc[i]!r} vs {b[col].iloc[i]!r}")
    return details


def compare_file(fresh: Path, committed: Path) -> list[str]:
    """Differences between two non-CSV files (empty list: identical bytes)."""
    x, y = fresh.read_bytes(), committed.read_bytes()
    if x == y:
        return []
    try:
        a, b = x.decode().splitlines(), y.decode().splitlines()
    except UnicodeDecodeError:
        return [f"binary files differ ({len(x)} vs {len(y)} bytes)"]
    changed = sum(1 for line in difflib.unified_diff(b, a, lineterm="", n=0)
                  if line.startswith(("+", "-")) and not line.startswith(("+++", "---")))
    return [f"{changed} line(s) differ"]


def compare_folders(fresh: str | Path, committed: str | Path, patterns: Sequence[str],
                    keys: Mapping[str, Sequence[str]] | None = None, ignore_columns: Sequence[str] = ()
                    ) -> FolderCheck:
    """Compare the files matching ``patterns`` (globs relative to each folder) of ``committed`` and ``fresh``.

    ``keys`` maps a CSV file name to the columns that identify its rows; ``ignore_columns`` are CSV
    columns that are not results (wall-clock times)."""
    fresh, committed = Path(fresh), Path(committed)
    keys = dict(keys or {})

    def listing(root: Path) -> set[str]:
        return {str(p.relative_to(root)) for pat in patterns for p in root.glob(pat) if p.is_file()}

    ours, theirs = listing(fresh), listing(committed)
    files = []
    for name in sorted(theirs | ours):
        if name not in ours:
            files.append(FileCheck(name, "missing in the fresh run"))
        elif name not in theirs:
            files.append(FileCheck(name, "only in the fresh run"))
        else:
            if name.endswith(".csv"):
                details = compare_csv(fresh / name, committed / name, keys.get(Path(name).name, ()), ignore_columns)
            else:
                details = compare_file(fresh / name, committed / name)
            files.append(FileCheck(name, "differs" if details else "identical", details))
    return FolderCheck(fresh, committed, files)





def report_reproduction(fresh: str | Path, committed: str | Path, patterns: Sequence[str], **kwargs: Any
                        ) -> FolderCheck | None:
    """Compare ``fresh`` with ``committed`` (see :func:`compare_folders`), print the verdict and write
    ``<fresh>/reproduction.md``; ``None`` (and a message) when nothing is committed there."""
    fresh, committed = Path(fresh), Path(committed)
    if not committed.is_dir():
        print(f"no committed results at {committed} to compare with")
        return None
    check = compare_folders(fresh, committed, patterns, **kwargs)
    text = "\n".join(check.lines()) + "\n"
    (fresh / "reproduction.md").write_text(text)
    print(text, end="")
    return check


def update_committed(fresh: str | Path, committed: str | Path, patterns: Sequence[str]) -> list[Path]:
    """Copy the files of ``fresh`` matching ``patterns`` over ``committed`` (each file atomically,
    :func:`agents.atomic.atomic_write_bytes`); committed files that the fresh run no longer makes are
    removed. Returns the copies."""
    fresh, committed = Path(fresh), Path(committed)
    wanted = sorted({p for pat in patterns for p in fresh.glob(pat) if p.is_file()})
    keep = {p.relative_to(fresh) for p in wanted}
    if committed.is_dir():
        for old in [p for pat in patterns for p in committed.glob(pat) if p.is_file()]:
            if old.relative_to(committed) not in keep:
                old.unlink()
    out = []
    for src in wanted:
        out.append(atomic_write_bytes(committed / src.relative_to(fresh), src.read_bytes()))
    return out

__all__ = ["FileCheck", "FolderCheck", "compare_csv", "compare_file", "compare_folders", "report_reproduction",
           "update_committed"]
