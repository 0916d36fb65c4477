"""A sweep's results on disk as they are computed, and the state a ``--resume`` reads.

``saq sweep`` (both engines) appends every finished frequency's row to
``OUT/transmissibility.csv`` as soon as it is known -- header first, each write flushed
and fsynced -- so a killed run keeps every finished frequency.  Beside it,
``OUT/progress.jsonl`` holds one JSON line per finished frequency with everything
``run.yaml`` needs later (the reason of a non-converged row, stage shares, sliding):
the CSV holds only the columns of its format.  ``run.yaml`` is written at the start with
``completed: false`` and replaced (atomically) at the end with ``completed: true``;
the journal is removed then.  ``--resume`` reads the journal back
(:func:`read_journal`), rewrites the CSV from it (a row cut by the kill is dropped) and
goes on appending.

Plain Python, no ROS.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from saq_plant.shared.atomic import fsync_dir, write_atomic
from saq_plant.model.steady import Orbit, SteadyState, Transmissibility
from saq_plant.shared.errors import SaqError

__all__ = ["CSV_NAME", "RUN_YAML", "JOURNAL_NAME", "RowSink", "read_journal", "result_record", "result_from_record",
           "orbit_record", "first_difference", "durable_append", "ResumeError", "recorded_run"]

CSV_NAME = "transmissibility.csv"
RUN_YAML = "run.yaml"
JOURNAL_NAME = "progress.jsonl"

#: SteadyState fields kept in the journal (``history`` is not: it is written separately).
_FIELDS = ("omega_rad_s", "amplitude_m", "status", "periods", "T_acc", "T_susp", "T_tire", "reason",
           "switches_per_period", "lockup_fraction", "sliding_fraction", "sliding_surface", "peaks",
           "stage_fractions", "period_multiple", "floquet_radius", "unstable_floquet_radius", "final_state",
           "orbits")


def result_record(r: SteadyState) -> dict[str, Any]:
    """One journal line's content: JSON floats are ``repr`` and read back exactly."""
    out: dict[str, Any] = {}
    for name in _FIELDS:
        v = getattr(r, name)
        if name == "peaks":
            v = [float(x) for x in v]
        elif name == "stage_fractions":
            v = None if v is None else {k: float(x) for k, x in v.items()}
        elif name in ("periods", "period_multiple"):
            v = int(v)
        elif name == "final_state":
            v = [float(x) for x in v]
        elif name == "orbits":
            v = [orbit_record(o) for o in v]
        elif isinstance(v, float) or hasattr(v, "dtype"):
            v = float(v)
        out[name] = v
    return out


def result_from_record(d: dict[str, Any]) -> SteadyState:
    """The ``SteadyState`` of a journal line (without ``history``)."""
    kw = {name: d[name] for name in _FIELDS if name in d}
    for name in ("peaks", "final_state"):
        if name in kw:
            kw[name] = tuple(float(x) for x in kw[name])
    if "orbits" in kw:
        kw["orbits"] = tuple(Orbit(**{**o, "found_by": tuple(o["found_by"])}) for o in kw["orbits"])
    return SteadyState(**kw)


def orbit_record(o: Orbit) -> dict[str, Any]:
    """One ``Orbit`` as plain data (the journal, ``run.yaml``'s ``orbits``)."""
    return {"T_acc": float(o.T_acc), "T_susp": float(o.T_susp), "T_tire": float(o.T_tire),
            "period_multiple": int(o.period_multiple), "floquet_radius": float(o.floquet_radius),
            "found_by": list(o.found_by)}


def read_journal(out_dir: Path) -> list[SteadyState]:
    """The finished frequencies of an interrupted run, in order.  A last line cut by the
    kill (no newline, or not JSON) is left out: that frequency is computed again."""
    path = Path(out_dir) / JOURNAL_NAME
    if not path.exists():
        return []
    results = []
    text = path.read_text(encoding="utf-8")
    for line in text.split("\n")[:-1]:  # the part after the last newline is incomplete
        if not line.strip():
            continue
        try:
            results.append(result_from_record(json.loads(line)))
        except (ValueError, TypeError, KeyError):
            break  # damaged: nothing after it is trusted
    return results


def durable_append(fh: IO[str], text: str) -> None:
    """Append ``text`` and make it durable (flushed and fsynced) before returning."""
    fh.write(text)
    fh.flush()
    os.fsync(fh.fileno())


