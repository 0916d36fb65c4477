"""Entry point of the ``controller`` executable (stop signals deferred: ``saq_plant.shared.entry_points``)."""

from __future__ import annotations

from saq_plant.shared.entry_points import run_main

__all__ = ["controller"]


def controller() -> int:
    """``controller``: :func:`saq_controller.node.main`."""
    return run_main("saq_controller.node")
