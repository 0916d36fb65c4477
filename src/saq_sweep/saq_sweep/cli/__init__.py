"""``saq`` command line: one module per sub-command, shared helpers in ``common``.

Bad input gives one line ``saq <cmd>: error: <parameter>: <what is wrong>`` on stderr
and exit status 2, before anything is written.  Outputs are written atomically
(temporary file + rename); an existing non-empty ``--out`` is never overwritten.

Each sub-command module has ``register(subparsers)`` (adds its parser with
``set_defaults(func=run)``) and ``run(args)``; module top levels import only the
standard library and ``common``, so that building the parser stays fast.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from .common import CliError, Parser

__all__ = ["main", "build_parser", "CliError", "COMMANDS"]

#: sub-command -> module (in ``saq --help`` order)
COMMANDS = {
    "sweep": "sweep_cmd",
    "demo": "demo_cmd",
    "laws": "laws_cmd",
    "damper-fit": "damper_fit_cmd",
    "report": "report_cmd",
    "reindex": "reindex_cmd",
    "figures": "figures_cmd",
    "compare": "compare_cmd",
    "road": "road_cmd",
    "road-study": "road_study_cmd",
    "design": "design_cmd",
    "validate": "validate_cmd",
    "replay-check": "replay_check_cmd",
    "make-rig-bag": "rigbag_cmd",
    "plot": "plot_cmd",
    "live": "live_cmd",
}

def _user_errors() -> tuple[type[BaseException], ...]:
    """The errors that are the user's: each message starts with the parameter it names.
    Anything else is a bug and keeps its traceback."""
    from saq_controller.laws import LawError
    from saq_plant.model.params import ParameterError

    return (CliError, LawError, ParameterError)


def build_parser(only: str | None = None) -> Parser:
    """The ``saq`` parser; ``only``: just that sub-command (start-up time)."""
    parser = Parser(prog="saq", description="SAQ: semi-active quarter-car lab (Rengarajan 1991 and after).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name, module in COMMANDS.items():
        if only is None or only == name:
            importlib.import_module(f"{__name__}.{module}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # The engine works on 8x8 matrices: BLAS threads only add overhead (and contend on a
    # 2-core machine).  Set before numpy is first imported; users can still override.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    argv = list(sys.argv[1:] if argv is None else argv)
    cmd = argv[0] if argv and not argv[0].startswith("-") else ""
    parser = build_parser(cmd if cmd in COMMANDS else None)
    prog = f"saq {cmd}".strip()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args))
    except _user_errors() as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
