"""What every ``saq`` sub-command shares: the error type, argument types and option groups.

Argument parsing stops here: each sub-command turns its ``argparse.Namespace`` into
typed objects (``QuarterCarParams``, ``LawChoice``, ``GraphOptions``) at this boundary,
and nothing below the CLI sees argparse.  Module top level imports only the standard
library and the pure-Python law registry and presets (``saq --help`` stays fast).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, NoReturn

from saq_controller.laws import LAWS, LawChoice, LawError, gain_table, law_class
from saq_plant.model.params import DEFAULT_PRESET, PRESETS, SWITCH_TIMINGS, V1_SOURCES
from saq_plant.shared.errors import RequestError, SaqError
from saq_plant.shared.protocol import CONTROL_RATE_HZ

__all__ = [
    "CliError", "Parser", "omega_spec", "road_spec", "nonneg", "positive", "capacity", "check_out", "add_scheduler_options",
    "add_law_options", "law_choice", "require_graph_law", "add_car_options", "resolve_params", "add_graph_options",
    "graph_options", "graph_settings", "flag_of", "user_message",
    "add_bag_compression_option", "add_recording_options", "recording_setup",
    "versions", "DAMPER_SETTINGS",
]

#: Table A.4 settings (``saq_plant.model.dampers.NISSAN_300ZX``; listed here so that building
#: the parser imports no numerics).
DAMPER_SETTINGS = ("firm", "normal", "soft")


class CliError(SaqError):
    """A user error: printed as one line, exit status 2."""


#: Request fields and ``run.yaml`` keys whose flag is not ``--`` + the name with dashes.
_FLAGS = {"engine": "--engine", "law": "--law", "omega": "--omega", "amplitude_m": "--amplitude",
          "history": "--history", "control_rate_hz": "--control-rate", "switch_time_s": "--switch-time",
          "friction_N": "--friction"}


def flag_of(parameter: str) -> str:
    """The command-line flag of a request field or a dotted ``run.yaml`` key
    (``max_periods`` -> ``--max-periods``, ``options.zeta`` -> ``--zeta``)."""
    parts = parameter.split(".")
    if parts[0] == "params":
        return "--friction" if parts[-1] == "friction_N" else "--preset/--params"
    key = parts[1] if parts[0] == "options" and len(parts) > 1 else parts[0]
    return _FLAGS.get(key, "--" + key.replace("_", "-"))


def user_message(exc: SaqError) -> str:
    """A user error as the command line says it: a request's field named by its flag."""
    if isinstance(exc, RequestError) and exc.parameter:
        return f"{flag_of(exc.parameter)}: {exc.problem}"
    return str(exc)


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        raise CliError(message)


def road_spec(text: str) -> Any:
    """argparse type of ``--road``: a ``saq_plant.model.road.RoadSpec``."""
    from saq_plant.model.road import RoadError, parse_road

    try:
        return parse_road(text)
    except RoadError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("road: ")) from None


def omega_spec(text: str) -> tuple[float, float, int]:
    """``START:STOP:N`` (rad/s, log-spaced)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected START:STOP:N, got {text!r}")
    try:
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers START:STOP:N, got {text!r}") from None
    if not (math.isfinite(start) and start > 0):
        raise argparse.ArgumentTypeError(f"START must be > 0 rad/s (got {parts[0]})")
    if not (math.isfinite(stop) and stop > 0):
        raise argparse.ArgumentTypeError(f"STOP must be > 0 rad/s (got {parts[1]})")
    if n < 1:
        raise argparse.ArgumentTypeError(f"N must be >= 1 (got {parts[2]})")
    if stop < start:
        raise argparse.ArgumentTypeError(f"STOP must be >= START (got {text}; a sweep downwards is --start down)")
    if stop == start and n > 1:
        raise argparse.ArgumentTypeError(f"N must be 1 when START = STOP (got {text}: {n} times one frequency)")
    return start, stop, n


def _bounded(name: str, *, strict: bool, finite_only: bool = False) -> Any:
    """argparse type: a finite number >= 0 (or > 0 when ``strict``; any when ``finite_only``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number (got {text})")
        if not finite_only and (v < 0 or (strict and v == 0)):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} 0 (got {text})")
        return v

    parse.__name__ = name
    return parse


def nonneg(name: str) -> Any:
    return _bounded(name, strict=False)


def positive(name: str) -> Any:
    return _bounded(name, strict=True)