class ResumeError(SaqError):
    """``--resume`` cannot continue this folder; the message starts with ``--resume``."""


def recorded_run(out_dir: Path, command: str, now: dict[str, Any]) -> dict[str, Any]:
    """The ``run.yaml`` of an interrupted ``command`` (e.g. ``saq sweep``) in ``out_dir``,
    checked against the options of the resuming command ``now`` (its keys only, compared
    as ``run.yaml`` would hold them).  ``ResumeError`` when there is none, it is not
    readable or not that command's (the message starts with ``--resume``), or an option
    differs (``args`` = the message without a flag, and the first differing dotted
    ``run.yaml`` key: the caller names its flag).  A completed run is returned as it is
    (``completed: true``): the caller says there is nothing to resume."""
    import yaml

    from saq_sweep.io.runyaml import dump_yaml

    path = Path(out_dir) / RUN_YAML
    if not path.is_file():
        raise ResumeError(f"--resume: {out_dir} holds no run.yaml of an interrupted {command}")
    try:
        recorded = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ResumeError(f"--resume: {path} is not readable ({exc})") from None
    if not isinstance(recorded, dict) or recorded.get("command") != command:
        raise ResumeError(f"--resume: {path} is not the run.yaml of a {command}")
    if recorded.get("completed", False):
        return recorded
    here = yaml.safe_load(dump_yaml(now))  # compare what the file would hold
    diff = first_difference({k: recorded.get(k) for k in here}, here)
    if diff is not None:
        key, was, new = diff
        raise ResumeError(f"differs from the interrupted run in {out_dir} ({key}: {was!r} in its run.yaml, "
                          f"{new!r} now); resume with the same options", key)
    return recorded


class RowSink:
    """``OUT/transmissibility.csv`` and ``OUT/progress.jsonl``, appended row by row.

    ``done``: the rows already finished (``--resume``); the CSV and the journal are
    rewritten from them first (atomically, fsynced), so both end exactly where the
    journal's complete lines ended."""

    def __init__(self, out_dir: Path, done: Sequence[SteadyState] = ()) -> None:
        self.out_dir = Path(out_dir)
        self.csv_path = self.out_dir / CSV_NAME
        self.journal_path = self.out_dir / JOURNAL_NAME
        self.results: list[SteadyState] = list(done)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        csv = "".join(line + "\n" for line in [Transmissibility.CSV_HEADER,
                                              *(Transmissibility.result_row(r) for r in self.results)])
        journal = "".join(json.dumps(result_record(r)) + "\n" for r in self.results)
        write_atomic(self.journal_path, journal, durable=True)
        write_atomic(self.csv_path, csv, durable=True)
        self._csv: IO[str] | None = self.csv_path.open("a", encoding="utf-8", newline="")
        self._journal: IO[str] | None = self.journal_path.open("a", encoding="utf-8", newline="")

    def append(self, r: SteadyState) -> None:
        """Write one finished frequency: the journal line first, then the CSV row, each
        fsynced (a row in the CSV always has its journal line)."""
        if self._csv is None or self._journal is None:
            raise ValueError(f"{self.csv_path}: rows appended after the sweep was closed")
        durable_append(self._journal, json.dumps(result_record(r)) + "\n")
        durable_append(self._csv, Transmissibility.result_row(r) + "\n")
        self.results.append(r)

    def close(self) -> None:
        for fh in (self._csv, self._journal):
            if fh is not None:
                fh.close()
        self._csv = self._journal = None

    def finish(self) -> None:
        """The run completed: close and drop the journal (``run.yaml`` has it all now)."""
        self.close()
        self.journal_path.unlink(missing_ok=True)
        fsync_dir(self.out_dir)

    def __enter__(self) -> "RowSink":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def first_difference(recorded: Any, now: Any, prefix: str = "") -> tuple[str, Any, Any] | None:
    """The first key (dotted path) whose value differs between two option records, with
    both values; None when they are equal.  A key missing on one side differs."""
    if isinstance(recorded, dict) and isinstance(now, dict):
        for key in list(recorded) + [k for k in now if k not in recorded]:
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in recorded or key not in now:
                return path, recorded.get(key), now.get(key)
            diff = first_difference(recorded[key], now[key], path)
            if diff is not None:
                return diff
        return None
    if isinstance(recorded, float) and isinstance(now, float) and math.isnan(recorded) and math.isnan(now):
        return None
    return None if recorded == now else (prefix, recorded, now)
