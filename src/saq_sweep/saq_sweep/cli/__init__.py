"""``saq`` command line: one module per group of sub-commands (``COMMANDS``), shared helpers
in ``common``.

Bad input gives one line ``saq <cmd>: error: <parameter>: <what is wrong>`` on stderr
and exit status 2, before anything is written.  Outputs are written atomically
(temporary file + rename); an existing non-empty ``--out`` is never overwritten.

Each sub-command has a register function (adds its parser with ``set_defaults(func=...)``)
and a run function; module top levels import only the
standard library and ``common``, so that building the parser stays fast.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType
from typing import Any

from saq_plant.shared.entry_points import ignore_stop_signals, release_stop_signals, stop_signals_deferred
from saq_sweep.cli.common import CliError, Parser, user_message

__all__ = ["main", "build_parser", "CliError", "COMMANDS"]

#: sub-command -> ``module:register function`` (in ``saq --help`` order); each register
#: function adds the sub-command's parser with ``set_defaults(func=...)``.
COMMANDS = {
    "sweep": "sweep_cmd:register",
    "demo": "thesis_cmd:register_demo",
    "laws": "tools_cmd:register_laws",
    "damper-fit": "thesis_cmd:register_damper_fit",
    "report": "bags_cmd:register_report",
    "reindex": "bags_cmd:register_reindex",
    "figures": "thesis_cmd:register_figures",
    "compare": "thesis_cmd:register_compare",
    "road": "road_cmd:register_road",
    "road-study": "road_cmd:register_road_study",
    "design": "design_cmd:register",
    "bound": "bound_cmd:register",
    "validate": "replay_cmd:register_validate",
    "replay-check": "replay_cmd:register_replay_check",
    "make-rig-bag": "bags_cmd:register_make_rig_bag",
    "plot": "tools_cmd:register_plot",
    "live": "tools_cmd:register_live",
}


def _user_errors() -> tuple[type[BaseException], ...]:
    """The errors that are the user's (``saq_plant.shared.errors.SaqError``: each message
    starts with the parameter it names).  Anything else is a bug and keeps its traceback."""
    from saq_plant.shared.errors import SaqError

    return (SaqError,)


def build_parser(only: str | None = None) -> Parser:
    """The ``saq`` parser; ``only``: just that sub-command (start-up time)."""
    parser = Parser(prog="saq", description="SAQ: semi-active quarter-car lab (Rengarajan 1991 and after).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMANDS:
        if only is None or only == name:
            module, register = COMMANDS[name].split(":")
            getattr(importlib.import_module(f"{__name__}.{module}"), register)(sub)
    return parser


def _interrupt(signum: int, _frame: FrameType | None) -> None:
    """SIGTERM stops a command as Ctrl-C does (``kill``, systemd, a launcher's stop)."""
    raise KeyboardInterrupt


def _redeliver_swallowed_stop(previous: Any) -> Any:
    """A ``sys.unraisablehook`` that gives a stop back when a finalizer swallowed it.

    A signal's ``KeyboardInterrupt`` raised while Python runs a ``__del__`` (rclpy's
    loggers, DDS handles) cannot propagate: CPython prints "Exception ignored in ..."
    with a traceback and the command runs on as if never stopped.  This sends the stop
    again, a moment later from a timer thread (raised from inside the hook it would be
    swallowed the same way), so the main thread takes it outside the finalizer and
    ``main`` says "interrupted"; a second swallow re-arms it.  Any other unraisable
    exception goes to ``previous``."""

    def hook(unraisable: Any) -> None:
        if unraisable.exc_type is not KeyboardInterrupt:
            previous(unraisable)
            return
        signum = signal.SIGINT if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN else signal.SIGTERM
        timer = threading.Timer(REDELIVER_S, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()

    return hook


#: How long after a swallowed stop it is sent again (the finalizer has returned by then).
REDELIVER_S = 0.01


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``saq`` command; SIGINT and SIGTERM at any moment end it with
    ``saq <cmd>: interrupted`` and status 130, what it finished on disk.

    The ``saq`` console script (``saq_sweep.launch.saq``) enters with both signals
    deferred, so one that arrives while this module imports waits for the ``try`` below,
    and ignores them once the command is done: one that comes then is not acted on.
    A signal the caller ignores stays ignored (a shell's background job ignores SIGINT)."""
    # The engine works on 8x8 matrices: BLAS threads only add overhead (and contend on a
    # 2-core machine).  Set before numpy is first imported; users can still override.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    argv = list(sys.argv[1:] if argv is None else argv)
    cmd = argv[0] if argv and not argv[0].startswith("-") else ""
    parser = build_parser(cmd if cmd in COMMANDS else None)
    prog = f"saq {cmd}".strip()
    deferred_at_entry = stop_signals_deferred()  # the console script (saq_sweep.launch.saq)
    previous_term = signal.getsignal(signal.SIGTERM)
    own_term = previous_term is not signal.SIG_IGN and threading.current_thread() is threading.main_thread()
    if own_term:
        signal.signal(signal.SIGTERM, _interrupt)
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _redeliver_swallowed_stop(previous_hook)
    try:
        release_stop_signals()  # a deferred signal is raised here, inside the try
        args = parser.parse_args(argv)
        return int(args.func(args))
    except _user_errors() as exc:
        print(f"{prog}: error: {user_message(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    finally:
        sys.unraisablehook = previous_hook
        if deferred_at_entry:
            # Done, the output written: a signal while the interpreter exits is moot; it
            # would turn the status into death by the signal (entry_points.ignore_stop_signals).
            ignore_stop_signals()
        elif own_term:
            signal.signal(signal.SIGTERM, previous_term)
