"""The tidy results table: one row per evaluated episode, in a store that cannot hold a row twice; traces.

Columns (:data:`CSV_COLUMNS`, in this order; SI units as in
:mod:`constrained_envs.metrics`):

===============================  ==============================================
column                           meaning
===============================  ==============================================
policy                           baseline name (``pd``, ``parra_vega_force@paper``)
                                 or agent label ``<algo dir>/<run dir>``
policy_kind                      ``baseline`` or ``agent``
task                             task name (``WallPolish``, …)
env_id                           Gymnasium ID (``constrained_envs/WallPolish-v0``)
seed, episode                    the episode used ``reset(seed=seed·1000 + episode)``
scenario                         scenario name (``nominal``, ``friction_0.3``, …;
                                 :func:`constrained_envs.scenarios.scenario_names`)
scenario_values                  the scenario's values drawn for the episode:
                                 ``episode_metrics["scenario_values"]``, a flat
                                 ``{"section.field": value}`` dict (SI units, see
                                 :mod:`constrained_envs.scenarios`; always holds
                                 the controllers' ``model_error.*``) as compact
                                 JSON with sorted keys, e.g.
                                 ``{"contact.friction":0.3,"model_error.m1":0.25}``
physics_steps … chattering       :data:`constrained_envs.metrics.METRIC_COLUMNS`
                                 (empty cell = not applicable)
steps, return, termination       env steps, undiscounted return, termination reason
wall_clock_s                     seconds of the rollout (reset to last step)
===============================  ==============================================

Rows live in ``<out>/results.sqlite`` (:class:`agents.store.ResultStore`, table
``episodes``, primary key :data:`KEY_COLUMNS`): a row whose key is there is
refused, so evaluations running at the same time into one folder, or a resumed
one, never write a row twice, and each row is committed when
:meth:`ResultsWriter.write` returns (a killed run keeps every finished row).
``episodes.csv`` is exported from the store (sorted by key, floats exact,
written atomically) when a writer closes and every :data:`EXPORT_INTERVAL_S`
while it runs; it is what readers (:func:`read_episodes`, the summary, the
plots) and the repository use. On open, the rows of ``episodes.csv`` whose keys
the store lacks are imported (all of them for a committed result folder without
its store, or one written before the store existed; keys given twice keep their
first row), so such a folder resumes and a CSV updated elsewhere loses nothing;
files written before the ``scenario_values`` column get it empty. The store is
the record: to redo episodes, delete them from both (or use a new folder). A line of an
``episodes.csv`` that is not a row of these columns is a ``ValueError`` naming
the file and line (a last line without its newline, left by a writer killed
mid-line before the store existed, is ignored). Traces (optional) are one
compressed ``.npz`` per episode under ``traces/``, written to a temporary file
and moved into place.
"""

from __future__ import annotations

import csv
import io
import re
import sys
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_write, atomic_write_text, remove_temporaries
from agents.store import ResultStore, stored_columns
from constrained_envs.metrics import METRIC_COLUMNS

ID_COLUMNS = ("policy", "policy_kind", "task", "env_id", "seed", "episode", "scenario")
#: The drawn scenario values (JSON), after the identifiers; not part of the key.
SCENARIO_VALUES_COLUMN = "scenario_values"
TAIL_COLUMNS = ("steps", "return", "termination", "wall_clock_s")
CSV_COLUMNS = ID_COLUMNS + (SCENARIO_VALUES_COLUMN,) + tuple(METRIC_COLUMNS) + TAIL_COLUMNS
#: The columns of files written before ``scenario_values`` (read with that column empty).
LEGACY_COLUMNS = ID_COLUMNS + tuple(METRIC_COLUMNS) + TAIL_COLUMNS
KEY_COLUMNS = ("policy", "task", "seed", "episode", "scenario")
#: Text columns; every other column is a number (or empty).
STRING_COLUMNS = ("policy", "policy_kind", "task", "env_id", "scenario", SCENARIO_VALUES_COLUMN, "termination")
EPISODES_CSV = "episodes.csv"
RESULTS_DB = "results.sqlite"
RESULTS_TABLE = "episodes"
#: Seconds between two exports of ``episodes.csv`` while a writer runs (:meth:`ResultsWriter.export_due`).
EXPORT_INTERVAL_S = 30.0
SKIPPED_CSV = "skipped.csv"
TRACE_DIR = "traces"

Key = tuple[str, str, int, int, str]
_INTEGER = re.compile(r"^[-+]?\d+$")


def row_key(row: Mapping[str, Any]) -> Key:
    """The identity of a row: (policy, task, seed, episode, scenario)."""
    return (str(row["policy"]), str(row["task"]), int(row["seed"]), int(row["episode"]), str(row["scenario"]))


