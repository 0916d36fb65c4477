"""Where a design search runs: in this process, or on Dask distributed.

* ``none``: serial, in this process (Dask is not imported).
* ``local``: a ``distributed.LocalCluster`` of one single-threaded worker process per
  core (``--workers``), every address on 127.0.0.1, no dashboard, no worker profiler
  and no memory limit (``LOCAL_CONFIG``).
* ``tcp://HOST:PORT``: a running scheduler (``dask scheduler``, dask-jobqueue,
  dask-kubernetes; docs/cli.md, "saq design", says how), whose workers have SAQ installed.

The problem (``DesignProblem``: the car, the law, the metrics) is sent to every worker
once (``Client.scatter(..., broadcast=True)``); a task then carries only its designs'
indices and gains, and the code it runs (``evaluate_chunk``) is imported on the worker
from the installed packages -- pickled by reference, not shipped per task.  Designs are
chunked so that Dask's per-task cost (about a millisecond; ``benchmarks/bench_design.py``
measures it) stays small next to the work: :func:`chunk_size`.

Results do not depend on where they ran: each design is computed by the same pure
function from the same inputs, whatever process holds it.
"""

from __future__ import annotations

import contextlib
import logging
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from saq_plant.shared.entry_points import defer_stop_signals, release_stop_signals, stop_signals_deferred

from saq_sweep.design.problem import DesignError, DesignProblem, DesignRow, evaluate_chunk

__all__ = ["SchedulerError", "parse_scheduler", "chunk_size", "Executor", "open_executor", "chunks_of",
           "TARGET_CHUNK_S", "LOCAL_CONFIG"]

#: Dask settings of the embedded ``local`` cluster (``open_executor``).  On a machine whose
#: cores all compute, every periodic callback of the scheduler (in this process) takes
#: CPU from a worker: the workers' profiler and GIL monitor go; the event-loop health
#: tick (every 20 ms by default), the system monitor (500 ms) and work stealing (100 ms;
#: with the scheduler's task queuing nothing is left to steal among equal workers) run
#: less or not at all -- the scheduler process's CPU falls from about 2.9 % to 1.4 % of
#: a core while the workers compute (measured with 250 ms tasks on 2 workers).
LOCAL_CONFIG: dict[str, Any] = {"distributed.worker.profile.enabled": False,
                                "distributed.admin.system-monitor.gil.enabled": False,
                                "distributed.admin.tick.interval": "200ms",
                                "distributed.admin.system-monitor.interval": "5s",
                                "distributed.scheduler.work-stealing": False}

#: Seconds of work a chunk aims at, at least: Dask's ~1 ms per task is then ~0.5 % overhead.
TARGET_CHUNK_S = 0.2
#: Tasks per second the scheduler is asked for, at most: a tenth of the ~1 000 per second
#: that its ~1 ms per task allows (distributed.dask.org), so that it never limits a large
#: cluster (with 1 000 workers a chunk holds >= 10 s of work).
MAX_TASK_RATE_HZ = 100.0


class SchedulerError(DesignError):
    """The scheduler cannot be reached or has no workers."""


def parse_scheduler(text: str) -> str:
    """``none``, ``local`` or ``tcp://HOST:PORT``."""
    if text in ("none", "local"):
        return text
    if re.fullmatch(r"tcp://[A-Za-z0-9_.\-\[\]:]+:\d{1,5}", text):
        return text
    raise SchedulerError(f"--scheduler: expected none, local or tcp://HOST:PORT, got {text!r}")


def chunk_size(n_designs: int, workers: int, seconds_per_design: float) -> int:
    """Designs per task: enough for ``TARGET_CHUNK_S`` of work and for at most
    ``MAX_TASK_RATE_HZ`` tasks per second over all workers, but at least four tasks per
    worker (so that the last tasks do not leave workers idle) when there are enough
    designs."""
    if n_designs <= 0:
        return 1
    target_s = max(TARGET_CHUNK_S, workers / MAX_TASK_RATE_HZ)
    want = math.ceil(target_s / max(seconds_per_design, 1e-6))
    spread = math.ceil(n_designs / max(1, 4 * workers))
    return max(1, min(want, spread))


