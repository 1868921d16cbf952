"""What a figure draws, as a CSV beside its PNG, so that figures are compared through their data.

A PNG's bytes change with the last bit of any value drawn (and with the
matplotlib version), so a reproduction check that compares PNG bytes says
"differs" on every other machine. :func:`save_figure` saves the PNG and
``<name>.csv`` beside it, with one block of rows per drawn element of each
axes (lines, bars, error-bar segments, image cells), read back from the
matplotlib artists after drawing, so the CSV holds what is on the page:

* ``axes`` (index), ``title``, ``kind`` (``line``, ``bar``, ``segment``,
  ``image``), ``element`` (index within its kind on those axes), ``label``
  (the legend label or tick label), ``n`` (the element's number of points),
  ``point``: for a line, ``0 .. 10`` at evenly spaced indices of its points
  (first and last included) and ``min`` / ``max`` (the extremes of its y values);
* ``x, y``: the data values (6 significant digits, for reading);
* ``u, v``: the same point in axes-fraction coordinates (0..1 across the
  panel, after the axis scale and limits: a log axis, clipping or a limit
  change shows), which the reproduction check compares with a tolerance in
  fractions of the panel (:data:`agents.experiments.tolerances.FIGURE_TOLERANCE`).
  ``min`` / ``max`` rows have only ``v`` (where on a plateau the extreme is
  reached is round-off).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_write_text

#: Columns of a figure's data CSV.
FIGURE_COLUMNS = ("axes", "title", "kind", "element", "label", "n", "point", "x", "y", "u", "v")
#: Key columns of a figure's data CSV (rows are matched on them).
FIGURE_KEY = ("axes", "kind", "element", "point")
#: Evenly spaced points kept per line (first and last included), besides its min and max.
LINE_POINTS = 11


def data_path(png: str | Path) -> Path:
    """The data CSV of the figure ``png``: the same name with ``.csv``."""
    return Path(png).with_suffix(".csv")


def save_figure(fig: Any, path: str | Path, **savefig_kwargs: Any) -> Path:
    """``fig.savefig(path, ...)`` and the figure's data to :func:`data_path` (atomically); returns ``path``."""
    path = Path(path)
    fig.savefig(path, **savefig_kwargs)  # draws: the limits and layout below are those of the PNG
    atomic_write_text(data_path(path), figure_csv(fig))
    return path


def _fmt(value: float, digits: str) -> str:
    return "" if value is None or not math.isfinite(value) else format(float(value), digits)


def _to_axes(ax: Any, xy: np.ndarray) -> np.ndarray:
    """Data coordinates (n, 2) to axes fractions (through the axis scales and the view limits)."""
    with np.errstate(all="ignore"):
        return (ax.transScale + ax.transLimits).transform(xy)


def _line_rows(ax: Any, x: np.ndarray, y: np.ndarray) -> list[tuple[str, float, float, float, float]]:
    """``(point, x, y, u, v)`` rows of one line: :data:`LINE_POINTS` evenly spaced points, min and max."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = len(y)
    rows: list[tuple[str, float, float, float, float]] = []
    if n:
        idx = np.unique(np.round(np.linspace(0, n - 1, min(LINE_POINTS, n))).astype(int))
        uv = _to_axes(ax, np.column_stack([x[idx], y[idx]]))
        rows += [(str(k), x[i], y[i], uv[k, 0], uv[k, 1]) for k, i in enumerate(idx)]
        finite = np.isfinite(y)
        if finite.any():
            for name, value in (("min", np.min(y[finite])), ("max", np.max(y[finite]))):
                v = _to_axes(ax, np.array([[x[0], value]]))[0, 1]
                rows.append((name, math.nan, value, math.nan, v))
    return rows


def _elements(ax: Any) -> list[tuple[str, str, int, list[tuple[str, float, float, float, float]]]]:
    """``(kind, label, n, rows)`` of every element drawn on ``ax``, in drawing order per kind."""
    out = []
    for line in ax.get_lines():
        y = line.get_ydata()
        out.append(("line", line.get_label(), len(y), _line_rows(ax, line.get_xdata(), y)))
    ticks = {round(float(t), 9): lab.get_text() for t, lab in zip(ax.get_xticks(), ax.get_xticklabels())}
    for patch in ax.patches:
        if hasattr(patch, "get_height") and hasattr(patch, "get_x"):
            xc, h = patch.get_x() + patch.get_width() / 2, patch.get_height()
            u, v = _to_axes(ax, np.array([[xc, h]]))[0]
            out.append(("bar", ticks.get(round(float(xc), 9), ""), 1, [("top", xc, h, u, v)]))
    for coll in ax.collections:
        for seg in getattr(coll, "get_segments", lambda: [])():
            seg = np.asarray(seg, dtype=float)
            uv = _to_axes(ax, seg)
            out.append(("segment", coll.get_label(), len(seg),
                        [(str(k), seg[k, 0], seg[k, 1], uv[k, 0], uv[k, 1]) for k in range(len(seg))]))
    for im in ax.get_images():
        a = np.ma.filled(np.ma.asarray(im.get_array(), dtype=float), np.nan)
        out.append(("image", im.get_label(), a.size,
                    [(f"{i},{j}", j, i, math.nan, a[i, j]) for i in range(a.shape[0]) for j in range(a.shape[1])]))
    return out


def figure_rows(fig: Any) -> list[dict[str, str]]:
    """The rows of :func:`figure_csv` (every value a string, as in the file)."""
    rows = []
    for a, ax in enumerate(fig.axes):
        count: dict[str, int] = {}
        for kind, label, n, points in _elements(ax):
            e = count.get(kind, 0)
            count[kind] = e + 1
            for point, x, y, u, v in points:
                rows.append({"axes": str(a), "title": ax.get_title(), "kind": kind, "element": str(e),
                             "label": label, "n": str(n), "point": point, "x": _fmt(x, ".6g"), "y": _fmt(y, ".6g"),
                             "u": _fmt(u, ".6f"), "v": _fmt(v, ".6f")})
    return rows


def figure_csv(fig: Any) -> str:
    """The data of a drawn figure as CSV text (:data:`FIGURE_COLUMNS`; see the module docstring)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=FIGURE_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(figure_rows(fig))
    return buf.getvalue()


__all__ = ["FIGURE_COLUMNS", "FIGURE_KEY", "LINE_POINTS", "data_path", "figure_csv", "figure_rows", "save_figure"]
