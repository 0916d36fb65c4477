"""One home for the benchmarks' results files: ``benchmarks/results/<name>.json``.

Every benchmark script calls :func:`write_results` at the end with what it printed, so
that a number in the documentation can be traced to a file, the script that wrote it,
its arguments, the date, the machine and the commit (the docs' performance page reads
these files when ``mkdocs build`` runs; ``docs/hooks/generate.py``).  Standard library
only; the file is replaced atomically (temporary file + ``os.replace``).

    {"script": "benchmarks/bench_sink.py", "date": "2026-12-21T21:30:00Z",
     "machine": {"platform": ..., "cpu_count": 2, "cpu_model": ..., "python": "3.11.9"},
     "commit": "b86bd82...", "tree_dirty": true, "args": ["--rounds", "3"],
     "env": {"PYTHONPATH": "src/saq_plant:..."},
     "results": {...}}

``results`` is the script's own dict: scalars, lists of rows (dicts with the same keys,
rendered as a table) and nested dicts (a sub-section each).  NaN and infinities are
written as ``null``.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["RESULTS_DIR", "write_results"]

ROOT = Path(__file__).resolve().parents[1]
#: Where the results files live (committed; the docs include them at build time).
RESULTS_DIR = Path(__file__).resolve().parent / "results"


def _git(*args: str) -> str | None:
    try:
        proc = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=10,
                              check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def _plain(value: Any) -> Any:
    """``value`` as JSON-ready Python: tuples as lists, numpy scalars as numbers, NaN/inf as None."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, Sequence):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return _plain(value.tolist())
    if isinstance(value, Path):
        return str(value)
    return str(value)


def write_results(name: str, data: dict, *, script: str, args: Sequence[str] | None = None) -> Path:
    """Write ``data`` to ``benchmarks/results/<name>.json`` with its provenance; return the path.

    ``script``: the benchmark's path (``__file__``; stored relative to the repository
    root); ``args``: its command-line arguments (default ``sys.argv[1:]``).
    """
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"write_results: name: {name!r} is not a plain file name")
    path = Path(script).resolve()
    try:
        script_rel = path.relative_to(ROOT).as_posix()
    except ValueError:
        script_rel = path.as_posix()
    # Uncommitted changes to anything but the results files themselves (a run of several
    # benchmarks rewrites them one after the other; that is not a change to what is timed).
    status = _git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)benchmarks/results")
    record = {
        "script": script_rel,
        "date": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z"),
        "machine": {
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "cpu_model": _cpu_model(),
            "python": platform.python_version(),
            "loadavg_at_end": [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None,
        },
        "commit": _git("rev-parse", "HEAD"),
        "tree_dirty": None if status is None else bool(status),
        "args": list(sys.argv[1:] if args is None else args),
        "env": {k: os.environ[k] for k in ("PYTHONPATH", "FASTRTPS_DEFAULT_PROFILES_FILE") if os.environ.get(k)},
        "results": _plain(data),
    }
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    out = RESULTS_DIR / f"{name}.json"
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=RESULTS_DIR)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(record, fh, indent=1, ensure_ascii=False, allow_nan=False)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it 0600; the file is committed
        os.replace(tmp, out)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    print(f"results: {out.relative_to(ROOT) if out.is_relative_to(ROOT) else out}", flush=True)
    return out