# --- episodes.csv ------------------------------------------------------------------------------
def _header(path: Path) -> tuple[str, ...] | None:
    """The complete header line of ``path`` (None if empty, missing or truncated)."""
    if not path.exists() or path.stat().st_size == 0:
        return None
    with open(path, newline="", encoding="utf-8") as f:
        first = f.readline()
    if not first.endswith("\n"):
        return None  # only a truncated header
    return tuple(next(csv.reader([first])))


def _other_columns(what: str, columns: tuple[str, ...]) -> ValueError:
    extra, lacking = sorted(set(columns) - set(CSV_COLUMNS)), sorted(set(CSV_COLUMNS) - set(columns))
    return ValueError(f"{what} was written with other columns (extra {extra}, lacking {lacking}, or another order); "
                      "use a new output directory")


def _cell(path: Path, line: int, column: str, text: str) -> Any:
    if text == "":
        return None
    if column in STRING_COLUMNS:
        return text
    try:
        return int(text) if _INTEGER.match(text) else float(text)
    except ValueError:
        raise ValueError(f"{path}, line {line}: column {column!r} holds {text!r}, not a number") from None


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of an episodes CSV as dicts of :data:`CSV_COLUMNS` (``None`` for empty cells; numbers as
    ``int`` when written as integers, else ``float``, so they write back unchanged).

    A missing or empty file has no rows; a last line without its newline is ignored. A header that is
    neither :data:`CSV_COLUMNS` nor :data:`LEGACY_COLUMNS`, or a line that is not a row of it, is a
    ``ValueError`` naming the file and line.
    """
    path = Path(path)
    data = path.read_bytes() if path.exists() else b""
    data = data[: data.rfind(b"\n") + 1]  # a line cut by a killed write (or a file without newline) is not a row
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ValueError(f"{path}, line {line}: not UTF-8 text") from None
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    try:
        header = tuple(next(reader, ()))
        if not header:
            return []
        if header not in (CSV_COLUMNS, LEGACY_COLUMNS):
            raise _other_columns(str(path), header)
        rows = []
        for cells in reader:
            line = reader.line_num
            if len(cells) != len(header):
                raise ValueError(f"{path}, line {line}: {len(cells)} fields, the header has {len(header)}")
            row = {c: _cell(path, line, c, t) for c, t in zip(header, cells)}
            for c in ("seed", "episode"):
                if not isinstance(row[c], int):
                    raise ValueError(f"{path}, line {line}: {c} must be an integer, got {row[c]!r}")
            rows.append({c: row.get(c) for c in CSV_COLUMNS})
    except csv.Error as exc:
        raise ValueError(f"{path}, line {reader.line_num}: {exc}") from None
    return rows


def read_episodes(path: str | Path):
    """The rows of an episodes CSV (:func:`read_rows`) as a pandas DataFrame of :data:`CSV_COLUMNS`;
    empty cells are NaN, text columns are objects, the others numbers."""
    import pandas as pd

    df = pd.DataFrame.from_records(read_rows(path), columns=list(CSV_COLUMNS))
    for c in CSV_COLUMNS:
        if c in STRING_COLUMNS:
            df[c] = df[c].astype(object).where(df[c].notna(), np.nan)
        else:
            df[c] = pd.to_numeric(df[c])
    return df


def check_header(path: str | Path) -> None:
    """Raise ``ValueError`` if the results folder of ``path`` (its ``episodes.csv``) cannot be resumed.

    That is: a CSV header other than :data:`CSV_COLUMNS` or :data:`LEGACY_COLUMNS`, a line of the
    CSV that is not a row (named by file and line), or a store (``results.sqlite``) with other
    columns. Writes nothing.
    """
    path = Path(path)
    header = _header(path)
    if header is not None and header not in (CSV_COLUMNS, LEGACY_COLUMNS):
        raise _other_columns(str(path), header)
    layout = stored_columns(path.with_name(RESULTS_DB), RESULTS_TABLE)
    if layout is not None and layout != (CSV_COLUMNS, KEY_COLUMNS):
        raise _other_columns(str(path.with_name(RESULTS_DB)), layout[0])
    read_rows(path)


class ResultsWriter:
    """The writer of one results folder: rows into ``results.sqlite``, ``episodes.csv`` exported from it.

    ``path`` is the folder's ``episodes.csv``. On open: checks the folder (:func:`check_header`) and
    imports the CSV's rows whose keys the store lacks (:attr:`imported` of them). :meth:`write`
    inserts a row unless its key is stored (by this or any other process); :attr:`done` is the set
    of stored keys; :meth:`close` exports the CSV. Use as a context manager.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        check_header(self.path)
        self.store = ResultStore(self.path.with_name(RESULTS_DB), RESULTS_TABLE, CSV_COLUMNS, KEY_COLUMNS)
        try:
            rows = read_rows(self.path)
            self.imported = self.store.insert_many(rows)
            twice = len(rows) - len({row_key(r) for r in rows})
            if twice:
                print(f"note: {self.path} gives {twice} keys more than once; the store keeps the first row of each",
                      file=sys.stderr)
        except BaseException:
            self.store.close()
            raise
        self._exported_at = time.monotonic()

    @property
    def done(self) -> set[Key]:
        """The keys stored so far (read from the store at each access)."""
        return {row_key(dict(zip(KEY_COLUMNS, k))) for k in self.store.keys()}

    def write(self, row: Mapping[str, Any]) -> bool:
        """Insert ``row`` (committed on return) unless its key is stored; True if inserted."""
        return self.store.insert({**row, **dict(zip(KEY_COLUMNS, row_key(row)))})

    def export(self) -> Path:
        """Write ``episodes.csv`` from the store now (atomically)."""
        self._exported_at = time.monotonic()
        return self.store.export_csv(self.path)

    def export_due(self) -> bool:
        """True when the last export is more than :data:`EXPORT_INTERVAL_S` old."""
        return time.monotonic() - self._exported_at > EXPORT_INTERVAL_S

    def close(self) -> None:
        """Export ``episodes.csv`` and close the store."""
        try:
            self.export()
        finally:
            self.store.close()

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- skipped (policy, task[, scenario]) -------------------------------------------------------
SKIPPED_COLUMNS = ("policy", "task", "scenario", "reason")


