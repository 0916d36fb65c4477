"""What every node executable's entry point shares: SIGINT/SIGTERM deferred from its first line.

A stop signal that arrives while a node starts -- importing rclpy and numpy (about a
second), ``rclpy.init``, building the node (which may open a bag) -- would otherwise
interrupt whatever runs: a ``KeyboardInterrupt`` traceback from deep inside an import,
or rcl's "Failed to publish log message to rosout" from a node whose context the
signal shut down mid-construction.  So the console scripts and the ``ros2 run``
launchers (``lib/<pkg>/<exe>``) enter here: :func:`run_main` blocks both signals
(``pthread_sigmask``: a blocked signal stays pending, it is not lost) before importing
the node's module, and ``saq_plant.shared.ros_support.run_node`` releases them once the node
is built, where the Jazzy shutdown path (quiet ``KeyboardInterrupt`` /
``ExternalShutdownException``, node destroyed, bag finalized) handles them.  Threads
started meanwhile (DDS, BLAS) inherit the mask, so the signal reaches the main thread.

Python's own start-up (about 0.1 s before the first line of the entry point) is
outside SAQ's reach.  This module imports nothing heavy.
"""

from __future__ import annotations

import importlib
import signal

__all__ = ["STOP_SIGNALS", "defer_stop_signals", "release_stop_signals", "stop_signals_deferred",
           "ignore_stop_signals", "run_main"]

#: What stops a node: Ctrl-C (``ros2 run``, ``kill -INT``) and ``kill`` / systemd / launch.
STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


def defer_stop_signals() -> None:
    """Block SIGINT and SIGTERM in this thread (pending until released)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)


def release_stop_signals() -> None:
    """Unblock them: a pending one is delivered now (Python runs its handler next)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def ignore_stop_signals() -> None:
    """Ignore both from now on, in every thread: an executable whose work is done and
    that is about to exit.  (Blocking covers only the calling thread; DDS, Dask or tqdm
    threads started while they were released would take the signal, and with the
    default disposition back in place it would kill the process, its status lost.)"""
    for s in STOP_SIGNALS:
        signal.signal(s, signal.SIG_IGN)


def stop_signals_deferred() -> bool:
    """Whether both are blocked in this thread now (an entry point of this module ran)."""
    return STOP_SIGNALS <= signal.pthread_sigmask(signal.SIG_BLOCK, ())


def run_main(module: str) -> int:
    """Import ``module`` with the stop signals deferred and return its ``main()``.

    ``main`` releases them while it runs and, entered with them deferred, ignores them
    once it is done (:func:`ignore_stop_signals`): a signal while the interpreter then
    exits is moot (the work is finished) and would otherwise turn the exit status into
    death by the signal, with no line."""
    defer_stop_signals()
    return int(importlib.import_module(module).main() or 0)

