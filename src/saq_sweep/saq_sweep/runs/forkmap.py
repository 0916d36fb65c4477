"""Order-preserving parallel map on a process pool (``saq sweep --jobs``, ``saq compare``,
``saq road-study``, the demo's dense curves).

Every frequency of an ideal-engine sweep is independent, so a sweep splits over the
CPUs.  The pool is the standard library's ``concurrent.futures.ProcessPoolExecutor``
with the ``fork`` start method: about 25 ms to start two workers, where Dask's
``LocalCluster`` (what ``saq design`` runs on, for thousands of sweeps and for
clusters) takes about 3 s -- longer than most single sweeps.  The mapped function is
usually a closure over the car and the law, which plain pickle refuses: it is pickled
once with cloudpickle (Dask's own serializer) and sent with each task as bytes.
Workers ignore SIGINT: an interrupt reaches the parent, which cancels what is left and
shuts the pool down.  On Linux a worker also dies with its parent (``prctl``
``PR_SET_PDEATHSIG``): a ``saq sweep`` killed with SIGKILL used to leave its workers
blocked for good on the task queue, whose write end the sibling workers hold open.
Without ``fork`` (Windows) or with ``jobs <= 1`` it is a plain serial map, with
identical results.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")

__all__ = ["fork_map", "fork_imap", "default_jobs"]


def default_jobs() -> int:
    """CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


#: ``prctl`` option of Linux's <sys/prctl.h>: the signal a process gets when its parent dies.
PR_SET_PDEATHSIG = 1


def _worker_init(parent_pid: int) -> None:
    """Each worker: SIGINT ignored (the parent handles it), and SIGKILL when the parent
    dies.  The standard library has no call for the latter, so it is ``prctl`` through
    ctypes; where that does not exist (not Linux) the worker only ignores SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import ctypes

    try:
        prctl = ctypes.CDLL(None).prctl
    except (OSError, AttributeError):
        return
    if prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0 and os.getppid() != parent_pid:
        os._exit(1)  # the parent died before the death signal was armed


def _call(payload: bytes, item: Any) -> Any:
    import cloudpickle

    return cloudpickle.loads(payload)(item)


def _pool(jobs: int) -> Any:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"),
                               initializer=_worker_init, initargs=(os.getpid(),))


def _parallel(jobs: int, n_items: int) -> int:
    """Workers to use (0: run serially)."""
    jobs = min(int(jobs), n_items)
    return jobs if jobs > 1 and hasattr(os, "fork") else 0


def fork_map(func: Callable[[T], R], items: Sequence[T], jobs: int) -> list[R]:
    """``[func(x) for x in items]``, computed by up to ``jobs`` worker processes."""
    return list(fork_imap(func, items, jobs))


def fork_imap(func: Callable[[T], R], items: Sequence[T], jobs: int) -> Iterator[R]:
    """``func(x) for x in items``, in order, computed by up to ``jobs`` worker processes;
    each result is yielded as soon as it and every one before it are known.  An
    exception in a worker is re-raised here; on any error, on an interrupt or when the
    consumer stops early, the tasks not started are cancelled and the pool is shut down."""
    items = list(items)
    n = _parallel(jobs, len(items))
    if not n:
        for x in items:
            yield func(x)
        return
    import cloudpickle

    payload = cloudpickle.dumps(func)
    pool = _pool(n)
    futures = []
    try:
        futures = [pool.submit(_call, payload, x) for x in items]
        for fut in futures:
            yield fut.result()
    finally:
        for fut in futures:
            fut.cancel()
        pool.shutdown(wait=True, cancel_futures=True)
