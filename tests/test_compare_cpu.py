"""The main job's CPU account counts the finished training subprocesses, not only its own process."""

from __future__ import annotations

import subprocess
import sys

from agents.experiments.compare.job import cpu_seconds


def test_cpu_seconds_include_a_finished_child_process():
    before = cpu_seconds()
    subprocess.run([sys.executable, "-c", "import time\nt = time.process_time()\n"
                    "while time.process_time() - t < 0.5: pass"], check=True)
    assert cpu_seconds() - before >= 0.45          # the child's 0.5 s of CPU (this process adds, never subtracts)
