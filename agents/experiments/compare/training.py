"""The main job's training: one ``constrained-train`` subprocess per worker, with progress and ETAs.

Each run is a study :class:`~agents.experiments.study.trials.Trial`, shown by
the study's :class:`~agents.experiments.study.display.Display` (a live table
of running runs with their steps and ETAs on a terminal; otherwise a status
line per finished run and a progress line per run whenever it reports). A run
reports its env steps through the files its training writes as it goes (the
periodic evaluation's ``eval/evaluations.npz`` and the checkpoints, every
5k / 10k env steps at most), which :class:`RunBoard` polls; the total ETA is
the remaining env steps at each algorithm's measured rate over the workers.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from agents.experiments.compare.plan import SCENARIO, Budget, training_runs
from agents.specs import env_id_of

#: Seconds between two looks at the running subprocesses and their progress files.
POLL_SECONDS = 0.5
_CHECKPOINT_STEPS = re.compile(r"_(\d+)_steps\.zip$")


def train_command(algo: str, task: str, seed: int, run_dir: Path, steps: int) -> list[str] | None:
    """The training command for one run: None if finished, ``--resume`` if interrupted."""
    if (run_dir / "model.zip").is_file():
        return None
    cmd = [sys.executable, "-m", "agents.cli.train", "--algo", algo, "--env", env_id_of(task),
           "--seed", str(seed), "--run-dir", str(run_dir), "--no-progress-bar", "--torch-threads", "1"]
    if (run_dir / "checkpoints").is_dir() and any((run_dir / "checkpoints").glob("*.zip")):
        return cmd + ["--resume"]
    if run_dir.exists():
        cmd.append("--overwrite")  # a run that failed before its first checkpoint
    return cmd + ["--timesteps", str(steps), "--scenario", SCENARIO]


def steps_done(run_dir: Path) -> int:
    """Env steps a run has reported: the last periodic evaluation or checkpoint (0 before either)."""
    from agents.run_dir import CHECKPOINT_DIR, EVAL_DIR

    steps = 0
    evaluations = run_dir / EVAL_DIR / "evaluations.npz"
    if evaluations.is_file():
        try:
            with np.load(evaluations) as data:
                if data["timesteps"].size:
                    steps = int(data["timesteps"][-1])
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # a file being replaced: next poll
            pass
    for checkpoint in (run_dir / CHECKPOINT_DIR).glob("*_steps.zip"):
        match = _CHECKPOINT_STEPS.search(checkpoint.name)
        if match:
            steps = max(steps, int(match.group(1)))
    return steps


class RunBoard:
    """Where running training runs report (the study's ``ProgressBoard`` protocol: ``snapshot()``),
    from their progress files (:func:`steps_done`)."""

    def __init__(self) -> None:
        self._state: dict[str, dict[str, float]] = {}
        self._dirs: dict[str, Path] = {}

    def started(self, label: str, run_dir: Path) -> None:
        steps, now = float(steps_done(run_dir)), time.time()
        self._state[label] = {"t0": now, "start_steps": steps, "steps": steps, "t": now}
        self._dirs[label] = run_dir

    def finished(self, label: str) -> None:
        self._state.pop(label, None)
        self._dirs.pop(label, None)

    def poll(self) -> list[str]:
        """Read every running run's progress; the labels of those that reported new steps."""
        moved = []
        for label, run_dir in self._dirs.items():
            steps = float(steps_done(run_dir))
            if steps > self._state[label]["steps"]:
                self._state[label].update(steps=steps, t=time.time())
                moved.append(label)
        return moved

    def snapshot(self) -> dict[str, dict[str, float]]:
        return {k: dict(v) for k, v in self._state.items()}


def _trials(budget: Budget, out: Path) -> list:
    from agents.experiments.study.trials import Trial

    return [(Trial(family=algo, algo=algo, task=task, prior=None, seed=seed, timesteps=budget.timesteps[algo],
                   curve_interval=0), run_dir)
            for algo, task, seed, run_dir in training_runs(budget, out)]


def train_all(budget: Budget, out: Path, workers: int, progress: bool = True) -> list[str]:
    """Run the training commands, ``workers`` at a time, showing progress; returns failure messages."""
    from agents.experiments.study.display import Display

    trials = _trials(budget, out)
    logs = out / "runs" / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    queue = [(t, d, c) for t, d in trials if (c := train_command(t.algo, t.task, t.seed, d, t.timesteps))]
    board = RunBoard()
    display = Display([t for t, _ in trials], enabled=progress, board=board, cpus=workers)
    display.already_done([t.label for t, d, in trials if (d / "model.zip").is_file()])
    print(f"training {len(queue)} of {len(trials)} runs ({len(trials) - len(queue)} already finished), "
          f"{workers} at a time; logs in {logs}", flush=True)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    running: list[tuple] = []
    failures: list[str] = []
    try:
        while queue or running:
            while queue and len(running) < workers:
                trial, run_dir, cmd = queue.pop(0)
                log = open(logs / f"{trial.algo}_{trial.task}_{trial.seed}.log", "a")
                board.started(trial.label, run_dir)
                running.append((trial, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env),
                                time.perf_counter(), log))
            time.sleep(POLL_SECONDS)
            for label in board.poll():
                display.run_progress(label, board.snapshot())
            for item in list(running):
                if item[1].poll() is not None:
                    running.remove(item)
                    failures += _finish(item, board, display, logs)
            display.refresh()
    finally:
        for _, proc, _, log in running:  # interrupted: stop the children, keep their checkpoints
            proc.terminate()
            proc.wait()
            log.close()
        display.close()
    return failures


def _finish(item: tuple, board: RunBoard, display, logs: Path) -> list[str]:
    trial, proc, t0, log = item
    log.close()
    state = board.snapshot().get(trial.label, {})
    board.finished(trial.label)
    took = time.perf_counter() - t0
    if proc.returncode == 0:
        steps = int(trial.timesteps - state.get("start_steps", 0.0))
        display.trial_done(trial, SimpleNamespace(status="trained", num_timesteps=steps, wall_s=took))
        return []
    message = (f"training {trial.algo} on {trial.task} seed {trial.seed} failed (exit {proc.returncode}); "
               f"see {logs / f'{trial.algo}_{trial.task}_{trial.seed}.log'}")
    display.trial_failed(trial, message)
    return [message]


__all__ = ["POLL_SECONDS", "RunBoard", "steps_done", "train_all", "train_command"]
