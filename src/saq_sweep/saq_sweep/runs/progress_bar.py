"""Progress of long commands: a tqdm bar on a terminal, plain log lines otherwise.

One home for how every long-running ``saq`` command reports progress (ISO-style log
lines are what a CI log or a cluster job's output file wants; a bar is what a person at
a terminal wants).  ``Progress(total, desc)`` is a context manager; ``step(note)``
counts one finished item (``note``: what it was, e.g. ``"ω = 8.16 rad/s converged"``).
Without a terminal on stderr it prints ``desc: k/total (pct) note, elapsed, ETA`` at
every tenth of the work (and at the end), to stderr -- once the run is more than
``QUIET_S`` seconds old (a short run stays quiet).
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import Any, TextIO

__all__ = ["Progress", "QUIET_S", "tracked"]

#: Without a terminal, runs that are this far (s) into their work print nothing yet.
QUIET_S = 2.0


def _size(stream: TextIO) -> tuple[int, int]:
    """The terminal's (columns, rows), 100 x 24 where it reports none (a fresh
    pseudo-terminal is 0 x 0, and tqdm then draws nothing at all)."""
    import os

    try:
        size = os.get_terminal_size(stream.fileno())
        cols, rows = size.columns, size.lines
    except (OSError, ValueError, AttributeError):
        cols, rows = 0, 0
    return (cols if cols > 0 else 100), (rows if rows > 0 else 24)


class Progress:
    def __init__(self, total: int, desc: str, *, unit: str = "it", stream: TextIO | None = None,
                 terminal: bool | None = None) -> None:
        self.total = max(0, int(total))
        self.desc = desc
        self.stream = stream if stream is not None else sys.stderr
        self.terminal = self.stream.isatty() if terminal is None else terminal
        self.done = 0
        self._t0 = time.monotonic()
        self._next_line = 1
        self._bar: Any = None
        if self.terminal:
            from tqdm import tqdm

            cols, rows = _size(self.stream)
            self._bar = tqdm(total=self.total, desc=desc, unit=unit, file=self.stream, leave=False, ncols=cols,
                             nrows=rows)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Remove the bar from the terminal (plain lines need nothing)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def step(self, note: str = "") -> None:
        self.done += 1
        if self._bar is not None:
            if note:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.update(1)
            return
        if self.total and (self.done * 10 >= self._next_line * self.total or self.done == self.total):
            while self._next_line * self.total <= self.done * 10:
                self._next_line += 1
            elapsed = time.monotonic() - self._t0
            if elapsed < QUIET_S:
                return  # a short run stays quiet
            eta = elapsed / self.done * (self.total - self.done)
            tail = f" {note}," if note else ""
            print(f"{self.desc}: {self.done}/{self.total} ({100 * self.done // self.total} %){tail} "
                  f"{elapsed:.1f} s elapsed, ETA {eta:.1f} s", file=self.stream, flush=True)


def tracked(items: Any, total: int, desc: str, *, unit: str = "it") -> list[Any]:
    """``list(items)``, with a :class:`Progress` stepped at each item as it arrives."""
    out = []
    with Progress(total, desc, unit=unit) as bar:
        for item in items:
            out.append(item)
            bar.step()
    return out
