"""Entry point of the ``controller`` executable (stop signals deferred: ``saq_plant.launch``)."""

from __future__ import annotations

from saq_plant.launch import run_main

__all__ = ["controller"]


def controller() -> int:
    """``controller``: :func:`saq_controller.node.main`."""
    return run_main("saq_controller.node")
