"""The live display of a running study: trials done / running / pending / failed, evaluations, ETA.

Trials report to a :class:`ProgressBoard` (a Ray actor that takes no CPU):
when they start and at every learning-curve point (env steps done). The ETA
is the remaining env steps of every unfinished trial at its algorithm's
measured seconds per env step (from this session's running and finished
trials; an algorithm not yet measured counts at the slowest measured rate, and
the status line names it, since that ETA is then an overestimate), divided by
the CPUs; a running trial's own ETA is its remaining env steps at its own
measured rate. Rendered with ``rich`` (a live table on a terminal, one
line per change otherwise); ``enabled=False`` prints nothing. The board is a
Ray actor handle or any object with ``snapshot()`` (the main job polls its
training subprocesses' progress files: :mod:`agents.experiments.compare.training`).
"""

from __future__ import annotations

import time
from typing import Any

from agents.experiments.study.trials import Trial


class ProgressBoard:
    """Where running trials report (wrapped in ``ray.remote(num_cpus=0)`` by the runner)."""

    def __init__(self) -> None:
        self._state: dict[str, dict[str, float]] = {}

    def started(self, label: str, steps: int) -> None:
        self._state[label] = {"t0": time.time(), "start_steps": float(steps), "steps": float(steps),
                              "t": time.time()}

    def progress(self, label: str, steps: int) -> None:
        s = self._state.setdefault(label, {"t0": time.time(), "start_steps": 0.0})
        s.update(steps=float(steps), t=time.time())

    def snapshot(self) -> dict[str, dict[str, float]]:
        return {k: dict(v) for k, v in self._state.items()}


