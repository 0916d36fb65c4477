"""``saq`` command line: sweeps, demo, damper fit.

Bad input gives one line ``saq <cmd>: error: <parameter>: <what is wrong>`` on stderr
and exit status 2, before anything is written.  Outputs are written atomically
(temporary file + rename); an existing non-empty ``--out`` is never overwritten.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from saq_plant.atomic import write_atomic

__all__ = ["main", "CliError", "write_atomic"]

# The engine works on 8x8 matrices: BLAS threads only add overhead (and contend on a
# 2-core machine).  Must be set before numpy is imported; users can still override.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

#: Sub-commands defined in their own modules: ``register(subparsers)`` adds a parser
#: with ``set_defaults(func=...)``; module top levels import only argparse/pathlib.
_PLUGIN_COMMANDS = ("saq_sweep.report_cmd", "saq_sweep.figures_cmd", "saq_sweep.replay_cmd", "saq_sweep.rigbag_cmd")

_BUILTIN_COMMANDS = ("sweep", "demo", "damper-fit")

LAW_NAMES = ("passive", "type1", "type2", "type2star", "type3", "type4")
PRESET_NAMES = ("chalasani", "rig", "vehicle")


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        raise CliError(message)


def _omega_spec(text: str) -> tuple[float, float, int]:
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
    return start, stop, n


def _bounded(name: str, *, strict: bool):
    """argparse type: a finite number >= 0 (or > 0 when ``strict``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v) or v < 0 or (strict and v == 0):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} 0 (got {text})")
        return v

    parse.__name__ = name
    return parse


def _nonneg(name: str):
    return _bounded(name, strict=False)


def _positive(name: str):
    return _bounded(name, strict=True)


