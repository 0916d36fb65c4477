"""The main job: passive ζ = 0.25 against SA types 1, 2*, 3 at the Fig. 3.25 settings."""

from __future__ import annotations

from pathlib import Path

from saq_controller.laws import LawSettings, make_law
from saq_plant.params import preset

from .cli import write_atomic
from .plotting import plot_transmissibility
from .steady import log_omegas, sweep

__all__ = ["DEMO_CASES", "run_demo"]

#: (file stem, law, settings, legend label) -- Figs. 3.25-3.27.
DEMO_CASES = (
    ("passive", "passive", LawSettings(zeta=0.25), "passive ζ=0.25"),
    ("type1", "type1", LawSettings(zeta=0.707), "SA type 1 ζ=0.707"),
    ("type2star", "type2star", LawSettings(zeta=0.707, zeta0=0.16), "SA type 2* ζ=0.707 ζ₀=0.16"),
    ("type3", "type3", LawSettings(alpha=1.0), "SA type 3 α=1.0"),
)


def run_demo(out: Path, *, engine: str = "ideal", omega: tuple[float, float, int] = (0.5, 150.0, 40)) -> int:
    params = preset("chalasani")
    omegas = log_omegas(*omega)
    runs = []
    if engine == "graph":
        from .graph import graph_sweep

    for stem, law_name, settings, label in DEMO_CASES:
        law = make_law(law_name, settings, omega1_rad_s=params.omega1_rad_s, m1_kg=params.m1_kg)
        if engine == "graph":
            result = graph_sweep(params, law, omegas, 0.01, label=label, bag_dir=out / "bags" / stem)
        else:
            result = sweep(params, law, omegas, 0.01, label=label)
        write_atomic(out / f"{stem}_transmissibility.csv", result.to_csv())
        runs.append(result)
        ok = sum(1 for s in result.status if s == "converged")
        print(f"saq demo: {label}: {ok}/{len(omegas)} frequencies converged")
    png = plot_transmissibility(
        runs, out / "comparison_fig_3_25_to_3_27.png",
        natural_frequencies_rad_s=params.natural_frequencies_rad_s(),
        title="chalasani preset (Table 3.1), A = 10 mm: passive vs SA types 1, 2*, 3",
    )
    print(f"saq demo: outputs in {out.resolve()}")
    print(f"saq demo: comparison plot {png.resolve()}")
    return 0
