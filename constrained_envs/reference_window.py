"""The task's reference at every physics step of an episode, computed in windows.

An episode of ``duration`` s at ``sim_hz`` needs ``duration · sim_hz + 1``
reference rows of 14 floats (112 B each: a 3,600 s episode at 1 kHz would hold
403 MB). :class:`ReferenceWindow` computes them on demand,
``REFERENCE_WINDOW_ROWS`` rows at a time, and keeps only the current window, so
its memory does not grow with the duration. Row ``k`` is the reference at time
``k · dt``; every task's reference is a closed-form function of ``t`` evaluated
row by row, so a window's rows equal those of one table over the whole grid
(``tests/test_hardening_env.py`` checks it). An episode that fits one window
(every task's default duration) computes its one table at construction.
"""

from __future__ import annotations

import numpy as np

from constrained_envs.interfaces import Reference
from constrained_envs.tasks.base import ReferenceTable, Task

#: Rows of one window (32.8 s at 1 kHz, 3.9 MB).
REFERENCE_WINDOW_ROWS = 1 << 15


class ReferenceWindow:
    """Rows ``0 … rows − 1`` of ``task``'s reference on the grid ``k · dt`` (s).

    :meth:`at` gives the :class:`~constrained_envs.interfaces.Reference` of a
    row (the window is held packed, :meth:`ReferenceTable.packed`).
    A window that reaches an unreachable reference point raises the task's
    ``ValueError`` when it is first needed.
    """

    def __init__(self, task: Task, rows: int, dt: float) -> None:
        self.task = task
        self.rows = int(rows)
        self.dt = float(dt)
        self.window_rows = min(REFERENCE_WINDOW_ROWS, self.rows)
        self._load(0)

    def _load(self, k: int) -> None:
        """Compute the window holding row ``k``."""
        if not 0 <= k < self.rows:
            raise IndexError(f"reference row {k} is outside 0 … {self.rows - 1}")
        start = k - k % self.window_rows
        stop = min(start + self.window_rows, self.rows)
        self._rows = self.task.checked_reference_table(np.arange(start, stop) * self.dt).packed()
        self._start, self._stop = start, stop

    def at(self, k: int) -> Reference:
        """The :class:`Reference` at row ``k`` (time ``k · dt``), read from the packed window as plain floats."""
        if not self._start <= k < self._stop:
            self._load(k)
        return Reference._make(self._rows[k - self._start].tolist())

    def head(self, n: int) -> ReferenceTable | None:
        """Rows ``0 … n − 1`` as a :class:`ReferenceTable` of views when the current window holds
        them (every episode that fits one window), else ``None``."""
        if self._start != 0 or n > self._stop:
            return None
        return ReferenceTable.from_packed(self._rows[:n])

    @property
    def nbytes(self) -> int:
        """Bytes held by the current window."""
        return self._rows.nbytes
