"""Smoke test of scripts/bench.py: it runs and writes its documented columns (no timing assertions)."""

import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_bench_quick_writes_csv_and_doc(tmp_path):
    out, doc = tmp_path / "bench", tmp_path / "benchmarks.md"
    cmd = [sys.executable, str(ROOT / "scripts" / "bench.py"), "--quick", "--no-training", "--tasks", "FreeMotion",
           "--controllers", "pd", "--out", str(out), "--doc", str(doc)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    with (out / "bench.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == ("group", "name", "task", "metric", "value", "unit", "repeats")
    metrics = {(r["group"], r["metric"]) for r in rows}
    assert ("physics", "physics_steps_per_s") in metrics
    assert ("env", "overhead_ratio") in metrics
    assert ("controller", "us_per_call") in metrics
    assert ("construction", "rss_per_env") in metrics
    assert all(float(r["value"]) > 0 for r in rows if r["metric"] != "rss_per_env")
    assert "Machine:" in doc.read_text()
