"""``saq plot``: any CSV that SAQ writes, overlaid -- the data side (no matplotlib here).

:func:`read_table` reads one CSV (RFC 4180, as the ``csv`` module writes it) into a
:class:`Table`; :func:`table_kind` names its kind from the header; :func:`overlay` turns
tables, labels and the user's column choices into an :class:`Overlay` (panels of
labelled series), which ``saq_sweep.plots.transmissibility.plot_overlay`` draws.

Kinds and their defaults (``--x``/``--y``/``--logx``/``--logy`` override each):

* ``transmissibility`` (``saq sweep``/``saq report`` ``transmissibility.csv``, ``saq
  compare``'s ``compare.csv``, ``saq report``'s ``segments.csv``): T_acc, T_susp and
  T_tire against ω, one panel each, log-log (the thesis' Fig. 3.2 style); rows whose
  ``status`` is not ``converged`` are gaps.
* ``time_history`` (``saq road`` ``time_history*.csv``, ``saq sweep --history``): x1''
  against t, linear axes.
* ``metrics`` (``saq road`` ``metrics.csv``): a bar per row (law) of the weighted RMS
  acceleration a_w.
* ``table`` (anything else with a header and numbers, e.g. a design search's
  ``designs.csv``/``pareto.csv`` with gain and objective columns): the second numeric
  column against the first; markers only where x is not increasing (a cloud of designs),
  lines where it is.

A table with a ``label``, ``case`` or ``law`` column (``compare.csv``, ``road_study.csv``)
gives one series per value of it, named ``FILE LABEL: VALUE`` when several files are
overlaid.  Errors are :class:`PlotInputError` lines that start with the parameter.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from saq_sweep.plots.transmissibility import OMEGA_LABEL, PANELS
from saq_plant.shared.errors import SaqError

__all__ = ["PlotInputError", "Table", "Series", "Panel", "Overlay", "read_table", "table_kind", "overlay",
           "KINDS", "axis_label"]

#: Columns (a subset of the header) that make each kind, in the order they are tried.
KINDS: tuple[tuple[str, frozenset[str]], ...] = (
    ("transmissibility", frozenset({"omega_rad_s", "T_acc", "T_susp", "T_tire", "status"})),
    ("time_history", frozenset({"t_s", "x1ddot_m_s2"})),
    ("metrics", frozenset({"law", "rms_acc_wk_m_s2"})),
)
#: Default (x, y columns, log x, log y, style) of each kind; ``table``'s are its first numeric columns.
_DEFAULTS: dict[str, tuple[str, tuple[str, ...], bool, bool, str]] = {
    "transmissibility": ("omega_rad_s", ("T_acc", "T_susp", "T_tire"), True, True, "line"),
    "time_history": ("t_s", ("x1ddot_m_s2",), False, False, "line"),
    "metrics": ("law", ("rms_acc_wk_m_s2",), False, False, "bar"),
}
#: Columns whose values name a series (the first one present is used).
GROUP_COLUMNS = ("label", "case", "law")

#: Axis labels of SAQ's columns (thesis notation); others get :func:`axis_label`'s unit guess.
_LABELS = {
    "omega_rad_s": OMEGA_LABEL,
    **{attr: ylabel for attr, ylabel, _ in PANELS},
    "t_s": r"time $t$  [s]",
    "x1ddot_m_s2": r"$\ddot x_1$  [m/s$^2$]",
    "rms_acc_wk_m_s2": r"$a_w$ (ISO 2631-1 Wk RMS)  [m/s$^2$]",
}
_UNITS = (("_rad_s", "rad/s"), ("_m_s2", "m/s²"), ("_m_s1_75", "m/s^1.75"), ("_m_s", "m/s"), ("_Ns_m", "N·s/m"),
          ("_N_m", "N/m"), ("_N", "N"), ("_m", "m"), ("_s", "s"), ("_kg", "kg"))


class PlotInputError(SaqError):
    """Bad input to ``saq plot``: the message starts with the parameter it names."""


def axis_label(column: str) -> str:
    """The axis label of a column: SAQ's notation where known, else the name and the unit
    its suffix spells (``rms_susp_m`` -> ``rms_susp  [m]``)."""
    if column in _LABELS:
        return _LABELS[column]
    for suffix, unit in _UNITS:
        if column.endswith(suffix) and len(column) > len(suffix):
            return f"{column[: -len(suffix)]}  [{unit}]"
    return column


@dataclass(frozen=True)
class Table:
    """One CSV: its path, header and rows of text cells."""

    path: Path
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    def column(self, name: str, param: str) -> tuple[str, ...]:
        if name not in self.columns:
            raise PlotInputError(f"{param}: no column {name!r} in {self.path} (its columns: {', '.join(self.columns)})")
        i = self.columns.index(name)
        return tuple(r[i] if i < len(r) else "" for r in self.rows)

    def numeric(self, name: str, param: str) -> np.ndarray:
        """The column as floats (an empty cell is NaN); PlotInputError if a cell is text."""
        out = np.empty(len(self.rows))
        for k, cell in enumerate(self.column(name, param)):
            try:
                out[k] = float(cell) if cell.strip() else math.nan
            except ValueError:
                raise PlotInputError(f"{param}: column {name!r} of {self.path} is not numeric "
                                     f"(row {k + 2}: {cell!r})") from None
        return out

    def is_numeric(self, name: str) -> bool:
        try:
            self.numeric(name, "")
        except PlotInputError:
            return False
        return True


def read_table(path: Path) -> Table:
    """Read a CSV with a header; PlotInputError (``CSV: ...``) if it cannot be read, is
    empty or has no data rows."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise PlotInputError(f"CSV: cannot read {path}: {reason}") from None
    if not rows:
        raise PlotInputError(f"CSV: {path} is empty (no header)")
    header = tuple(c.strip() for c in rows[0])
    if len(set(header)) != len(header) or not all(header):
        raise PlotInputError(f"CSV: {path}: the first line is not a header of distinct column names")
    if len(rows) < 2:
        raise PlotInputError(f"CSV: {path} has a header but no data rows")
    return Table(path, header, tuple(tuple(r) for r in rows[1:]))


