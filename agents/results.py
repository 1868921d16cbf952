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
scenario                         scenario name (``nominal``)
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
duplicate. Traces (optional) are one compressed ``.npz`` per episode under
``traces/``, written to a temporary file and moved into place.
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
TAIL_COLUMNS = ("steps", "return", "termination", "wall_clock_s")
CSV_COLUMNS = ID_COLUMNS + tuple(METRIC_COLUMNS) + TAIL_COLUMNS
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
    dtypes = {c: str for c in ("policy", "policy_kind", "task", "env_id", "scenario", "termination")}
    df = pd.read_csv(io.BytesIO(text), dtype=dtypes, keep_default_na=False, na_values=[""])
    for c in CSV_COLUMNS:
        if c in dtypes:
            continue
        if c in df.columns:
            df[c] = pd.to_numeric(df[c], errors="coerce")
    return df


def check_header(path: Path) -> None:
    """Raise ``ValueError`` if ``path`` has rows whose header is not :data:`CSV_COLUMNS`."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, newline="") as f:
        first = f.readline()
    if not first.endswith("\n"):
        return  # only a truncated header: rewritten
    header = tuple(next(csv.reader([first])))
    if header != CSV_COLUMNS:
        extra, lacking = sorted(set(header) - set(CSV_COLUMNS)), sorted(set(CSV_COLUMNS) - set(header))
        raise ValueError(
            f"{path} was written with other columns (extra {extra}, lacking {lacking}, or another order); "
            "use a new output directory"
        )


class ResultsWriter:
    """Append-only, resumable writer of ``episodes.csv``.

    On open: cuts a truncated last line, checks the header, reads the
    existing keys (:attr:`done`). :meth:`write` appends one row unless its key
    is already present (returns whether it wrote).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        repair_truncated_tail(self.path)
        check_header(self.path)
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


# --- skipped (policy, task) pairs ------------------------------------------------------------
def read_skipped(out_dir: str | Path) -> list[dict[str, str]]:
    """Rows ``{policy, task, reason}`` of ``skipped.csv`` (empty list if none)."""
    path = Path(out_dir) / SKIPPED_CSV
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return [dict(r) for r in csv.DictReader(f)]


def write_skipped(out_dir: str | Path, skipped: Iterable[Mapping[str, str]]) -> Path:
    """Merge ``skipped`` into ``skipped.csv`` (one row per policy and task), atomically."""
    path = Path(out_dir) / SKIPPED_CSV
    merged = {(r["policy"], r["task"]): dict(r) for r in read_skipped(out_dir)}
    for r in skipped:
        merged[(r["policy"], r["task"])] = {"policy": r["policy"], "task": r["task"], "reason": r["reason"]}
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["policy", "task", "reason"], lineterminator="\n")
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
