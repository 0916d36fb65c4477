"""Entry point of the ``plant`` executable (stop signals deferred: ``saq_plant.shared.entry_points``)."""

from __future__ import annotations

from saq_plant.shared.entry_points import run_main

__all__ = ["plant"]


def plant() -> int:
    """``plant``: :func:`saq_plant.node.main`."""
    return run_main("saq_plant.node")
