"""Entry points of the sweep package's executables -- the node launchers and ``saq`` -- with the
stop signals deferred from their first line (``saq_plant.shared.entry_points``)."""

from __future__ import annotations

from saq_plant.shared.entry_points import defer_stop_signals, run_main

__all__ = ["sweep", "road", "replay", "live", "saq"]


def sweep() -> int:
    """``sweep``: :func:`saq_sweep.nodes.sweep.main`."""
    return run_main("saq_sweep.nodes.sweep")


def road() -> int:
    """``road``: :func:`saq_sweep.nodes.road.main`."""
    return run_main("saq_sweep.nodes.road")


def replay() -> int:
    """``replay``: :func:`saq_sweep.nodes.replay.main`."""
    return run_main("saq_sweep.nodes.replay")


def live() -> int:
    """``live``: :func:`saq_sweep.nodes.live.main`."""
    return run_main("saq_sweep.nodes.live")


def saq() -> int:
    """``saq``: :func:`saq_sweep.cli.main`, imported with the stop signals deferred (a
    SIGINT or SIGTERM while the command's modules import is handled by ``main``, not
    printed as a ``KeyboardInterrupt`` traceback or a silent exit 143)."""
    defer_stop_signals()
    from saq_sweep.cli import main

    return main()  # (returns with them ignored: a signal while the interpreter exits is moot)
