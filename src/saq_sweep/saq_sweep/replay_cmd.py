"""``saq validate``: drive the model with a recording's base motion and compare (Figs. 4.24-4.39).

Top level imports argparse/pathlib only (the ``saq`` start-up stays short).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    from .cli import LAW_NAMES, PRESET_NAMES, _capacity, _nonneg, _positive

    p = subparsers.add_parser(
        "validate", help="replay a recording's base motion through the node graph and compare",
        description="Model validation: the steady segments of BAG (omega, amplitude fitted to the recorded base "
                    "displacement) drive the plant/controller/sweep graph; writes measured and model "
                    "transmissibility CSVs, their relative difference, and overlaid plots.")
    p.add_argument("bag", type=Path, metavar="BAG")
    p.add_argument("--mapping", type=Path, default=None, help="topic mapping YAML (default: SAQ topics)")
    p.add_argument("--law", choices=LAW_NAMES, required=True)
    p.add_argument("--zeta", type=_nonneg("zeta"))
    p.add_argument("--zeta0", type=_nonneg("zeta0"))
    p.add_argument("--alpha", type=_nonneg("alpha"))
    p.add_argument("--zeta-on", dest="zeta_on", type=_nonneg("zeta-on"))
    p.add_argument("--zeta-off", dest="zeta_off", type=_nonneg("zeta-off"))
    p.add_argument("--damper", choices=("firm", "normal", "soft"))
    p.add_argument("--capacity", type=_capacity, default=1.0)
    p.add_argument("--preset", choices=PRESET_NAMES, default="rig")
    p.add_argument("--params", type=Path)
    p.add_argument("--friction", type=_nonneg("friction"), default=None, help="guide friction F_f in N")
    p.add_argument("--switch-time", dest="switch_time", type=_nonneg("switch-time"), default=None)
    p.add_argument("--control-rate", dest="control_rate", type=_positive("control-rate"), default=1000.0)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from .bagio import BagError
    from .cli import CliError, _check_out, resolve_law, resolve_params, write_atomic
    from .report import MappingError, TopicMapping
    from .validate import validate_model

    _check_out(args.out)
    params = resolve_params(args)
    law = resolve_law(args, params)
    try:
        mapping = TopicMapping.from_yaml(args.mapping) if args.mapping is not None else None
    except MappingError as exc:
        raise CliError(f"--mapping: {exc}") from None
    try:
        v = validate_model(args.bag, params, law, args.out, mapping=mapping,
                           switch_time_s=args.switch_time, control_rate_hz=args.control_rate)
    except (BagError, ValueError) as exc:
        raise CliError(str(exc)) from None
    write_atomic(args.out / "measured_transmissibility.csv", v.measured.to_csv())
    write_atomic(args.out / "model_transmissibility.csv", v.model.to_csv())
    lines = ["omega_rad_s,rel_diff_T_acc,rel_diff_T_susp,rel_diff_T_tire"]
    diffs = [v.relative_difference(a) for a in ("T_acc", "T_susp", "T_tire")]
    for i, w in enumerate(v.measured.omega_rad_s):
        lines.append(",".join([repr(float(w))] + ["" if d[i] != d[i] else repr(float(d[i])) for d in diffs]))
    write_atomic(args.out / "model_vs_measured.csv", "\n".join(lines) + "\n")
    print(f"saq validate: amplitude {v.amplitude_m * 1e3:.3f} mm (segment spread {v.amplitude_spread:.1%}); "
          f"outputs in {args.out.resolve()}")
    return 0
