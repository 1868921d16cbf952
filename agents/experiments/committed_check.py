"""Does a fresh run reproduce the committed results? A file-by-file comparison with three verdicts.

:func:`compare_folders` compares every committed file of a result folder
with the fresh run's file of the same name, and gives each file (and each
CSV column) one of three verdicts:

* **identical**: the same bytes (CSV: the same text in every cell);
* **reproduced within tolerance**: CSV cells that differ do so by no more
  than the tolerance declared for their column
  (:mod:`agents.experiments.tolerances`; the report shows the largest
  absolute and relative deviation beside it); Markdown reports differ only
  in numbers that move by one unit of their last printed digit; a figure's
  PNG bytes may differ when the data it draws (its ``<name>.csv``,
  :mod:`agents.figure_data`) reproduces;
* **differs**: anything else (a cell beyond its tolerance or in a column
  without one, rows or files only on one side, changed text).

Trained agents (``agents=``, e.g. :class:`~agents.experiments.agent_check.MainJobAgents`)
are taken out of the cell comparison when their rows are not identical and
judged statistically over training seeds (:mod:`agents.experiments.agent_check`).
:attr:`FolderCheck.passed` is what ``--check`` gates on: no file differs.
"""

from __future__ import annotations

import difflib
import io
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from agents.atomic import atomic_write_bytes, atomic_write_text
from agents.experiments.agent_check import DIFFERS as AGENT_DIFFERS
from agents.experiments.agent_check import NOT_JUDGED, MainJobAgents, SeedScoredAgents
from agents.experiments.tolerances import FIGURE_IGNORED, FIGURE_JUDGED, Tolerance, tolerance_for
from agents.figure_data import FIGURE_KEY, data_path

IDENTICAL = "identical"
WITHIN = "reproduced within tolerance"
DIFFERS = "differs"
MISSING = "missing in the fresh run"
EXTRA = "only in the fresh run"
FAILING = (DIFFERS, MISSING, EXTRA)


@dataclass
class FileCheck:
    name: str
    status: str  # IDENTICAL | WITHIN | DIFFERS | MISSING | EXTRA
    details: list[str] = field(default_factory=list)


@dataclass
class FolderCheck:
    fresh: Path
    committed: Path
    files: list[FileCheck]

    @property
    def reproduced(self) -> bool:
        """Every file identical (the stronger statement, which holds on one machine)."""
        return all(f.status == IDENTICAL for f in self.files)

    @property
    def passed(self) -> bool:
        """No file differs beyond tolerance (what ``--check`` gates on)."""
        return not any(f.status in FAILING for f in self.files)

    def verdict(self) -> str:
        n = len(self.files)
        counts = {s: sum(f.status == s for f in self.files) for s in (IDENTICAL, WITHIN)}
        if self.reproduced:
            return "**reproduced** (every file identical)"
        if self.passed:
            return (f"**reproduced within tolerance** ({counts[IDENTICAL]} of {n} files identical, "
                    f"{counts[WITHIN]} within tolerance)")
        bad = sum(f.status in FAILING for f in self.files)
        return (f"**not reproduced** ({bad} of {n} files differ; {counts[IDENTICAL]} identical, "
                f"{counts[WITHIN]} within tolerance)")

    def lines(self) -> list[str]:
        out = [f"Reproduction of `{self.committed}` by `{self.fresh}`: {self.verdict()}", ""]
        for f in self.files:
            out.append(f"- `{f.name}`: {f.status}")
            out += [f"  - {d}" for d in f.details]
        return out


def _read_csv(path: Path) -> pd.DataFrame:
    text = path.read_text()
    if not text.strip():
        return pd.DataFrame()
    return pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)


def _column_detail(col: str, a: pd.Series, b: pd.Series, tol: Tolerance | None) -> tuple[str, str] | None:
    """(status, detail) of one column whose cells are text, or None when every cell is the same."""
    diff = a.to_numpy() != b.to_numpy()
    if not diff.any():
        return None
    n, k = len(diff), int(diff.sum())
    x = pd.to_numeric(a[diff], errors="coerce").to_numpy(dtype=float)
    y = pd.to_numeric(b[diff], errors="coerce").to_numpy(dtype=float)
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        i = int(np.flatnonzero(diff)[0])
        return DIFFERS, f"`{col}`: {k} of {n} cells differ, e.g. {a.iloc[i]!r} vs {b.iloc[i]!r}"
    d = np.abs(x - y)
    rel = d / np.maximum(np.abs(y), 1e-300)
    shown = f"max |Δ| {d.max():.3g}, max relative {rel.max():.3g}"
    if tol is None:
        return DIFFERS, f"`{col}`: {k} of {n} cells differ ({shown}; no tolerance declared: must be identical)"
    beyond = int(np.count_nonzero(d > tol.abs + tol.rel * np.abs(y)))
    if beyond:
        return DIFFERS, (f"`{col}`: {k} of {n} cells differ, {beyond} beyond tolerance ({shown}; "
                         f"tolerance {tol.describe()})")
    return WITHIN, f"`{col}`: {k} of {n} cells differ, all within tolerance ({shown}; tolerance {tol.describe()})"


