"""The physics-rate trace of an episode: its column layout (the one place) and its growing buffer.

Both the PyBullet environment and the ideal-constraint simulation describe an
episode by one row per physics step (row k = after physics step k, row 0 the
initial state), so that maxima are taken at 1 kHz, not at the control rate.
The columns are :data:`TRACE_COLUMNS`; their first eight are the fields of a
:class:`~constrained_envs.interfaces.Measurement` (``f_n`` is its
``normal_force``). :data:`TRACE_VIEWS` names groups of columns (``q`` is
``q1, q2``): :meth:`Trace.arrays` returns them, and
:func:`constrained_envs.metrics.episode_metrics` reads them. A scenario with a
sensor model also records the sensed readings, columns :data:`SENSED_COLUMNS`
(views :data:`SENSED_VIEWS`).
"""

from __future__ import annotations

from functools import cache

import numpy as np

#: Columns of a trace row: time (s), ``q`` (rad), ``dq`` (rad/s), the true tool force (N, plane
#: frame), the normal force ``f_n`` (N), the applied (clipped) torque that led to the row (N m),
#: ``saturated`` (1.0 when the command was clipped) and ``contact_f_n``, the summed ``normalForce``
#: (N) of the simulation's tool-surface contact points.
TRACE_COLUMNS = ("t", "q1", "q2", "dq1", "dq2", "fx", "fz", "f_n", "tau1", "tau2", "saturated", "contact_f_n")
#: Named views of a trace: the columns each one spans (one column gives a 1-D view).
TRACE_VIEWS = {"t": ("t",), "q": ("q1", "q2"), "dq": ("dq1", "dq2"), "force": ("fx", "fz"), "f_n": ("f_n",),
               "tau": ("tau1", "tau2"), "saturated": ("saturated",), "contact_f_n": ("contact_f_n",)}
#: Columns of a sensed-reading row (a measurement without its time).
SENSED_COLUMNS = TRACE_COLUMNS[1:8]
SENSED_VIEWS = {f"sensed_{name}": TRACE_VIEWS[name] for name in ("q", "dq", "force", "f_n")}

#: Rows a :class:`Trace` starts with (65.5 s at 1 kHz, 6.3 MB); it doubles when full.
TRACE_CHUNK_ROWS = 1 << 16


@cache
def column_slice(columns: tuple[str, ...], view: tuple[str, ...]) -> int | slice:
    """Index (one column) or slice (consecutive columns) of ``view`` in a row of ``columns``."""
    first = columns.index(view[0])
    if columns[first:first + len(view)] != view:
        raise ValueError(f"columns {view} are not consecutive in {columns}")
    return first if len(view) == 1 else slice(first, first + len(view))


class Trace:
    """Rows of ``width`` floats (default: a :data:`TRACE_COLUMNS` row) of one episode.

    ``capacity`` is the most rows an episode can hold; the buffer starts with
    ``min(capacity, TRACE_CHUNK_ROWS)`` rows and doubles (up to ``capacity``)
    when full, so memory follows the rows written, not the episode's length.
    """

    def __init__(self, capacity: int, columns: tuple[str, ...] = TRACE_COLUMNS) -> None:
        self.capacity = int(capacity)
        self.columns = columns
        self.buffer = np.zeros((min(self.capacity, TRACE_CHUNK_ROWS), len(columns)))
        self.length = 0

    def append(self, row: tuple[float, ...]) -> None:
        """Store one row given in the order of :attr:`columns`."""
        try:
            self.buffer[self.length] = row
        except IndexError:
            self._grow()
            self.buffer[self.length] = row
        self.length += 1

    def extend(self, rows: list[tuple[float, ...]]) -> None:
        """Store ``rows`` (each as :meth:`append` takes it) in one block."""
        start, stop = self.length, self.length + len(rows)
        while stop > len(self.buffer):
            self._grow()
        if rows:
            self.buffer[start:stop] = rows
        self.length = stop

    def _grow(self) -> None:
        """Double the buffer (at most to ``capacity``); ``IndexError`` when it is full."""
        n = len(self.buffer)
        if n >= self.capacity:
            raise IndexError(f"the trace is full ({self.capacity} rows)")
        grown = np.empty((min(2 * n, self.capacity), self.buffer.shape[1]))
        grown[:n] = self.buffer
        self.buffer = grown

    def views(self, views: dict[str, tuple[str, ...]], start: int = 0, stop: int | None = None
              ) -> dict[str, np.ndarray]:
        """Rows ``start:stop`` (default: the filled rows) as the named ``views`` (array views)."""
        b = self.buffer[start:self.length if stop is None else stop]
        return {name: b[:, column_slice(self.columns, cols)] for name, cols in views.items()}

    def arrays(self) -> dict[str, np.ndarray]:
        """The filled rows of a :data:`TRACE_COLUMNS` trace as :data:`TRACE_VIEWS` (``saturated`` as bool)."""
        out = self.views(TRACE_VIEWS)
        out["saturated"] = out["saturated"] > 0.5
        return out

    def last(self, columns: int | slice) -> np.ndarray | float:
        """A copy of ``columns`` (a :func:`column_slice`) of the last filled row (row 0 when empty)."""
        value = self.buffer[max(self.length - 1, 0), columns]
        return value.copy() if isinstance(value, np.ndarray) else float(value)


__all__ = ["SENSED_COLUMNS", "SENSED_VIEWS", "TRACE_CHUNK_ROWS", "TRACE_COLUMNS", "TRACE_VIEWS", "Trace",
           "column_slice"]
