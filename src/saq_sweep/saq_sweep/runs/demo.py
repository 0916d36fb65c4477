"""The main job: passive ζ = 0.25 against SA types 1, 2*, 3 at the Fig. 3.25 settings."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from saq_controller.laws import LawChoice, default_gains, gains_text
from saq_plant.shared.atomic import write_atomic
from saq_plant.model.params import preset

from saq_sweep.io.compression import DEFAULT_BAG_COMPRESSION
from saq_sweep.plots.transmissibility import plot_transmissibility
from saq_plant.model.steady import Transmissibility, log_omegas, steady_state, sweep

__all__ = ["DEMO_CASES", "DENSE_OMEGA", "run_demo"]

#: The plot's ideal-engine curves: 150 log-spaced frequencies over the demo's band.
DENSE_OMEGA = (1.0, 150.0, 150)

#: (law with its gains, legend label) -- Figs. 3.25-3.27; each law's files are named after it.
DEMO_CASES = (
    (LawChoice("passive", default_gains("passive")), f"passive {gains_text('passive')}"),
    (LawChoice("type1", default_gains("type1")), f"SA type 1 {gains_text('type1')}"),
    (LawChoice("type2star", default_gains("type2star")), f"SA type 2* {gains_text('type2star')}"),
    (LawChoice("type3", default_gains("type3")), f"SA type 3 {gains_text('type3')}"),
)


def _max_rel_diff(a: "object", b: "object") -> float:
    """Largest |a/b - 1| over the frequencies where both runs converged (NaN if none)."""
    import numpy as np

    both = np.array([x == "converged" and y == "converged" for x, y in zip(a.status, b.status)])  # type: ignore[attr-defined]
    if not both.any():
        return float("nan")
    out = 0.0
    for attr in ("T_acc", "T_susp", "T_tire"):
        va = np.asarray(getattr(a, attr))[both]
        vb = np.asarray(getattr(b, attr))[both]
        out = max(out, float(np.max(np.abs(va / vb - 1.0))))
    return out


def run_demo(out: Path, *, engine: str = "graph", omega: tuple[float, float, int] = (1.0, 150.0, 12),
             bag_compression: str = DEFAULT_BAG_COMPRESSION) -> int:
    """The node graph (default) or the ideal engine on the Fig. 3.25 comparison.

    With the graph engine every law is also solved by the ideal engine, and the largest
    difference between the two is printed (the graph samples its controller at 1 kHz).
    ``bag_compression``: the bags' MCAP chunk compression (``saq_sweep.io.compression``).
    """
    from saq_sweep.runs.progress_bar import Progress

    params = preset("chalasani")
    omegas = log_omegas(*omega)
    runs = []
    if engine == "graph":
        from saq_sweep.nodes.graph import GraphOptions, graph_sweep

    bar = Progress(len(DEMO_CASES) * len(omegas), f"saq demo ({engine})", unit="ω")
    for choice, label in DEMO_CASES:
        stem = choice.name
        law = choice.build(params)

        def step(r: "object", name: str = choice.name) -> None:
            bar.step(f"{name} ω = {r.omega_rad_s:.4g} rad/s {r.status}")  # type: ignore[attr-defined]

        if engine == "graph":
            ideal = sweep(params, law, omegas, 0.01, label=f"{label} (ideal)")
            bag = out / "bags" / stem
            result = graph_sweep(params, choice, omegas, 0.01, label=label, bag_dir=bag,
                                 options=GraphOptions(bag_compression=bag_compression), on_result=step)
            write_atomic(out / f"{stem}_ideal_transmissibility.csv", ideal.to_csv())
        else:
            results = []
            for w in omegas:
                results.append(steady_state(params, law, float(w), 0.01))
                step(results[-1])
            result = Transmissibility.from_results(results, label=f"{label} (ideal)")
        write_atomic(out / f"{stem}_transmissibility.csv", result.to_csv())
        runs.append(result)
        ok = sum(1 for s in result.status if s == "converged")
        line = f"saq demo: {label}: {ok}/{len(omegas)} frequencies converged"
        if engine == "graph":
            line += (f"; bag {bag}; max |graph/ideal - 1| = {_max_rel_diff(result, ideal):.2%} "
                     f"where both converged")
        print(line, flush=True)
    bar.close()
    # Each law's ideal-engine curve on a dense grid (the resonance peaks; the ideal engine
    # needs seconds for it), the demo's own frequencies as markers on it.
    from saq_sweep.runs.forkmap import default_jobs, fork_imap

    dense_w = [float(w) for w in log_omegas(*DENSE_OMEGA)]
    dense = []
    with Progress(len(DEMO_CASES) * len(dense_w), "saq demo: dense ideal curves", unit="ω") as dense_bar:
        for choice, label in DEMO_CASES:
            law = choice.build(params)
            results = []
            for r in fork_imap(lambda w, law=law: steady_state(params, law, w, 0.01), dense_w, default_jobs()):
                results.append(r)
                dense_bar.step(choice.name)
            dense.append(Transmissibility.from_results(results, label=f"{label}: ideal engine"))
    png = plot_transmissibility(
        dense, out / "comparison_fig_3_25_to_3_27.png",
        natural_frequencies_rad_s=params.natural_frequencies_rad_s(),
        title="chalasani preset (Table 3.1), A = 10 mm: passive vs SA types 1, 2*, 3",
        markers=[dataclasses.replace(r, label=f"{label}: {'node graph' if engine == 'graph' else 'ideal engine'}, "
                                              f"{len(omegas)} frequencies")
                 for r, (_, label) in zip(runs, DEMO_CASES)],
    )
    print(f"saq demo: outputs in {out.resolve()}")
    print(f"saq demo: comparison plot {png.resolve()}")
    return 0