def chunks_of(items: Sequence[Any], size: int) -> list[list[Any]]:
    return [list(items[k:k + size]) for k in range(0, len(items), size)]


@dataclass
class Executor:
    """Runs chunks of designs; ``client`` is None for the serial executor."""

    scheduler: str
    workers: int
    client: Any = None

    def run(self, problem: DesignProblem, chunks: Sequence[Sequence[tuple[int, tuple[float, ...]]]]
            ) -> Iterator[list[DesignRow]]:
        """Each chunk's rows, as chunks finish (any order)."""
        for _, rows in self.map(evaluate_chunk, problem, [list(c) for c in chunks]):
            yield rows

    def map(self, fn: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """``(k, fn(shared, items[k]))`` as each task finishes (any order on Dask).  ``fn``
        must be importable on the workers (it is pickled by reference); ``shared`` is sent
        to every worker once."""
        if self.client is None:
            for k, item in enumerate(items):
                yield k, fn(shared, item)
            return
        from distributed import as_completed

        scattered = self.client.scatter(shared, broadcast=True, hash=False)
        futures = [self.client.submit(fn, scattered, item, pure=False) for item in items]
        index = {f.key: k for k, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:  # interrupted (Ctrl-C, or the caller stopped): nothing left running
            self.client.cancel(futures)

    def record(self) -> dict[str, Any]:
        return {"scheduler": self.scheduler, "workers": self.workers}


@contextlib.contextmanager
def _quiet_logger(name: str, level: int = logging.ERROR) -> Iterator[None]:
    """Logger ``name`` at ``level`` at least while the block runs (``silence_logs`` quiets
    the cluster's processes; this one logs its INFO lines as a stopped run closes)."""
    logger = logging.getLogger(name)
    before = logger.level
    logger.setLevel(max(level, before))
    try:
        yield
    finally:
        logger.setLevel(before)


@contextlib.contextmanager
def open_executor(scheduler: str, workers: int | None, *, connect_timeout_s: float = 10.0,
                  workers_timeout_s: float = 60.0) -> Iterator[Executor]:
    """The executor of ``--scheduler`` (``parse_scheduler``); ``SchedulerError`` when a
    ``tcp://`` scheduler cannot be reached or no worker joins it."""
    if scheduler == "none":
        yield Executor("none", 1)
        return
    from distributed import Client, LocalCluster

    if scheduler == "local":
        import dask

        from saq_sweep.runs.forkmap import default_jobs

        n = workers or default_jobs()
        # The workers' statistical profiler (a stack sample every 10 ms), GIL monitor and
        # the nannies' memory polling cost about a tenth of a design's CPU on this
        # 2-core machine (benchmarks/bench_design.py); a design needs little memory.
        with dask.config.set(LOCAL_CONFIG), _quiet_logger("distributed"), contextlib.ExitStack() as stack:
            # A stop while the workers start waits until the cluster can be closed: a
            # KeyboardInterrupt inside LocalCluster() leaves it to Dask's atexit close,
            # which fails with a traceback on workers still starting (issue 30).  The
            # workers log CRITICAL only: a stopped run closes the scheduler under them and
            # a heartbeat in flight logged "Failed to communicate with scheduler" with its
            # traceback; a failed task reaches the user through the client all the same.
            deferred = stop_signals_deferred()
            defer_stop_signals()
            try:
                cluster = stack.enter_context(LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                    silence_logs=logging.CRITICAL, memory_limit=0))
                client = stack.enter_context(Client(cluster))
            finally:
                if not deferred:
                    release_stop_signals()
            yield Executor("local", n, client)
        return
    try:
        client = Client(scheduler, timeout=f"{connect_timeout_s}s")
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"--scheduler: no Dask scheduler answers at {scheduler} ({exc})") from None
    try:
        try:
            client.wait_for_workers(workers or 1, timeout=workers_timeout_s)
        except TimeoutError:
            raise SchedulerError(f"--scheduler: {scheduler} has no {workers or 1} worker(s) after "
                                 f"{workers_timeout_s:g} s") from None
        n = len(client.scheduler_info().get("workers", {}))
        yield Executor(scheduler, n, client)
    finally:
        client.close()