def _align(a: pd.DataFrame, b: pd.DataFrame, key: Sequence[str]) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    """Rows of ``a`` and ``b`` matched on ``key`` (or by position), and the notes on unmatched rows."""
    key = [k for k in key if k in a.columns]
    if not key:
        if len(a) != len(b):
            return a.iloc[:0], b.iloc[:0], [f"{len(a)} rows in the fresh run, {len(b)} committed"]
        return a.reset_index(drop=True), b.reset_index(drop=True), []
    a, b = a.set_index(key), b.set_index(key)
    notes = []
    only_a, only_b = a.index.difference(b.index), b.index.difference(a.index)
    if len(only_a):
        notes.append(f"{len(only_a)} row(s) only in the fresh run, e.g. {list(only_a[:2])}")
    if len(only_b):
        notes.append(f"{len(only_b)} row(s) only in the committed file, e.g. {list(only_b[:2])}")
    common = a.index.intersection(b.index)
    return a.loc[common].sort_index(), b.loc[common].sort_index(), notes


def compare_tables(a: pd.DataFrame, b: pd.DataFrame, key: Sequence[str] = (),
                   tolerances: Mapping[str, Tolerance] | None = None) -> tuple[str, list[str]]:
    """(status, details) of a fresh table ``a`` against the committed ``b`` (text cells). Columns use
    ``tolerances`` when given, else :func:`~agents.experiments.tolerances.tolerance_for`."""
    if list(a.columns) != list(b.columns):
        return DIFFERS, [f"columns differ: fresh {list(a.columns)}, committed {list(b.columns)}"]
    a, b, notes = _align(a, b, key)
    status = DIFFERS if notes else IDENTICAL
    details = list(notes)
    for col in a.columns:
        tol = tolerances.get(col) if tolerances is not None else tolerance_for(col)
        found = _column_detail(col, a[col], b[col], tol)
        if found is not None:
            details.append(found[1])
            status = DIFFERS if DIFFERS in (status, found[0]) else WITHIN
    return status, details