def read_skipped(out_dir: str | Path) -> list[dict[str, str]]:
    """Rows ``{policy, task, scenario, reason}`` of ``skipped.csv`` (empty list if none).

    ``scenario`` is empty when the policy cannot serve the task at all (and in files
    written before the column existed); otherwise the scenario not run on the task."""
    path = Path(out_dir) / SKIPPED_CSV
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return [{**dict(r), "scenario": r.get("scenario") or ""} for r in csv.DictReader(f)]


def write_skipped(out_dir: str | Path, skipped: Iterable[Mapping[str, str]]) -> Path:
    """Merge ``skipped`` into ``skipped.csv`` (one row per policy, task and scenario), atomically."""
    path = Path(out_dir) / SKIPPED_CSV

    def record(r: Mapping[str, str]) -> dict[str, str]:
        return {"policy": r["policy"], "task": r["task"], "scenario": r.get("scenario") or "", "reason": r["reason"]}

    merged = {(r["policy"], r["task"], r["scenario"]): record(r) for r in read_skipped(out_dir)}
    for r in skipped:
        rec = record(r)
        merged[(rec["policy"], rec["task"], rec["scenario"])] = rec
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(SKIPPED_COLUMNS), lineterminator="\n")
    w.writeheader()
    for k in sorted(merged):
        w.writerow(merged[k])
    atomic_write_text(path, buf.getvalue())
    return path


# --- traces ----------------------------------------------------------------------------------
def trace_path(out_dir: str | Path, key: Key) -> Path:
    """``<out>/traces/<policy>__<task>__s<seed>_e<episode>__<scenario>.npz`` (file-safe names)."""
    policy, task, seed, episode, scenario = key
    name = f"{_safe(policy)}__{_safe(task)}__s{seed}_e{episode}__{_safe(scenario)}.npz"
    return Path(out_dir) / TRACE_DIR / name


def save_trace(path: str | Path, arrays: Mapping[str, np.ndarray], key: Key) -> Path:
    """Write ``arrays`` and the key (as 0-d strings/ints) to ``path`` atomically (temp + ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(zip(KEY_COLUMNS, key))
    payload = {k: np.asarray(v) for k, v in arrays.items()}
    payload.update({f"meta_{k}": np.asarray(v) for k, v in meta.items()})
    atomic_write(path, lambda f: np.savez_compressed(f, **payload))
    return path


def load_trace(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``(meta, arrays)`` of a trace file; meta holds the key columns."""
    with np.load(path, allow_pickle=False) as z:
        meta = {k[5:]: z[k].item() for k in z.files if k.startswith("meta_")}
        arrays = {k: z[k] for k in z.files if not k.startswith("meta_")}
    return meta, arrays


def list_traces(out_dir: str | Path) -> list[Path]:
    """Every finished trace file under ``<out>/traces`` (sorted)."""
    d = Path(out_dir) / TRACE_DIR
    return sorted(d.glob("*.npz")) if d.is_dir() else []


def remove_stale_temporaries(out_dir: str | Path) -> int:
    """Delete temporary trace files a killed run left behind; returns how many."""
    return remove_temporaries(Path(out_dir) / TRACE_DIR)


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.@=+-]", "-", text.replace("/", "--"))
