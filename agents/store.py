"""A small sqlite3 table store: rows keyed by a primary key, never held twice, safe for several writers.

One table per store, created on first open with the given columns and
primary key (the key columns ``NOT NULL``; no declared types, so each value
keeps its storage class: ``int``, ``float`` (IEEE double, exact), ``str`` or
``None``). :meth:`ResultStore.insert` is ``INSERT OR IGNORE``: a row whose key
exists is refused, whoever wrote it, so two processes writing the same file
cannot duplicate a row. Each insert is one transaction, committed (and
fsynced: ``synchronous=FULL``) when it returns; the file runs in WAL mode with
a busy timeout, so concurrent readers and writers wait for each other instead
of failing. WAL needs a local file system (not NFS). A connection belongs to
the thread that opened it.

Opening a file whose table has other columns or another key is a
``ValueError`` naming both. :meth:`ResultStore.export_csv` writes every row,
sorted by key, to a CSV atomically (temporary file + ``os.replace``) while
holding the write lock, so the last export always reflects every row
committed before it.
"""

from __future__ import annotations

import csv
import os
import re
import sqlite3
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: Seconds a connection waits for another's lock before ``sqlite3.OperationalError``.
BUSY_TIMEOUT_S = 60.0
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _quoted(name: str) -> str:
    return f'"{name}"'


def _check_identifier(what: str, name: str) -> None:
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ValueError(f"{what} {name!r} must be an identifier (letters, digits, underscore)")


def _value(column: str, v: Any) -> Any:
    """``v`` as an sqlite value: numpy scalars become Python ones, NaN becomes ``None`` (SQL NULL)."""
    if isinstance(v, np.generic):
        v = v.item()
    if v is None or isinstance(v, (int, str)):
        return v
    if isinstance(v, float):
        return None if v != v else v
    raise ValueError(f"column {column!r}: {type(v).__name__} {v!r} is not an int, float, str or None")


def _parsed(path: Path, line: int, column: str, text: str, is_text: bool) -> Any:
    if text == "":
        return None
    if is_text:
        return text
    try:
        return int(text) if re.match(r"^[-+]?\d+$", text) else float(text)
    except ValueError:
        raise ValueError(f"{path}, line {line}: column {column!r} holds {text!r}, not a number") from None


def stored_columns(path: str | Path, table: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """``(columns, key)`` of ``table`` in an existing store file (read-only), ``None`` if file or table is absent."""
    path = Path(path)
    if not path.is_file():
        return None
    con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=BUSY_TIMEOUT_S)
    try:
        return _table_layout(con, table)
    except sqlite3.DatabaseError as exc:
        raise ValueError(f"{path} is not a usable sqlite database: {exc}") from None
    finally:
        con.close()