def _drop(df: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    return df.drop(columns=[c for c in columns if c in df.columns])


def compare_csv(fresh: Path, committed: Path, key: Sequence[str] = (), ignore_columns: Sequence[str] = (),
                agents: MainJobAgents | SeedScoredAgents | None = None,
                tolerances: Mapping[str, Tolerance] | None = None
                ) -> tuple[str, list[str]]:
    """(status, details) of two CSV files (``ignore_columns`` left out; see :func:`compare_tables`).

    With ``agents``, the agent rows are judged statistically unless they are identical."""
    a, b = _drop(_read_csv(fresh), ignore_columns), _drop(_read_csv(committed), ignore_columns)
    if agents is None or agents.kind_column not in a.columns or agents.kind_column not in b.columns:
        return compare_tables(a, b, key, tolerances)
    ia, ib = agents.is_agent(a), agents.is_agent(b)
    status, details = compare_tables(a[~ia], b[~ib], key, tolerances)
    agent_status, agent_details = compare_tables(a[ia], b[ib], key, tolerances)
    if agent_status == IDENTICAL:
        return status, details
    verdicts = agents.judge(a, b)
    lines = [f"trained agents (rows not identical: judged over training seeds): {v.line()}" for v in verdicts]
    if any(v.status == AGENT_DIFFERS for v in verdicts):
        status = DIFFERS
    elif status == IDENTICAL:
        status = WITHIN
    if any(v.status == NOT_JUDGED for v in verdicts):
        lines.append("trained agents not judged where the committed run has one training seed: train more seeds "
                     "(e.g. `--budget full`) for a statistical check")
    return status, details + lines


_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _last_digit_unit(token: str) -> float:
    """One unit of the last printed digit of a number token (``0.0123`` -> 1e-4, ``1.5e-3`` -> 1e-4)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def _text_lines_within(a: str, b: str) -> bool:
    """True when lines ``a`` (fresh) and ``b`` (committed) differ only in numbers that move by at most one
    unit of their last printed digit."""
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    for x, y in zip(_NUMBER.findall(a), _NUMBER.findall(b)):
        # the finer of the two units: a %g format drops trailing zeros ("0.12" is 0.120)
        if x != y and abs(float(x) - float(y)) > 1.0001 * min(_last_digit_unit(x), _last_digit_unit(y)):
            return False
    return True


def compare_file(fresh: Path, committed: Path) -> tuple[str, list[str]]:
    """(status, details) of two non-CSV files: identical bytes; text whose numbers moved by one unit of
    their last digit (within tolerance); else differs (how many lines)."""
    x, y = fresh.read_bytes(), committed.read_bytes()
    if x == y:
        return IDENTICAL, []
    try:
        a, b = x.decode().splitlines(), y.decode().splitlines()
    except UnicodeDecodeError:
        return DIFFERS, [f"binary files differ ({len(x)} vs {len(y)} bytes)"]
    if len(a) == len(b) and all(p == q or _text_lines_within(p, q) for p, q in zip(a, b)):
        moved = sum(p != q for p, q in zip(a, b))
        return WITHIN, [f"{moved} line(s) differ only by one unit of a number's last printed digit"]
    changed = sum(1 for line in difflib.unified_diff(b, a, lineterm="", n=0)
                  if line.startswith(("+", "-")) and not line.startswith(("+++", "---")))
    return DIFFERS, [f"{changed} line(s) differ"]


def compare_figure(fresh: Path, committed: Path) -> tuple[str, list[str]]:
    """(status, details) of a figure: identical PNG bytes, else the data it draws (:mod:`agents.figure_data`)
    within :data:`~agents.experiments.tolerances.FIGURE_TOLERANCE`; bytes only when the committed figure
    has no data file."""
    if fresh.read_bytes() == committed.read_bytes():
        return IDENTICAL, []
    fd, cd = data_path(fresh), data_path(committed)
    if not cd.is_file():
        return DIFFERS, [f"PNG bytes differ and no committed data file {cd.name} to judge the figure by"]
    if not fd.is_file():
        return DIFFERS, [f"PNG bytes differ and the fresh run wrote no data file {fd.name}"]
    status, details = compare_tables(_drop(_read_csv(fd), FIGURE_IGNORED), _drop(_read_csv(cd), FIGURE_IGNORED),
                                     FIGURE_KEY, FIGURE_JUDGED)
    return (WITHIN if status == IDENTICAL else status), [f"PNG bytes differ; judged by its data `{cd.name}`",
                                                         *details]


def _listing(root: Path, patterns: Sequence[str]) -> set[str]:
    """Files of ``root`` matching ``patterns``, with the data file of every figure (PNG) among them."""
    found = {p for pat in patterns for p in root.glob(pat) if p.is_file()}
    found |= {data_path(p) for p in found if p.suffix == ".png" and data_path(p).is_file()}
    return {str(p.relative_to(root)) for p in found}


def compare_folders(fresh: str | Path, committed: str | Path, patterns: Sequence[str],
                    keys: Mapping[str, Sequence[str]] | None = None, ignore_columns: Sequence[str] = (),
                    agents: MainJobAgents | SeedScoredAgents | None = None) -> FolderCheck:
    """Compare the files matching ``patterns`` (globs relative to each folder) of ``committed`` and ``fresh``.

    ``keys`` maps a CSV file name to the columns that identify its rows; ``ignore_columns`` are CSV
    columns that are not results (wall-clock times); ``agents`` judges the trained agents of its file
    statistically. A figure's data file is compared with its PNG (:func:`compare_figure`)."""
    fresh, committed = Path(fresh), Path(committed)
    keys = dict(keys or {})
    ours, theirs = _listing(fresh, patterns), _listing(committed, patterns)
    figure_data = {str(Path(n).with_suffix(".csv")) for n in ours | theirs if n.endswith(".png")}
    files = []
    for name in sorted(theirs | ours):
        if name in figure_data:
            continue  # judged with its figure
        if name not in ours:
            files.append(FileCheck(name, MISSING))
            continue
        if name not in theirs:
            files.append(FileCheck(name, EXTRA))
            continue
        if name.endswith(".png"):
            status, details = compare_figure(fresh / name, committed / name)
        elif name.endswith(".csv"):
            file_agents = agents if agents is not None and Path(name).name == agents.file else None
            status, details = compare_csv(fresh / name, committed / name, keys.get(Path(name).name, ()),
                                          ignore_columns, file_agents)
        else:
            status, details = compare_file(fresh / name, committed / name)
        files.append(FileCheck(name, status, details))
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
    atomic_write_text(fresh / "reproduction.md", text)
    print(text, end="")
    return check


def update_committed(fresh: str | Path, committed: str | Path, patterns: Sequence[str]) -> list[Path]:
    """Copy the files of ``fresh`` matching ``patterns`` (and each figure's data file) over ``committed``
    (each file atomically, :func:`agents.atomic.atomic_write_bytes`); committed files that the fresh run no
    longer makes are removed. Returns the copies."""
    fresh, committed = Path(fresh), Path(committed)
    keep = _listing(fresh, patterns)
    if committed.is_dir():
        for old in _listing(committed, patterns) - keep:
            (committed / old).unlink()
    return [atomic_write_bytes(committed / name, (fresh / name).read_bytes()) for name in sorted(keep)]


__all__ = ["DIFFERS", "IDENTICAL", "WITHIN", "FileCheck", "FolderCheck", "compare_csv", "compare_figure",
           "compare_file", "compare_folders", "compare_tables", "report_reproduction", "update_committed"]
