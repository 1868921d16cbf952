"""The README's cluster line works as written: a study run through ``--address`` of a running Ray cluster, with the
default relative ``--out``, trains and evaluates where the driver reads (the CLI resolves ``--out`` before the
workers, which run in their own directories, are handed it). A local Ray head on a free port stands in for the
cluster; it is stopped by its process id."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray")
BIN = Path(sys.executable).parent


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _pids_using(marker: str) -> list[int]:
    """Processes whose command line holds ``marker`` (this test's Ray temp dir)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if marker in (entry / "cmdline").read_bytes().decode(errors="replace"):
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


@pytest.fixture
def ray_head():
    """A Ray head on free ports (its own temp dir), started with --block; yields its GCS address."""
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="rayt", dir="/tmp")  # short: Ray's socket paths must fit 107 bytes
    cmd = [str(BIN / "ray"), "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=2",
           "--include-dashboard=false",
           f"--ray-client-server-port={_free_port()}", f"--temp-dir={temp}", "--block", "--disable-usage-stats"]
    head = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    address = f"127.0.0.1:{port}"
    try:
        for _ in range(120):
            status = subprocess.run([str(BIN / "ray"), "status", f"--address={address}"], capture_output=True)
            if status.returncode == 0:
                break
            time.sleep(1.0)
        else:
            pytest.fail("the Ray head did not come up within 120 s")
        yield address
    finally:
        head.send_signal(signal.SIGINT)  # --block: stops what it started
        try:
            head.wait(60)
        except subprocess.TimeoutExpired:
            head.kill()
        for pid in _pids_using(temp):  # anything of this head still alive, by its id
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_the_tiny_study_runs_through_address_with_a_relative_out(ray_head, tmp_path):
    cwd = tmp_path / "driver"
    cwd.mkdir()
    env = {**os.environ, "RAY_ADDRESS": ""}
    proc = subprocess.run([str(BIN / "constrained-study"), "tiny", "--address", ray_head, "--no-progress"],
                          cwd=cwd, capture_output=True, text=True, timeout=1500, env=env)
    assert "trial(s) trained, 0 failed" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    out = cwd / "runs" / "study" / "tiny"
    assert (out / "summary.md").is_file() and (out / "episodes.csv").is_file()
    assert sorted(p.name for p in (out / "runs").iterdir())  # the trials' run directories, where the driver reads
    assert not list(Path(tempfile.gettempdir()).glob("rayt*/runs"))  # nothing written in a worker's directory