class Display:
    """Counts and ETA of a study run (see the module docstring)."""

    def __init__(self, trials: list[Trial], enabled: bool, board: Any = None, cpus: float = 1.0) -> None:
        self.trials = {t.label: t for t in trials}
        self.enabled, self.board, self.cpus = enabled, board, max(cpus, 1.0)
        self.done: set[str] = set()
        self.failed: set[str] = set()
        self.evals_total = self.evals_done = 0
        self.tuning_asked = self.tuning_finished = 0
        self.rates: dict[str, list[float]] = {}  # algo -> measured seconds per env step
        self.t0 = time.perf_counter()
        self._live = None
        self._last_line = ""
        if enabled:
            from rich.console import Console
            from rich.live import Live

            console = Console(stderr=True)
            if console.is_terminal:
                self._live = Live(self._table({}), console=console, refresh_per_second=2, transient=False)
                self._live.start()
            self._console = console

    # --- events -----------------------------------------------------------------------------------
    def already_done(self, labels: list[str]) -> None:
        """Trials complete before this run (not trained again)."""
        self.done |= set(labels)

    def eval_total(self, n: int) -> None:
        self.evals_total += n

    def eval_done(self) -> None:
        self.evals_done += 1

    def tuning_total(self, n: int) -> None:
        """``n`` more tuning trials were asked."""
        self.tuning_asked += n

    def tuning_done(self) -> None:
        self.tuning_finished += 1

    def trial_done(self, trial: Trial, outcome: Any) -> None:
        self.done.add(trial.label)
        steps = outcome.num_timesteps if outcome.status == "trained" else 0
        if steps and outcome.wall_s > 0:
            self.rates.setdefault(trial.algo, []).append(outcome.wall_s / steps)
        self._print(f"trial {trial.label}: {outcome.status} ({outcome.num_timesteps} steps, "
                    f"{outcome.wall_s:.0f} s)")

    def trial_failed(self, trial: Trial, message: str) -> None:
        self.failed.add(trial.label)
        self._print(f"trial {trial.label} FAILED after its retry: {message}")

    # --- rendering --------------------------------------------------------------------------------
    def counts(self, running: dict[str, dict[str, float]]) -> dict[str, int]:
        finished = self.done | self.failed
        run = {k for k in running if k not in finished}
        return {"done": len(self.done), "running": len(run), "failed": len(self.failed),
                "pending": len(self.trials) - len(finished) - len(run)}

    def eta(self, running: dict[str, dict[str, float]]) -> tuple[float | None, list[str]]:
        """Seconds until every trial is trained (``None`` before any rate is measured), and the algorithms
        with unfinished trials and no measured rate yet, which that figure counts at the slowest rate."""
        per_algo = self._seconds_per_step(running)
        if not per_algo:
            return None, []
        slowest = max(per_algo.values())
        remaining, unmeasured = 0.0, set()
        for label, t in self._unfinished().items():
            steps_done = running.get(label, {}).get("steps", 0.0)
            remaining += max(t.timesteps - steps_done, 0.0) * per_algo.get(t.algo, slowest)
            if t.algo not in per_algo:
                unmeasured.add(t.algo)
        return remaining / self.cpus, sorted(unmeasured)

    def trial_eta(self, label: str, running: dict[str, dict[str, float]]) -> float | None:
        """Seconds until running trial ``label`` is trained, at its own rate this session (``None``
        before it has reported a step)."""
        s = running.get(label, {})
        trained = s.get("steps", 0.0) - s.get("start_steps", 0.0)
        if trained <= 0 or label not in self.trials:
            return None
        rate = (s["t"] - s["t0"]) / trained
        return max(self.trials[label].timesteps - s["steps"], 0.0) * rate

    def run_progress(self, label: str, running: dict[str, dict[str, float]]) -> None:
        """A running trial reported steps: without a live table, one line with its ETA and the total."""
        if not self.enabled or self._live is not None or label not in self.trials:
            return
        own, (total, _) = self.trial_eta(label, running), self.eta(running)
        steps = int(running.get(label, {}).get("steps", 0))
        text = f"  {label}: {steps}/{self.trials[label].timesteps} env steps"
        if own is not None:
            text += f", ETA {own / 60:.1f} min"
        if total is not None:
            text += f"; all trials ETA ≈ {total / 60:.0f} min"
        self._console.print(text)

    def _unfinished(self) -> dict[str, Trial]:
        return {k: t for k, t in self.trials.items() if k not in self.done and k not in self.failed}

    def _seconds_per_step(self, running: dict[str, dict[str, float]]) -> dict[str, float]:
        """Measured wall seconds per env step of each algorithm (finished and running trials)."""
        rates = {a: list(v) for a, v in self.rates.items()}
        for label, s in running.items():
            if label in self.done or label in self.failed:
                continue
            trained = s.get("steps", 0.0) - s.get("start_steps", 0.0)
            if trained > 0:
                rates.setdefault(self.trials[label].algo, []).append((s["t"] - s["t0"]) / trained)
        return {a: sum(v) / len(v) for a, v in rates.items() if v}

    def _snapshot(self) -> dict[str, dict[str, float]]:
        if self.board is None:
            return {}
        if not hasattr(self.board.snapshot, "remote"):  # a plain board in this process
            return self.board.snapshot()
        import ray

        return ray.get(self.board.snapshot.remote())

    def status_line(self, running: dict[str, dict[str, float]]) -> str:
        c = self.counts(running)
        eta, assumed = self.eta(running)
        eta_text = "ETA n/a" if eta is None else f"ETA ≈ {eta / 60:.0f} min"
        if assumed:
            eta_text += f" (not measured yet, counted at the slowest rate: {', '.join(assumed)})"
        tuning = f"tuning {self.tuning_finished}/{self.tuning_asked} asked; " if self.tuning_asked else ""
        return (f"{tuning}trials {c['done']} done, {c['running']} running, {c['pending']} pending, "
                f"{c['failed']} failed; evaluations {self.evals_done}/{self.evals_total}; "
                f"{time.perf_counter() - self.t0:.0f} s; {eta_text}")

    def _table(self, running: dict[str, dict[str, float]]):
        from rich.table import Table

        table = Table(title="study", show_header=True)
        table.add_column("status")
        table.add_column("trial")
        table.add_column("steps", justify="right")
        table.add_column("ETA", justify="right")
        for label, s in sorted(running.items()):
            if label not in self.done and label not in self.failed and label in self.trials:
                eta = self.trial_eta(label, running)
                table.add_row("running", label, f"{int(s.get('steps', 0))}/{self.trials[label].timesteps}",
                              "n/a" if eta is None else f"{eta / 60:.1f} min")
        table.caption = self.status_line(running)
        return table

    def refresh(self) -> None:
        if not self.enabled:
            return
        running = self._snapshot()
        if self._live is not None:
            self._live.update(self._table(running))
        else:
            line = self.status_line(running)
            head = line.split("; evaluations")[0]
            if head != self._last_line:
                self._last_line = head
                self._console.print(line)

    def _print(self, text: str) -> None:
        if self.enabled:
            self._console.print(text)

    def close(self) -> None:
        if self._live is not None:
            self._live.update(self._table(self._snapshot()))
            self._live.stop()
            self._live = None


__all__ = ["Display", "ProgressBoard"]
