"""``saq validate``: drive the model with a recording's base motion and compare (Figs. 4.24-4.39).

Module top level: the standard library and ``.common`` only.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import CliError, add_graph_options, add_recording_options, graph_options, recording_setup

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "validate", help="replay a recording's base motion through the node graph and compare",
        description="Model validation: the steady segments of BAG (omega, amplitude fitted to the recorded base "
                    "displacement) drive the plant/controller/sweep graph; writes measured and model "
                    "transmissibility CSVs, their relative difference, and overlaid plots.")
    add_recording_options(p, mapping_required=False)
    add_graph_options(p, control_rate_default=1000.0)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from saq_plant.atomic import write_atomic

    from ..bagio import BagError
    from saq_sweep.offline.mapping import MappingError, ReportError
    from saq_sweep.offline.validate import validate_model

    params, law, mapping = recording_setup(args)  # the model runs on the node graph
    try:
        v = validate_model(args.bag, params, law, args.out, mapping=mapping, options=graph_options(args))
    except (BagError, ReportError, MappingError) as exc:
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
