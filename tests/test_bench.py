"""constrained-bench (agents/cli/bench.py): its documented columns, and where it writes (no timing assertions)."""

import argparse
import csv
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agents.cli import bench

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = (bench.COMMITTED_CSV, bench.COMMITTED_DOC)


def test_quick_run_writes_partial_outputs_and_leaves_the_committed_files_untouched(tmp_path):
    """Run from a copy of the committed bench files: the copies and the originals keep their bytes."""
    for rel in COMMITTED:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, tmp_path / rel)
    before = {rel: (tmp_path / rel).read_bytes() for rel in COMMITTED}
    originals = {rel: (ROOT / rel).read_bytes() for rel in COMMITTED}
    cmd = [sys.executable, "-m", "agents.cli.bench", "--quick", "--no-training", "--tasks", "FreeMotion",
           "--controllers", "pd"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300, cwd=tmp_path)
    assert {rel: (tmp_path / rel).read_bytes() for rel in COMMITTED} == before
    assert {rel: (ROOT / rel).read_bytes() for rel in COMMITTED} == originals
    with (tmp_path / bench.PARTIAL_DIR / "bench.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == bench.COLUMNS
    metrics = {(r["group"], r["metric"]) for r in rows}
    assert ("physics", "physics_steps_per_s") in metrics
    assert ("env", "overhead_ratio") in metrics
    assert ("controller", "us_per_call") in metrics
    assert ("construction", "rss_per_env") in metrics
    assert all(float(r["value"]) > 0 for r in rows if r["metric"] != "rss_per_env")
    page = (tmp_path / bench.PARTIAL_DIR / "benchmarks.md").read_text()
    assert "Machine:" in page
    assert "`constrained-bench --quick --no-training --tasks FreeMotion --controllers pd` (a quick or partial run)" \
        in page


def _args(*argv: str) -> argparse.Namespace:
    return bench.build_parser().parse_args(list(argv))


@pytest.mark.parametrize("argv, where", [
    ((), "committed"),
    (("--tasks", *bench.TASK_NAMES), "committed"),  # every task named is still complete
    (("--quick",), "partial"),
    (("--tasks", "FreeMotion"), "partial"),
    (("--controllers", "pd"), "partial"),
    (("--no-training",), "partial"),
    (("--out", "elsewhere"), "out"),
    (("--quick", "--out", "elsewhere"), "out"),
])
def test_only_a_complete_run_defaults_to_the_committed_files(argv, where):
    expected = {"committed": COMMITTED,
                "partial": (bench.PARTIAL_DIR / "bench.csv", bench.PARTIAL_DIR / "benchmarks.md"),
                "out": (Path("elsewhere/bench.csv"), Path("elsewhere/benchmarks.md"))}[where]
    assert bench.output_paths(_args(*argv)) == expected


def test_committed_page_header_is_what_a_complete_run_writes():
    header = bench.render_markdown([], "constrained-bench", complete=True).splitlines()[:3]
    committed = (ROOT / bench.COMMITTED_DOC).read_text().splitlines()[:3]
    assert committed == header