def _table_layout(con: sqlite3.Connection, table: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    info = con.execute(f"PRAGMA table_info({_quoted(table)})").fetchall()  # (cid, name, type, notnull, dflt, pk)
    if not info:
        return None
    columns = tuple(r[1] for r in info)
    key = tuple(r[1] for r in sorted((r for r in info if r[5] > 0), key=lambda r: r[5]))
    return columns, key


class ResultStore:
    """One sqlite table of rows with a primary key (see the module docstring).

    ``columns`` in order; ``key`` a non-empty subset of them. Use as a context
    manager or call :meth:`close`.
    """

    def __init__(self, path: str | Path, table: str, columns: Sequence[str], key: Sequence[str]) -> None:
        _check_identifier("table", table)
        columns, key = tuple(columns), tuple(key)
        for c in columns:
            _check_identifier("column", c)
        if len(set(columns)) != len(columns):
            raise ValueError(f"columns {list(columns)} name a column twice")
        if not key or len(set(key)) != len(key) or not set(key) <= set(columns):
            raise ValueError(f"key {list(key)} must be distinct columns of {list(columns)}")
        self.path, self.table, self.columns, self.key = Path(path), table, columns, key
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # isolation_level=None: autocommit, so every statement outside BEGIN … COMMIT is its own transaction
        self._con = sqlite3.connect(str(self.path), timeout=BUSY_TIMEOUT_S, isolation_level=None)
        try:
            self._open()
        except sqlite3.DatabaseError as exc:
            self._con.close()
            raise ValueError(f"{self.path} is not a usable sqlite database: {exc}") from None
        except BaseException:
            self._con.close()
            raise

    def _open(self) -> None:
        mode = self._con.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise ValueError(f"{self.path}: sqlite refused WAL mode (got {mode!r}); is it on a network file system?")
        self._con.execute("PRAGMA synchronous=FULL")
        defs = [f"{_quoted(c)} NOT NULL" if c in self.key else _quoted(c) for c in self.columns]
        defs.append(f"PRIMARY KEY ({', '.join(map(_quoted, self.key))})")
        self._con.execute(f"CREATE TABLE IF NOT EXISTS {_quoted(self.table)} ({', '.join(defs)})")
        layout = _table_layout(self._con, self.table)
        if layout != (self.columns, self.key):
            raise ValueError(f"{self.path}: table {self.table!r} has columns {list(layout[0])} with key "
                             f"{list(layout[1])}, not the requested columns {list(self.columns)} with key "
                             f"{list(self.key)}; use another file")
        cols = ", ".join(map(_quoted, self.columns))
        self._insert_sql = (f"INSERT OR IGNORE INTO {_quoted(self.table)} ({cols}) "
                            f"VALUES ({', '.join('?' * len(self.columns))})")
        self._replace_sql = self._insert_sql.replace("INSERT OR IGNORE", "INSERT OR REPLACE", 1)
        self._select_sql = f"SELECT {cols} FROM {_quoted(self.table)} ORDER BY {', '.join(map(_quoted, self.key))}"

    def _values(self, row: Mapping[str, Any]) -> tuple[Any, ...]:
        missing = [c for c in self.columns if c not in row]
        unknown = sorted(set(row) - set(self.columns))
        if missing or unknown:
            raise ValueError(f"row for {self.table!r}: missing columns {missing}, unknown columns {unknown}")
        values = tuple(_value(c, row[c]) for c in self.columns)
        nulls = [c for c, v in zip(self.columns, values) if v is None and c in self.key]
        if nulls:
            raise ValueError(f"row for {self.table!r}: key columns {nulls} are empty")
        return values

    def insert(self, row: Mapping[str, Any]) -> bool:
        """Insert ``row`` (every column, no other) unless its key exists; committed when it returns.

        True if inserted, False if a row with that key was already there.
        """
        return self._con.execute(self._insert_sql, self._values(row)).rowcount == 1

    def replace(self, row: Mapping[str, Any]) -> None:
        """Insert ``row``, replacing the stored row with its key if there is one (still one row per key);
        committed when it returns. For a row that records progress, such as a session's running totals."""
        self._con.execute(self._replace_sql, self._values(row))

    def insert_many(self, rows: Iterable[Mapping[str, Any]]) -> int:
        """Insert ``rows`` in one transaction (keys already stored, or given twice, are skipped); returns
        how many were inserted. A bad row is a ``ValueError`` and nothing is inserted."""
        values = [self._values(r) for r in rows]
        self._con.execute("BEGIN IMMEDIATE")
        try:
            before = self._con.total_changes
            self._con.executemany(self._insert_sql, values)
            inserted = self._con.total_changes - before
            self._con.execute("COMMIT")
        except BaseException:
            self._con.execute("ROLLBACK")
            raise
        return inserted

    def __len__(self) -> int:
        return int(self._con.execute(f"SELECT COUNT(*) FROM {_quoted(self.table)}").fetchone()[0])

    def keys(self) -> set[tuple]:
        """The key tuples present (values in :attr:`key` order)."""
        cols = ", ".join(map(_quoted, self.key))
        return {tuple(r) for r in self._con.execute(f"SELECT {cols} FROM {_quoted(self.table)}")}

    def rows(self) -> list[tuple]:
        """Every row as a tuple of :attr:`columns`, sorted by key."""
        return self._con.execute(self._select_sql).fetchall()

    def frame(self):
        """Every row as a pandas DataFrame (columns in order, sorted by key, ``None`` → NaN)."""
        import pandas as pd

        df = pd.DataFrame.from_records(self.rows(), columns=list(self.columns))
        return df.astype(object).where(df.notna(), np.nan).infer_objects()

    def export_csv(self, path: str | Path) -> Path:
        """Write every row (header, then rows sorted by key; ``None`` → empty cell; floats as ``repr``,
        which reads back exactly) to ``path`` atomically, under the write lock. Returns ``path``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        self._con.execute("BEGIN IMMEDIATE")  # no insert between this snapshot and the rename
        try:
            with open(tmp, "w", newline="", encoding="utf-8") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(self.columns)
                w.writerows(["" if v is None else v for v in r] for r in self._con.execute(self._select_sql))
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
            self._con.execute("COMMIT")
        return path

    def import_csv(self, path: str | Path, text_columns: Sequence[str] = ()) -> int:
        """Insert the rows of a CSV written by :meth:`export_csv` (same columns, in order) whose keys are
        not stored; returns how many. Cells read back as written: empty → ``None``, ``text_columns`` as
        text, other cells as ``int`` when written as integers, else ``float`` (``repr`` is exact). A
        missing file has no rows; other columns are a ``ValueError`` naming the file."""
        path = Path(path)
        if not path.is_file():
            return 0
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f, strict=True)
            header = tuple(next(reader, ()))
            if header != tuple(self.columns):
                raise ValueError(f"{path} has columns {list(header)}, the store {self.path} {list(self.columns)}")
            rows = [{c: _parsed(path, reader.line_num, c, t, c in text_columns) for c, t in zip(header, cells)}
                    for cells in reader]
        return self.insert_many(rows)

    def close(self) -> None:
        self._con.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["BUSY_TIMEOUT_S", "ResultStore", "stored_columns"]
