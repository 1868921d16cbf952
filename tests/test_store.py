"""agents.store.ResultStore: one row per key whoever writes it, exact values, atomic CSV export."""

from __future__ import annotations

import csv
import multiprocessing
import sqlite3

import numpy as np
import pytest

from agents.store import ResultStore, stored_columns

COLUMNS = ("trial", "step", "value", "note")
KEY = ("trial", "step")


def _store(path):
    return ResultStore(path, "curve", COLUMNS, KEY)


def test_insert_refuses_a_key_twice_and_keeps_values_exact(tmp_path):
    with _store(tmp_path / "s.sqlite") as s:
        assert s.insert({"trial": "a", "step": 2, "value": 0.1 + 0.2, "note": None})
        assert not s.insert({"trial": "a", "step": 2, "value": 9.0, "note": "again"})
        assert s.insert({"trial": "a", "step": np.int64(1), "value": np.float32(0.5), "note": "x"})
        assert s.insert({"trial": "b", "step": 1, "value": float("nan"), "note": None})
        assert len(s) == 3 and s.keys() == {("a", 1), ("a", 2), ("b", 1)}
        assert s.rows() == [("a", 1, 0.5, "x"), ("a", 2, 0.1 + 0.2, None), ("b", 1, None, None)]
        df = s.frame()
    assert list(df.columns) == list(COLUMNS) and df["step"].dtype == np.int64
    assert df["value"].iloc[1] == 0.1 + 0.2 and np.isnan(df["value"].iloc[2])  # NaN is stored as NULL
    assert df["note"].iloc[0] == "x" and df["note"].isna().tolist() == [False, True, True]
    with _store(tmp_path / "s.sqlite") as again:  # durable: a new connection sees every row
        assert len(again) == 3


def test_replace_keeps_one_row_per_key_with_the_newest_values(tmp_path):
    with _store(tmp_path / "s.sqlite") as s:
        s.replace({"trial": "a", "step": 1, "value": 1.0, "note": "first"})
        s.replace({"trial": "a", "step": 1, "value": 2.0, "note": None})
        s.replace({"trial": "a", "step": 2, "value": 3.0, "note": "x"})
        assert s.rows() == [("a", 1, 2.0, None), ("a", 2, 3.0, "x")]
        with pytest.raises(ValueError, match="missing columns"):
            s.replace({"trial": "a", "step": 1})
        assert len(s) == 2


def test_export_csv_is_sorted_and_reads_back_exactly(tmp_path):
    rng = np.random.default_rng(0)
    values = list(rng.standard_normal(200) * 10.0 ** rng.integers(-300, 300, 200)) + [np.inf, 1e-5, 2.0]
    with _store(tmp_path / "s.sqlite") as s:
        for i in reversed(range(len(values))):
            s.insert({"trial": "t", "step": i, "value": float(values[i]), "note": "a,\"b\"\nc" if i == 3 else ""})
        out = s.export_csv(tmp_path / "curve.csv")
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == COLUMNS and [int(r[1]) for r in rows[1:]] == list(range(len(values)))
    assert [float(r[2]) for r in rows[1:]] == values  # bit for bit
    assert rows[4][3] == "a,\"b\"\nc"
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize(("row", "message"), [
    ({"trial": "a", "step": 1, "value": 1.0}, r"missing columns \['note'\]"),
    ({"trial": "a", "step": 1, "value": 1.0, "note": None, "extra": 1}, r"unknown columns \['extra'\]"),
    ({"trial": None, "step": 1, "value": 1.0, "note": None}, r"key columns \['trial'\] are empty"),
    ({"trial": "a", "step": 1, "value": [1.0], "note": None}, "column 'value': list"),
])
def test_a_bad_row_is_a_value_error_and_writes_nothing(tmp_path, row, message):
    with _store(tmp_path / "s.sqlite") as s:
        with pytest.raises(ValueError, match=message):
            s.insert(row)
        with pytest.raises(ValueError, match=message):
            s.insert_many([{"trial": "ok", "step": 0, "value": 0.0, "note": None}, row])
        assert len(s) == 0


def test_other_columns_or_key_in_the_file_are_a_value_error_naming_both(tmp_path):
    path = tmp_path / "s.sqlite"
    _store(path).close()
    assert stored_columns(path, "curve") == (COLUMNS, KEY) and stored_columns(path, "other") is None
    with pytest.raises(ValueError, match=r"columns \['trial', 'step', 'value', 'note'\].*requested columns "
                                         r"\['trial', 'step', 'value'\]"):
        ResultStore(path, "curve", COLUMNS[:3], KEY)
    with pytest.raises(ValueError, match=r"with key \['trial', 'step'\].*with key \['trial'\]"):
        ResultStore(path, "curve", COLUMNS, ("trial",))
    (tmp_path / "text.sqlite").write_text("not a database, " * 100)
    for open_it in (lambda: _store(tmp_path / "text.sqlite"), lambda: stored_columns(tmp_path / "text.sqlite", "t")):
        with pytest.raises(ValueError, match="text.sqlite is not a usable sqlite database"):
            open_it()
    for bad in ({"table": "x; drop"}, {"columns": ("a", "a")}, {"key": ("nope",)}, {"key": ()}):
        kwargs = {"path": path, "table": "curve", "columns": COLUMNS, "key": KEY, **bad}
        with pytest.raises(ValueError):
            ResultStore(**kwargs)


def test_insert_many_skips_stored_keys(tmp_path):
    rows = [{"trial": "a", "step": i, "value": float(i), "note": None} for i in range(3)]
    with _store(tmp_path / "s.sqlite") as s:
        assert s.insert_many(rows + rows[:1]) == 3  # a key given twice: stored once
        assert s.insert_many([{**rows[0], "step": 9}, rows[1]]) == 1
        assert len(s) == 4 and s.rows()[0] == ("a", 0, 0.0, None)


def _writer(path: str, order: int, n: int, queue) -> None:
    steps = list(range(n)) if order % 2 == 0 else list(reversed(range(n)))
    with ResultStore(path, "curve", COLUMNS, KEY) as s:
        queue.put(sum(s.insert({"trial": "t", "step": i, "value": float(order), "note": None}) for i in steps))


def test_concurrent_processes_store_every_key_exactly_once(tmp_path):
    path, n, procs = str(tmp_path / "s.sqlite"), 150, 4
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    workers = [ctx.Process(target=_writer, args=(path, i, n, queue)) for i in range(procs)]
    for w in workers:
        w.start()
    inserted = [queue.get(timeout=120) for _ in workers]
    for w in workers:
        w.join(timeout=60)
        assert w.exitcode == 0
    assert sum(inserted) == n  # every insert that returned True is the one row of its key
    con = sqlite3.connect(path)
    try:
        assert con.execute("SELECT COUNT(*), COUNT(DISTINCT step) FROM curve").fetchone() == (n, n)
    finally:
        con.close()