def _capacity(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if v > 1.0:
        v = v / 100.0  # accept percent (100/75/50/25)
    if not (math.isfinite(v) and 0.0 < v <= 1.0):
        raise argparse.ArgumentTypeError(f"must be a fraction in (0, 1] or a percentage (got {text})")
    return v


def add_sweep_options(p: argparse.ArgumentParser) -> None:
    """The sweep contract of the README (shared by ``saq sweep`` and the graph engine)."""
    p.add_argument("--engine", choices=("ideal", "graph"), default="ideal",
                   help="ideal: event-accurate core engine; graph: plant/controller/sweep ROS 2 nodes")
    p.add_argument("--law", choices=LAW_NAMES, required=True, help="SA law of Table 2.1 / §3.4.2")
    p.add_argument("--zeta", type=_nonneg("zeta"), help="damping ratio ζ (c = 2ζω₁m₁) for passive, type1, type2, type2star")
    p.add_argument("--zeta0", type=_nonneg("zeta0"), help="parallel passive ζ₀ of type2star (§3.4.2)")
    p.add_argument("--alpha", type=_nonneg("alpha"), help="tuning factor α of type3 (Eq. 2.11)")
    p.add_argument("--zeta-on", dest="zeta_on", type=_nonneg("zeta-on"), help="ζ_on of type4 (Eq. 2.12)")
    p.add_argument("--zeta-off", dest="zeta_off", type=_nonneg("zeta-off"), help="ζ_off of type4 (Eq. 2.12)")
    p.add_argument("--damper", choices=("firm", "normal", "soft"),
                   help="Table A.4 damper model: passive with this setting; type4 switches firm (on) / soft (off)")
    p.add_argument("--capacity", type=_capacity, default=1.0,
                   help="damper capacity scale of Figs. 4.10-4.21, fraction or percent (default 100%%)")
    p.add_argument("--zero-finder", dest="zero_finder", choices=("exact", "secant", "none"), default="exact",
                   help="switching instants: exact root, one secant step on Φ (Eq. 2.14), or none (end of step)")
    p.add_argument("--steps-per-period", dest="steps_per_period", type=int, default=None,
                   help="integration grid per excitation period (minimum; default: automatic, >= 64)")
    p.add_argument("--preset", choices=PRESET_NAMES, default=None,
                   help="parameter set: chalasani (Table 3.1), rig (Table 4.1), vehicle (§4.5)")
    p.add_argument("--params", type=Path, help="YAML file with m1_kg, m2_kg, k1_N_m, k2_N_m[, friction_N, preset]")
    p.add_argument("--friction", type=_nonneg("friction"), default=None,
                   help="total guide dry friction F_f in N (Eqs. 5.2-5.4; the rig measured 8.6 N)")
    p.add_argument("--omega", type=_omega_spec, required=True, metavar="START:STOP:N",
                   help="N frequencies log-spaced from START to STOP, rad/s")
    p.add_argument("--amplitude", type=_positive("amplitude"), default=0.01, metavar="A_m",
                   help="base displacement amplitude A in m, x3 = A sin ωt (default 0.01)")
    p.add_argument("--max-periods", dest="max_periods", type=int, default=400,
                   help="periods before a frequency is reported not_converged (default 400)")
    p.add_argument("--min-segment-s", dest="min_segment_s", type=_nonneg("min-segment-s"), default=120.0,
                   metavar="S", help="graph engine: simulated seconds a frequency gets at least before it is "
                   "not_converged, whatever --max-periods says (default 120: slow transients decay in time)")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="ideal engine: frequencies are solved by N processes (default 0: one per CPU; 1: serial)")
    p.add_argument("--history", type=_positive("history"), action="append", default=[], metavar="OMEGA",
                   help="also write one steady-state period at OMEGA rad/s (repeatable)")
    p.add_argument("--control-rate", dest="control_rate", type=_positive("control-rate"), default=None,
                   help="graph engine: controller rate in Hz (default 1000)")
    p.add_argument("--switch-timing", dest="switch_timing", choices=("predicted", "sampled"), default=None,
                   help="graph engine, on-off laws: switch inside the control period at the predicted zero of Φ "
                        "(default with an instant actuator) or at samples only (zero-order hold; default with --switch-time > 0)")
    p.add_argument("--v1-source", dest="v1_source", choices=("state", "accelerometer"), default=None,
                   help="graph engine: the controller's x1' from the plant's state (default) or integrated from "
                        "the accelerometer (default with the rig preset, whose rig had no velocity sensor)")
    p.add_argument("--switch-time", dest="switch_time", type=_nonneg("switch-time"), default=None,
                   help="graph engine: damper switching time in s (default 0, rig preset 0.18)")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")


