"""Entry points of the sweep package's node executables (stop signals deferred:
``saq_plant.launch``)."""

from __future__ import annotations

from saq_plant.launch import run_main

__all__ = ["sweep", "road", "replay", "live"]


def sweep() -> int:
    """``sweep``: :func:`saq_sweep.node.main`."""
    return run_main("saq_sweep.node")


def road() -> int:
    """``road``: :func:`saq_sweep.road_node.main`."""
    return run_main("saq_sweep.road_node")


def replay() -> int:
    """``replay``: :func:`saq_sweep.replay_node.main`."""
    return run_main("saq_sweep.replay_node")


def live() -> int:
    """``live``: :func:`saq_sweep.live_node.main`."""
    return run_main("saq_sweep.live_node")
