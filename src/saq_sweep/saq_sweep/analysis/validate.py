"""Model validation against a recording (Figs. 4.24-4.39): replay use (b).

The recorded base motion drives the plant node: each steady segment of the measured
bag is reduced to the harmonic the shaker was following (omega and amplitude from a
least-squares sine fit of the recorded base displacement, ``saq_sweep.analysis.report``), and the
node graph (plant + controller + sweep, lockstep) is run on that schedule.  The model's
transmissibility is computed from its own bag by the same analysis as the measurement,
and both are returned -- and plotted overlaid -- so that they differ only by the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from saq_plant.model.steady import Transmissibility

__all__ = ["Validation", "validate_model"]


@dataclass(frozen=True)
class Validation:
    measured: Transmissibility
    model: Transmissibility
    amplitude_m: float
    amplitude_spread: float  # (max - min) / median of the fitted segment amplitudes
    model_bag: Path

    def relative_difference(self, attr: str) -> np.ndarray:
        """(model - measured) / measured per measured frequency (NaN where either is missing)."""
        meas = np.asarray(getattr(self.measured, attr), dtype=float)
        model = np.interp(self.measured.omega_rad_s, self.model.omega_rad_s,
                          np.asarray(getattr(self.model, attr), dtype=float))
        return (model - meas) / meas


def validate_model(measured_bag: str | Path, params: Any, law: Any, out_dir: Path, *,
                   mapping: Any = None, settings: Any = None, context: Any = None,
                   options: Any = None) -> Validation:
    """Run the node graph on the measured bag's excitation schedule; compare (see module doc).

    ``law``: a ``saq_controller.laws.LawChoice``; ``options``: ``saq_sweep.nodes.graph.GraphOptions``."""
    from saq_sweep.nodes.graph import run_graph
    from saq_sweep.plots.transmissibility import plot_transmissibility
    from saq_sweep.analysis.mapping import ReportError
    from saq_sweep.analysis.report import analyze_bag

    measured = analyze_bag(measured_bag, mapping, label=f"measured: {Path(measured_bag).name}", settings=settings)
    segs = [s for s in measured.segments if s.converged]
    if not segs:
        raise ReportError(f"bag: {measured_bag} has no steady segment to replay")
    amps = np.array([s.amplitude_fit_m if math.isfinite(s.amplitude_fit_m) else s.amplitude_m for s in segs])
    amplitude = float(np.median(amps))
    spread = float((amps.max() - amps.min()) / amplitude)
    omegas = [float(s.omega_rad_s) for s in segs]
    model_bag = Path(out_dir) / "model_bag"
    from saq_sweep.runs.progress_bar import Progress

    with Progress(len(omegas), f"saq validate {law.name}", unit="ω") as bar:
        run_graph(params, law, omegas, amplitude, bag_dir=model_bag, context=context, options=options,
                  on_result=lambda r: bar.step(f"ω = {r.omega_rad_s:.4g} rad/s {r.status}"))
    # The same analysis settings as the measurement (e.g. its noise-tolerant criterion).
    model = analyze_bag(model_bag, None, label=f"model: {law.name} {params.name}", settings=measured.settings)
    result = Validation(measured.transmissibility, model.transmissibility, amplitude, spread, model_bag)
    for attr in ("T_acc", "T_susp", "T_tire"):
        plot_transmissibility([result.measured, result.model], Path(out_dir) / f"validation_{attr}.png",
                              natural_frequencies_rad_s=params.natural_frequencies_rad_s(),
                              title=f"model vs measurement ({attr}), A = {amplitude * 1e3:.2f} mm",
                              panels=(attr,))
    return result