def count(name: str, *, minimum: int = 0) -> Any:
    """argparse type: an integer >= ``minimum`` (``name`` for the docs; argparse names the flag)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer (got {text!r})") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum} (got {text})")
        return n

    return parse


def capacity(text: str) -> float:
    """A fraction in (0, 1], or a percentage (100/75/50/25)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if v > 1.0:
        v = v / 100.0
    if not (math.isfinite(v) and 0.0 < v <= 1.0):
        raise argparse.ArgumentTypeError(f"must be a fraction in (0, 1] or a percentage (got {text})")
    return v


def add_scheduler_options(p: argparse.ArgumentParser, *, default: str) -> None:
    """``--scheduler``, ``--workers``, ``--connect-timeout``: where a command's tasks run
    (``saq_sweep.design.execute.open_executor``)."""
    p.add_argument("--scheduler", default=default, metavar="none|local|tcp://HOST:PORT",
                   help="none: serial in this process; local: a Dask LocalCluster on 127.0.0.1; "
                        f"tcp://HOST:PORT: a running Dask scheduler (default {default})")
    p.add_argument("--workers", type=count("workers", minimum=1), default=None,
                   help="local: worker processes (default: one per CPU); tcp: wait for this many")
    p.add_argument("--connect-timeout", dest="connect_timeout", type=positive("connect-timeout"), default=10.0,
                   metavar="S", help="tcp: seconds to reach the scheduler (default 10); workers get 6 times that")


def check_out(out: Path) -> None:
    """An output folder must not exist, or be empty: SAQ never overwrites results."""
    if out.exists():
        if not out.is_dir():
            raise CliError(f"--out: {out} exists and is not a folder")
        if any(out.iterdir()):
            raise CliError(f"--out: {out} is not empty (SAQ never overwrites results)")


# ----------------------------------------------------------------------------- laws


def add_law_options(p: argparse.ArgumentParser) -> None:
    """``--law`` and one flag per gain of the registry (``saq laws`` lists them), plus the
    Table A.4 damper options; the range checks are the registry's (``Gain.check``)."""
    p.add_argument("--law", choices=tuple(LAWS), required=True, help="semi-active law (`saq laws` lists them)")
    for name, users in gain_table().items():
        first = users[0][1]
        defaults = ", ".join(f"{law} {g.default:g}" for law, g in users)
        p.add_argument(first.flag, dest=name, type=_bounded(first.flag, strict=False, finite_only=True),
                       default=None, metavar=first.symbol,
                       help=f"{first.help} ({first.unit}); default: {defaults}")
    takers = ", ".join(n for n, c in LAWS.items() if c.table_a4)
    p.add_argument("--damper", choices=DAMPER_SETTINGS,
                   help=f"Table A.4 damper models (Nissan 300ZX), for {takers}: `saq laws` says which setting each uses")
    p.add_argument("--capacity", type=capacity, default=1.0,
                   help="damper capacity scale of Figs. 4.10-4.21, fraction or percent (default 100%%)")


def law_choice(args: argparse.Namespace) -> LawChoice:
    """The law the user chose, validated (a gain the law does not have is an error)."""
    gains = {name: getattr(args, name) for name in gain_table()}
    return LawChoice.of(args.law, gains, args.damper, args.capacity)  # LawError names the gain


def require_graph_law(choice: LawChoice, flag: str) -> None:
    """``CliError`` (naming ``flag``) before anything runs if the node graph cannot run the law."""
    try:
        law_class(choice.name).require_graph()
    except LawError as exc:
        raise CliError(f"{flag}: {exc}") from None


def law_options_record(args: argparse.Namespace) -> dict[str, Any]:
    """The law options as given (``run.yaml``'s ``options``): every gain flag, damper, capacity."""
    return {**{name: getattr(args, name) for name in gain_table()}, "damper": args.damper, "capacity": args.capacity}


# ----------------------------------------------------------------------------- car


def add_car_options(p: argparse.ArgumentParser, *, default_preset: str | None = None) -> None:
    p.add_argument("--preset", choices=tuple(PRESETS), default=default_preset,
                   help="parameter set: chalasani (Table 3.1), rig (Table 4.1), vehicle (§4.5)")
    p.add_argument("--params", type=Path, help="YAML file with m1_kg, m2_kg, k1_N_m, k2_N_m[, friction_N, preset]")
    p.add_argument("--friction", type=nonneg("friction"), default=None,
                   help="total guide dry friction F_f in N (Eqs. 5.2-5.4; the rig measured 8.6 N)")


def resolve_params(args: argparse.Namespace) -> Any:
    """The quarter car of ``--params`` or ``--preset`` (default ``DEFAULT_PRESET``), ``--friction`` applied."""
    from saq_plant.model.params import load_params_yaml, preset

    # A ParameterError names its parameter; cli.main prints it (one home for user errors).
    params = load_params_yaml(args.params) if args.params is not None else preset(args.preset or DEFAULT_PRESET)
    if args.friction is not None:
        params = params.with_friction(args.friction)
    return params


