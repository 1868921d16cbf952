"""The tidy results table: one CSV row per evaluated episode, resumable; per-episode traces.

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

Rows are keyed by :data:`KEY_COLUMNS`. :class:`ResultsWriter` reads the rows
already in the file (a run killed mid-write leaves at most one truncated last
line without its newline: it is cut off), skips their keys, and appends each
new row with a single ``write`` of one complete line followed by ``fsync``, so
an interrupted run keeps every finished row and a resumed one adds no
duplicate. A file written before the ``scenario_values`` column existed (the
same columns without it) is upgraded in place on open: the column is added with
empty cells (atomically), so such a directory still resumes. Traces (optional)
are one compressed ``.npz`` per episode under ``traces/``, written to a
temporary file and moved into place.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from constrained_envs.metrics import METRIC_COLUMNS

ID_COLUMNS = ("policy", "policy_kind", "task", "env_id", "seed", "episode", "scenario")
#: The drawn scenario values (JSON), after the identifiers; not part of the key.
SCENARIO_VALUES_COLUMN = "scenario_values"
TAIL_COLUMNS = ("steps", "return", "termination", "wall_clock_s")
CSV_COLUMNS = ID_COLUMNS + (SCENARIO_VALUES_COLUMN,) + tuple(METRIC_COLUMNS) + TAIL_COLUMNS
#: The columns of files written before ``scenario_values`` (upgraded on open by :class:`ResultsWriter`).
LEGACY_COLUMNS = ID_COLUMNS + tuple(METRIC_COLUMNS) + TAIL_COLUMNS
KEY_COLUMNS = ("policy", "task", "seed", "episode", "scenario")
EPISODES_CSV = "episodes.csv"
SKIPPED_CSV = "skipped.csv"
TRACE_DIR = "traces"

Key = tuple[str, str, int, int, str]


def row_key(row: Mapping[str, Any]) -> Key:
    """The identity of a row: (policy, task, seed, episode, scenario)."""
    return (str(row["policy"]), str(row["task"]), int(row["seed"]), int(row["episode"]), str(row["scenario"]))


def format_line(row: Mapping[str, Any], columns: tuple[str, ...] = CSV_COLUMNS) -> str:
    """One CSV line (with its newline) of ``row``'s ``columns``; ``None``/NaN become empty cells.

    Floats are written with ``repr`` (round-trip exact). A missing column is a ``KeyError``.
    """
    missing = [c for c in columns if c not in row]
    if missing:
        raise KeyError(f"row lacks columns {missing}")
    values = []
    for c in columns:
        v = row[c]
        if v is None or (isinstance(v, float) and v != v):
            v = ""
        elif isinstance(v, (np.floating, np.integer)):
            v = v.item()
        values.append(v)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def repair_truncated_tail(path: Path) -> bool:
    """Cut a last line that has no trailing newline (a killed write). True if cut."""
    if not path.exists():
        return False
    size = path.stat().st_size
    if size == 0:
        return False
    with open(path, "rb+") as f:
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return False
        # scan back for the last newline (lines are short: read the tail in chunks)
        pos, chunk = size, 65536
        cut = 0
        while pos > 0:
            start = max(0, pos - chunk)
            f.seek(start)
            block = f.read(pos - start)
            i = block.rfind(b"\n")
            if i >= 0:
                cut = start + i + 1
                break
            pos = start
        f.truncate(cut)
        f.flush()
        os.fsync(f.fileno())
    return True


def read_episodes(path: str | Path):
    """The finished rows of an episodes CSV as a pandas DataFrame (a truncated last line is ignored)."""
    import pandas as pd

    path = Path(path)
    text = path.read_bytes() if path.exists() else b""
    if not text.endswith(b"\n"):
        text = text[: text.rfind(b"\n") + 1]
    if not text.strip():
        return pd.DataFrame(columns=list(CSV_COLUMNS))
    dtypes = {c: str for c in ("policy", "policy_kind", "task", "env_id", "scenario", SCENARIO_VALUES_COLUMN,
                               "termination")}
    df = pd.read_csv(io.BytesIO(text), dtype=dtypes, keep_default_na=False, na_values=[""])
    for c in CSV_COLUMNS:
        if c in dtypes:
            continue
        if c in df.columns:
            df[c] = pd.to_numeric(df[c], errors="coerce")
    if SCENARIO_VALUES_COLUMN not in df.columns:  # a legacy file
        df.insert(list(df.columns).index("scenario") + 1 if "scenario" in df.columns else len(df.columns),
                  SCENARIO_VALUES_COLUMN, np.nan)
    return df


def _header(path: Path) -> tuple[str, ...] | None:
    """The complete header line of ``path`` (None if empty, missing or truncated)."""
    if not path.exists() or path.stat().st_size == 0:
        return None
    with open(path, newline="") as f:
        first = f.readline()
    if not first.endswith("\n"):
        return None  # only a truncated header: rewritten
    return tuple(next(csv.reader([first])))


def check_header(path: Path) -> None:
    """Raise ``ValueError`` if ``path`` has rows whose header is neither :data:`CSV_COLUMNS` nor
    :data:`LEGACY_COLUMNS` (which :func:`upgrade_legacy` upgrades)."""
    header = _header(path)
    if header is None:
        return
    if header not in (CSV_COLUMNS, LEGACY_COLUMNS):
        extra, lacking = sorted(set(header) - set(CSV_COLUMNS)), sorted(set(CSV_COLUMNS) - set(header))
        raise ValueError(
            f"{path} was written with other columns (extra {extra}, lacking {lacking}, or another order); "
            "use a new output directory"
        )


def upgrade_legacy(path: Path) -> bool:
    """Add the empty ``scenario_values`` column to a file with :data:`LEGACY_COLUMNS` (atomically).
    True if upgraded."""
    if _header(path) != LEGACY_COLUMNS:
        return False
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    at = len(ID_COLUMNS)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows[1:]:
        w.writerow(r[:at] + [""] + r[at:])
    _atomic_write_bytes(path, buf.getvalue().encode("utf-8"))
    return True


class ResultsWriter:
    """Append-only, resumable writer of ``episodes.csv``.

    On open: cuts a truncated last line, checks the header (upgrading a legacy one), reads the
    existing keys (:attr:`done`). :meth:`write` appends one row unless its key
    is already present (returns whether it wrote).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        repair_truncated_tail(self.path)
        check_header(self.path)
        upgrade_legacy(self.path)
        existing = read_episodes(self.path)
        self.done: set[Key] = {row_key(r) for r in existing[list(KEY_COLUMNS)].to_dict("records")}
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if os.fstat(self._fd).st_size == 0:
            self._append(format_line(dict(zip(CSV_COLUMNS, CSV_COLUMNS))))

    def _append(self, line: str) -> None:
        data = line.encode("utf-8")
        written = os.write(self._fd, data)  # one write of the complete line
        while written < len(data):  # regular files do not short-write in practice
            written += os.write(self._fd, data[written:])
        os.fsync(self._fd)

    def write(self, row: Mapping[str, Any]) -> bool:
        """Append ``row`` (one complete line, fsynced) unless its key exists; True if written."""
        key = row_key(row)
        if key in self.done:
            return False
        self._append(format_line(row))
        self.done.add(key)
        return True

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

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
    _atomic_write_bytes(path, buf.getvalue().encode("utf-8"))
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
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, **payload)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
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
    d = Path(out_dir) / TRACE_DIR
    n = 0
    if d.is_dir():
        for p in d.glob(".*.tmp"):
            p.unlink(missing_ok=True)
            n += 1
    return n


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.@=+-]", "-", text.replace("/", "--"))


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
