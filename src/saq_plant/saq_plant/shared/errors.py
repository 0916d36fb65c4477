"""One family for every user error SAQ raises: :class:`SaqError`.

A user error is bad input -- a parameter out of range, an unknown law, a bag that is no
bag -- and its message starts with the name of the parameter it concerns
(``"m1_kg: must be > 0 (got -1)"``), so that the command line prints it as one line
``saq <cmd>: error: <parameter>: <problem>`` and a node as one log line, without a
traceback.  Every domain error class (``ParameterError``, ``LawError``, ``RoadError``,
``BagError``, ``CliError``, ...) derives from it, so each boundary catches it in one
place: ``saq_sweep.cli.main`` and ``saq_plant.shared.ros_support.run_node``.

It derives from ``ValueError`` because that is what bad input is in Python (scipy's
``integrate`` raises ``ValueError`` the same way); code that caught ``ValueError`` before
still does.
"""

from __future__ import annotations

__all__ = ["SaqError", "ParameterError"]


class SaqError(ValueError):
    """Bad input; ``str(exc)`` is ``"<parameter>: <problem>"`` (further arguments, as for
    any exception, stay in ``args``).

    ``parameter`` is the name the message starts with (the text before the first
    ``": "``), or ``None`` for a message that names none.  It can also be given
    explicitly, ``SaqError("must be > 0 (got -1)", parameter="m1_kg")``, which
    prefixes the message with it."""

    def __init__(self, *args: object, parameter: str | None = None) -> None:
        if parameter:
            args = (f"{parameter}: {args[0] if args else ''}", *args[1:])
        super().__init__(*args)
        if parameter is None and args:
            head, sep, _ = str(args[0]).partition(": ")
            parameter = head if sep and head and "\n" not in head else None
        self.parameter = parameter


class ParameterError(SaqError):
    """A parameter is out of its physical range or of the wrong type; the message names it
    (car parameters, node parameters, presets)."""