# ----------------------------------------------------------------------------- graph


def add_graph_options(p: argparse.ArgumentParser, *, control_rate_default: float | None = None) -> None:
    p.add_argument("--control-rate", dest="control_rate", type=positive("control-rate"),
                   default=control_rate_default,
                   help=f"graph engine: controller rate in Hz (default {CONTROL_RATE_HZ:g})")
    p.add_argument("--switch-time", dest="switch_time", type=nonneg("switch-time"), default=None,
                   help="graph engine: damper switching time in s (default: the preset's hardware, rig 0.18)")
    p.add_argument("--switch-timing", dest="switch_timing", choices=SWITCH_TIMINGS, default=None,
                   help="graph engine, on-off laws: switch inside the control period at the predicted zero of Φ "
                        "(default with an instant actuator) or at samples only (zero-order hold; default with "
                        "a switching time)")
    add_bag_compression_option(p)
    p.add_argument("--v1-source", dest="v1_source", choices=V1_SOURCES, default=None,
                   help="graph engine: the controller's x1' from the plant's state (default) or integrated from "
                        "the accelerometer (default with the rig preset, whose rig had no velocity sensor)")


def add_recording_options(p: argparse.ArgumentParser, *, mapping_required: bool) -> None:
    """``BAG``, ``--mapping FILE``, the law and the car (``rig`` by default): what the
    commands that run a law against a recording (``saq validate``, ``saq replay-check``) take."""
    p.add_argument("bag", type=Path, metavar="BAG")
    p.add_argument("--mapping", type=Path, required=mapping_required, default=None,
                   help="topic mapping YAML (e.g. bags/rig_mapping.yaml)"
                        + ("" if mapping_required else "; default: SAQ topics"))
    add_law_options(p)
    add_car_options(p, default_preset="rig")


def recording_setup(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """(car, law choice, topic mapping or None) of :func:`add_recording_options`, after
    refusing an existing ``--out``; one :class:`CliError` line for each bad input."""
    from saq_sweep.analysis.mapping import MappingError, TopicMapping

    check_out(args.out)
    params = resolve_params(args)
    law = law_choice(args)
    require_graph_law(law, "--law")  # the controller node runs it
    try:
        mapping = TopicMapping.from_yaml(args.mapping) if args.mapping is not None else None
    except MappingError as exc:
        raise CliError(f"--mapping: {exc}") from None
    return params, law, mapping


def add_bag_compression_option(p: argparse.ArgumentParser) -> None:
    """``--bag-compression zstd|lz4|none``: the MCAP chunk compression of recorded bags."""
    from saq_sweep.io.compression import BAG_COMPRESSIONS, DEFAULT_BAG_COMPRESSION

    p.add_argument("--bag-compression", dest="bag_compression", choices=BAG_COMPRESSIONS,
                   default=DEFAULT_BAG_COMPRESSION,
                   help=f"graph engine: MCAP chunk compression of the bag (default {DEFAULT_BAG_COMPRESSION}; "
                        "rosbags and the mcap reader open every one)")


def graph_options(args: argparse.Namespace, **criteria: Any) -> Any:
    """``GraphOptions`` from the graph flags (``criteria``: steady-state overrides)."""
    return graph_settings(args).options(**criteria)


def graph_settings(args: argparse.Namespace) -> Any:
    """The graph flags as given (``saq_sweep.runs.sweep.GraphSettings``)."""
    from saq_sweep.runs.sweep import GraphSettings

    return GraphSettings(control_rate_hz=args.control_rate, switch_time_s=args.switch_time,
                         switch_timing=args.switch_timing, v1_source=args.v1_source,
                         bag_compression=args.bag_compression)


# ----------------------------------------------------------------------------- run.yaml


def versions() -> dict[str, str]:
    """Versions of what this run used (module attributes: importlib.metadata would
    cost ~50 ms of start-up scanning the many ROS distributions in the environment)."""
    import numpy

    import saq_controller
    import saq_plant

    from saq_sweep import __version__ as sweep_version

    out = {
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "saq_plant": saq_plant.__version__,
        "saq_controller": saq_controller.__version__,
        "saq_sweep": sweep_version,
    }
    scipy = sys.modules.get("scipy")
    if scipy is not None:  # the ideal engine does not import it; the graph engine may
        out["scipy"] = scipy.__version__
    for mod in ("rclpy", "rosbags", "mcap", "casadi"):
        m = sys.modules.get(mod)
        if m is not None:
            out[mod] = str(getattr(m, "__version__", "imported"))
    return out