def build_parser(only: str | None = None) -> _Parser:
    """The ``saq`` parser; ``only``: just that built-in sub-command (start-up time: the
    plug-in sub-commands' modules and parsers are skipped when ``saq sweep`` runs)."""
    parser = _Parser(prog="saq", description="SAQ: semi-active quarter-car lab (Rengarajan 1991).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    if only in (None, "sweep"):
        sw = sub.add_parser("sweep", help="transmissibility sweep",
                            description="Transmissibility sweep: writes DIR/transmissibility.csv and DIR/run.yaml.")
        add_sweep_options(sw)
    if only in (None, "demo"):
        demo = sub.add_parser("demo", help="the main job: passive vs types 1, 2*, 3 at the Fig. 3.25 settings")
        demo.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder (default out/demo)")
        demo.add_argument("--engine", choices=("ideal", "graph"), default="graph",
                          help="graph (default): plant/controller/sweep nodes, bags recorded; ideal: core engine")
        demo.add_argument("--omega", type=_omega_spec, default=(1.0, 150.0, 12), metavar="START:STOP:N",
                          help="frequencies, rad/s, log-spaced (default 1:150:12)")
    if only in (None, "damper-fit"):
        fit = sub.add_parser("damper-fit", help="fit Tables A.1-A.3, compare with Table A.4, plot Figs. A.7-A.9")
        fit.add_argument("--out", type=Path, required=True)
    if only is not None:
        return parser
    for module_name in _PLUGIN_COMMANDS:
        import importlib

        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            continue
        module.register(sub)  # adds a sub-parser with set_defaults(func=run)
    return parser


def _check_out(out: Path) -> None:
    if out.exists():
        if not out.is_dir():
            raise CliError(f"--out: {out} exists and is not a folder")
        if any(out.iterdir()):
            raise CliError(f"--out: {out} is not empty (SAQ never overwrites results)")


def resolve_params(args: argparse.Namespace) -> Any:
    from saq_plant.params import ParameterError, load_params_yaml, preset

    try:
        if args.params is not None:
            params = load_params_yaml(args.params)
        else:
            params = preset(args.preset or "chalasani")
        if args.friction is not None:
            params = params.with_friction(args.friction)
    except ParameterError as exc:
        raise CliError(str(exc)) from None
    return params


def resolve_law(args: argparse.Namespace, params: Any) -> Any:
    from saq_controller.laws import LawError, LawSettings, make_law
    from saq_plant.dampers import damper_model

    damper_on = damper_off = None
    if args.damper is not None:
        if args.law == "passive":
            damper_on = damper_model(args.damper, args.capacity)
        elif args.law == "type4":
            damper_on = damper_model("firm", args.capacity)
            damper_off = damper_model("soft", args.capacity)
        else:
            raise CliError(f"--damper: damper models apply to passive and type4, not {args.law}")
    settings = LawSettings(
        zeta=args.zeta, zeta0=args.zeta0, alpha=args.alpha,
        zeta_on=args.zeta_on, zeta_off=args.zeta_off,
        damper_on=damper_on, damper_off=damper_off,
    )
    try:
        return make_law(args.law, settings, omega1_rad_s=params.omega1_rad_s, m1_kg=params.m1_kg)
    except LawError as exc:
        raise CliError(str(exc)) from None


def _versions() -> dict[str, str]:
    """Versions of what this run used (module attributes: importlib.metadata would
    cost ~50 ms of start-up scanning the many ROS distributions in the environment)."""
    import numpy

    import saq_controller
    import saq_plant

    from . import __version__ as sweep_version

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
    for mod in ("rclpy", "rosbags", "mcap"):
        m = sys.modules.get(mod)
        if m is not None:
            out[mod] = str(getattr(m, "__version__", "imported"))
    return out


def _history_csv(hist: Any) -> str:
    cols = [
        ("t_s", hist.t_s), ("x1ddot_m_s2", hist.x1ddot_m_s2), ("z_m", hist.z_m), ("vr_m_s", hist.vr_m_s),
        ("phi", hist.phi), ("fd_N", hist.fd_N), ("fd_ref_N", hist.fd_ref_N), ("rf_N", hist.rf_N),
        ("x1_m", hist.x1_m), ("x2_m", hist.x2_m), ("x3_m", hist.x3_m), ("locked", hist.locked.astype(int)),
    ]
    lines = [",".join(c for c, _ in cols)]
    for i in range(len(hist.t_s)):
        lines.append(",".join(repr(float(v[i])) if c != "locked" else str(int(v[i])) for c, v in cols))
    return "\n".join(lines) + "\n"


def run_sweep(args: argparse.Namespace) -> int:
    from .runyaml import dump_yaml  # not PyYAML: its import alone is ~12 ms of start-up

    _check_out(args.out)
    params = resolve_params(args)
    law = resolve_law(args, params)
    start, stop, n = args.omega
    if args.jobs < 0:
        raise CliError(f"--jobs: must be >= 0 (got {args.jobs})")
    if args.max_periods < 2:
        raise CliError(f"--max-periods: must be >= 2 (got {args.max_periods})")
    if args.steps_per_period is not None and args.steps_per_period < 8:
        raise CliError(f"--steps-per-period: must be >= 8 (got {args.steps_per_period})")
    if params.friction_N > 0 and "v1" in law.factors:
        raise CliError(f"--friction: guide friction is not supported with {args.law} (its surface x1' = 0 is the friction surface)")
    if args.engine == "graph":
        from .graph import run_graph_sweep  # ROS imports only for the graph engine

        result, extra = run_graph_sweep(args, params, law)
    else:
        from .forkmap import default_jobs, fork_map
        from .steady import log_omegas, steady_state, Transmissibility

        omegas = [float(w) for w in log_omegas(start, stop, n)]

        def solve(w: float) -> Any:
            return steady_state(params, law, w, args.amplitude, zero_finder=args.zero_finder,
                                max_periods=args.max_periods, steps_per_period=args.steps_per_period)

        results = fork_map(solve, omegas, args.jobs or default_jobs())
        result = Transmissibility.from_results(results, label=args.law)
        extra = {}
    files: dict[str, str] = {"transmissibility.csv": result.to_csv()}
    if args.history:
        from .steady import steady_state

        for w in args.history:
            r = steady_state(params, law, float(w), args.amplitude, zero_finder=args.zero_finder,
                             max_periods=args.max_periods, steps_per_period=args.steps_per_period, history=True)
            name = f"history_omega_{w:g}.csv"
            files[name] = _history_csv(r.history) if r.history is not None else f"# status {r.status}: {r.reason}\n"
    notes = [
        {"omega_rad_s": float(r.omega_rad_s), "status": r.status, "reason": r.reason}
        for r in result.results if r.status != "converged"
    ]
    run = {
        "command": "saq sweep",
        "engine": args.engine,
        "law": args.law,
        "law_gains": {k: float(v) for k, v in law.gains().items()},
        "options": {
            "zeta": args.zeta, "zeta0": args.zeta0, "alpha": args.alpha, "zeta_on": args.zeta_on,
            "zeta_off": args.zeta_off, "damper": args.damper, "capacity": args.capacity,
            "zero_finder": args.zero_finder, "steps_per_period": args.steps_per_period,
            "max_periods": args.max_periods, "amplitude_m": args.amplitude,
            "omega": {"start_rad_s": start, "stop_rad_s": stop, "n": n, "spacing": "log"},
        },
        "params": params.as_dict(),
        "omega1_rad_s": params.omega1_rad_s,
        "omega2_rad_s": params.omega2_rad_s,
        "natural_frequencies_rad_s": list(params.natural_frequencies_rad_s()),
        "converged": int(sum(1 for s in result.status if s == "converged")),
        "not_converged_notes": notes,
        "versions": _versions(),
        **extra,
    }
    files["run.yaml"] = dump_yaml(run)
    for name, text in files.items():
        write_atomic(args.out / name, text)
    print(f"saq sweep: wrote {args.out / 'transmissibility.csv'} and {args.out / 'run.yaml'} "
          f"({run['converged']}/{n} frequencies converged)")
    return 0


def run_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo as demo

    _check_out(args.out)
    return demo(args.out, engine=args.engine, omega=args.omega)


def run_damper_fit(args: argparse.Namespace) -> int:
    from saq_plant import damper_fit

    _check_out(args.out)
    result = damper_fit.compare_with_table()
    report = damper_fit.format_fit_report(result)
    pngs = damper_fit.plot_damper_characteristics(result, args.out)
    write_atomic(args.out / "damper_fit.txt", report)
    print(report)
    print(f"saq damper-fit: wrote {args.out / 'damper_fit.txt'} and {', '.join(str(p) for p in pngs)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cmd = argv[0] if argv and not argv[0].startswith("-") else ""
    parser = build_parser(cmd if cmd in _BUILTIN_COMMANDS else None)
    prog = f"saq {cmd}".strip()
    try:
        args = parser.parse_args(argv)
        if args.command == "sweep":
            return run_sweep(args)
        if args.command == "demo":
            return run_demo(args)
        if args.command == "damper-fit":
            return run_damper_fit(args)
        func = getattr(args, "func", None)
        if func is not None:
            return int(func(args))
        raise CliError(f"unknown command {args.command!r}")
    except CliError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # parameter validation in the core (names the parameter)
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    # Run the package's module, not this __main__ copy: plug-in sub-commands raise
    # saq_sweep.cli.CliError, which must be the class main() catches.
    from saq_sweep.cli import main as _package_main

    sys.exit(_package_main())