def table_kind(table: Table) -> str:
    """``transmissibility``, ``time_history``, ``metrics`` or ``table`` (by the header)."""
    cols = set(table.columns)
    for kind, needed in KINDS:
        if needed <= cols:
            return kind
    return "table"


@dataclass(frozen=True)
class Series:
    """One line (or bar set) of a panel: ``x`` floats, or category names for bars."""

    label: str
    x: np.ndarray | tuple[str, ...]
    y: np.ndarray
    #: rows left out as gaps (status not ``converged``)
    gaps: int = 0


@dataclass(frozen=True)
class Panel:
    column: str
    ylabel: str
    series: tuple[Series, ...]


@dataclass(frozen=True)
class Overlay:
    """What ``saq plot`` draws: panels sharing one x column."""

    kind: str
    x: str
    xlabel: str
    panels: tuple[Panel, ...]
    logx: bool
    logy: bool
    #: ``line``, ``scatter`` (markers) or ``bar`` (categorical x)
    style: str


def _defaults(table: Table, kind: str) -> tuple[str, tuple[str, ...], bool, bool, str]:
    if kind in _DEFAULTS:
        return _DEFAULTS[kind]
    numeric = [c for c in table.columns if table.is_numeric(c)]
    if len(numeric) < 2:
        raise PlotInputError(f"CSV: {table.path} has fewer than two numeric columns; name them with --x and --y")
    return numeric[0], (numeric[1],), False, False, "line"


def _groups(table: Table, x: str) -> list[tuple[str, list[int]]]:
    """(value, row indices) per value of the first group column (not the x column itself);
    one group of every row without one."""
    for g in GROUP_COLUMNS:
        if g in table.columns and g != x:
            values = table.column(g, "CSV")
            order: dict[str, list[int]] = {}
            for i, v in enumerate(values):
                order.setdefault(v, []).append(i)
            if len(order) > 1:
                return list(order.items())
    return [("", list(range(len(table.rows))))]


def overlay(tables: Sequence[Table], labels: Sequence[str], *, x: str | None = None,
            y: Sequence[str] | None = None, logx: bool | None = None, logy: bool | None = None) -> Overlay:
    """The overlay of ``tables`` (each named by ``labels[i]``): defaults from the first
    table's kind; every named column must exist in every table."""
    if not tables:
        raise PlotInputError("CSV: no files given")
    if len(labels) != len(tables):
        raise PlotInputError(f"--label: give one label per CSV ({len(tables)}), got {len(labels)}")
    kind = table_kind(tables[0])
    dx, dy, dlogx, dlogy, style = _defaults(tables[0], kind)
    x = x or dx
    ys = tuple(y) if y else dy
    if x != dx:
        style = "line"
    categorical = not all(t.is_numeric(x) for t in tables if x in t.columns)
    if categorical:
        style = "bar"
    elif style == "bar":
        style = "line"
    panels = []
    for col in ys:
        series: list[Series] = []
        for table, label in zip(tables, labels):
            yv = table.numeric(col, "--y")
            xv: np.ndarray | tuple[str, ...] = table.column(x, "--x") if categorical else table.numeric(x, "--x")
            gaps = np.zeros(len(yv), dtype=bool)
            if "status" in table.columns and kind == "transmissibility":
                gaps = np.array([s != "converged" for s in table.column("status", "CSV")], dtype=bool)
                yv = np.where(gaps, math.nan, yv)
            for value, rows in (_groups(table, x) if not categorical else [("", list(range(len(yv))))]):
                name = label if not value else (value if len(tables) == 1 else f"{label}: {value}")
                idx = np.asarray(rows, dtype=int)
                gx = tuple(xv[i] for i in rows) if categorical else np.asarray(xv)[idx]
                series.append(Series(name, gx, yv[idx], int(gaps[idx].sum())))
        panels.append(Panel(col, axis_label(col), tuple(series)))
    if style == "line" and any(not isinstance(s.x, tuple) and len(s.x) > 1 and np.any(np.diff(s.x) < 0)
                               for p in panels for s in p.series):
        style = "scatter"  # a cloud (designs, a Pareto set): no line through it
    return Overlay(kind, x, axis_label(x), tuple(panels), dlogx if logx is None else logx,
                   dlogy if logy is None else logy, style)
