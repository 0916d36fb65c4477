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

__all__ = ["SaqError", "ParameterError", "RequestError"]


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
        text = str(args[0]) if args else ""
        if parameter is None:
            head, sep, _ = text.partition(": ")
            parameter = head if sep and head and "\n" not in head else None
        self.parameter = parameter
        #: The message without its ``"<parameter>: "`` prefix.
        self.problem = text[len(parameter) + 2:] if parameter and text.startswith(parameter + ": ") else text


class ParameterError(SaqError):
    """A parameter is out of its physical range or of the wrong type; the message names it
    (car parameters, node parameters, presets)."""


class RequestError(SaqError):
    """A job's request (``saq_sweep.runs``) breaks a rule; ``parameter`` is the request
    field's name (or a dotted ``run.yaml`` key), which each front end names its own way
    (the command line: its flag, ``saq_sweep.cli.common.flag_of``)."""
