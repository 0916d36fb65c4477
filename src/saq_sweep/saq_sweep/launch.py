"""Entry points of the sweep package's node executables (stop signals deferred:
``saq_plant.shared.entry_points``)."""

from __future__ import annotations

from saq_plant.shared.entry_points import run_main

__all__ = ["sweep", "road", "replay", "live"]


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
