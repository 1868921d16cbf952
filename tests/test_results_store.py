"""The results folder's store: concurrent evaluations, import of committed CSVs, corrupt lines named."""

from __future__ import annotations

import csv
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.results import (  # noqa: E402
    CSV_COLUMNS,
    KEY_COLUMNS,
    ResultsWriter,
    check_header,
    read_episodes,
    read_rows,
)
from agents.store import ResultStore  # noqa: E402

EVALUATE = ROOT / "scripts" / "evaluate.py"
COMMITTED = ROOT / "results" / "scenarios" / "episodes.csv"


def _lines(path: Path) -> tuple[str, Counter]:
    text = path.read_text()
    header, *rows = text.splitlines()
    return header, Counter(rows)


def test_two_concurrent_evaluations_into_one_folder_store_each_row_once(tmp_path):
    args = [sys.executable, str(EVALUATE), "--policies", "pd", "computed_torque", "--tasks", "PayloadTracking",
            "--seeds", *map(str, range(6)), "--out", str(tmp_path), "--no-progress", "--no-plots"]
    procs = [subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    df = read_episodes(tmp_path / "episodes.csv")
    assert len(df) == 12 and not df.duplicated(list(KEY_COLUMNS)).any()  # before the store: 24 rows, 12 twice
    assert sorted(zip(df["policy"], df["seed"])) == sorted((p, s) for p in ("computed_torque", "pd")
                                                            for s in range(6))


def test_a_committed_csv_is_imported_and_exported_unchanged(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "episodes.csv").write_bytes(COMMITTED.read_bytes())
    with ResultsWriter(out / "episodes.csv") as writer:
        assert writer.imported == len(read_rows(COMMITTED)) > 0
    assert _lines(out / "episodes.csv") == _lines(COMMITTED)  # same header, same lines (now sorted by key)
    rows = (out / "episodes.csv").read_text().splitlines()[1:]
    keys = [tuple(r[CSV_COLUMNS.index(c)] for c in KEY_COLUMNS) for r in csv.reader(rows)]
    assert len(set(keys)) == len(keys)


def test_an_imported_csv_with_a_key_twice_keeps_the_first_row(tmp_path):
    header, *rows = COMMITTED.read_text().splitlines(keepends=True)
    (tmp_path / "episodes.csv").write_text(header + rows[0] + rows[1] + rows[0].replace(",time_limit,", ",x,"))
    with ResultsWriter(tmp_path / "episodes.csv") as writer:
        assert writer.imported == 2
    df = read_episodes(tmp_path / "episodes.csv")
    assert len(df) == 2 and "x" not in set(df["termination"])


def _corrupt(tmp_path: Path, line: int, replacement: str) -> Path:
    header, *rows = COMMITTED.read_text().splitlines(keepends=True)
    rows = rows[:5]
    rows[line - 2] = replacement
    path = tmp_path / "episodes.csv"
    path.write_text(header + "".join(rows))
    return path


@pytest.mark.parametrize(("replacement", "message"), [
    ("pd,baseline,FineMo\n", rf"line 3: 3 fields, the header has {len(CSV_COLUMNS)}"),
    ("\n", r"line 3: 0 fields"),
    (None, r"line 3: column 'return' holds 'lots', not a number"),
    (None, r"line 3: seed must be an integer, got 0.5"),
])
def test_a_corrupt_line_in_the_middle_is_named(tmp_path, replacement, message):
    good = COMMITTED.read_text().splitlines(keepends=True)[2]
    if replacement is None:
        cells = next(csv.reader([good]))
        column = "return" if "return" in message else "seed"
        cells[CSV_COLUMNS.index(column)] = "lots" if column == "return" else "0.5"
        replacement = _csv_line(cells)
    path = _corrupt(tmp_path, 3, replacement)
    for check in (read_rows, read_episodes, check_header):
        with pytest.raises(ValueError, match=f"{path}, {message}"):
            check(path)
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = subprocess.run([sys.executable, str(EVALUATE), "--policies", "pd", "--tasks", "FineMotion", "--out",
                           str(tmp_path), "--no-progress", "--no-plots"], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2 and "line 3" in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no store was created


def _csv_line(cells: list[str]) -> str:
    import io

    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def test_a_store_with_other_columns_is_refused_before_anything_runs(tmp_path):
    ResultStore(tmp_path / "results.sqlite", "episodes", ("policy", "task"), ("policy",)).close()
    with pytest.raises(ValueError, match="results.sqlite was written with other columns"):
        check_header(tmp_path / "episodes.csv")


def test_rows_of_a_csv_updated_elsewhere_are_merged_into_an_existing_store(tmp_path):
    header, *rows = COMMITTED.read_text().splitlines(keepends=True)
    (tmp_path / "episodes.csv").write_text(header + "".join(rows[:3]))
    ResultsWriter(tmp_path / "episodes.csv").close()
    (tmp_path / "episodes.csv").write_text(header + "".join(rows[:6]))  # e.g. a newer CSV from git
    with ResultsWriter(tmp_path / "episodes.csv") as writer:
        assert writer.imported == 3 and len(writer.done) == 6
    assert len(read_episodes(tmp_path / "episodes.csv")) == 6
