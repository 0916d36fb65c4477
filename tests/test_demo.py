"""The main job (``saq demo``): the node graph on the Fig. 3.25 comparison."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


@pytest.mark.timeout(900)
def test_demo_graph_writes_csvs_bags_and_plot(tmp_path) -> None:
    out = tmp_path / "demo"
    proc = subprocess.run(
        [sys.executable, "-m", "saq_sweep.cli", "demo", "--omega", "8:30:2", "--out", str(out)],
        capture_output=True, text=True, timeout=850, env=os.environ.copy(),
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    for stem in ("passive", "type1", "type2star", "type3"):
        csv = (out / f"{stem}_transmissibility.csv").read_text().splitlines()
        assert csv[0] == "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits" and len(csv) == 3
        assert (out / f"{stem}_ideal_transmissibility.csv").is_file()
        assert (out / "bags" / stem / "metadata.yaml").is_file()
    png = out / "comparison_fig_3_25_to_3_27.png"
    assert png.stat().st_size > 10_000
    assert str(out.resolve()) in proc.stdout
    assert proc.stdout.count("max |graph/ideal - 1|") == 4
    # not a terminal: plain progress lines (the demo runs > 2 s), the last one complete
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("saq demo (graph): ")]
    assert lines and lines[-1].startswith("saq demo (graph): 8/8 (100 %)"), proc.stderr[-2000:]
    assert "saq demo: dense ideal curves: 600/600 (100 %)" in proc.stderr


def test_demo_plot_draws_dense_ideal_curves_with_markers(tmp_path) -> None:
    """The demo's plot: each law's ideal curve on >= 150 frequencies (the resonance peak
    of passive zeta = 0.25 is ~20 near w1: a 12-point line shows 15), the demo's own
    frequencies as markers on it."""
    import matplotlib

    matplotlib.use("Agg")
    from saq_plant.model.params import preset
    from saq_plant.model.steady import log_omegas, sweep
    from saq_sweep.runs.demo import DEMO_CASES, DENSE_OMEGA
    from saq_sweep.plots.transmissibility import plot_transmissibility

    assert DENSE_OMEGA[2] >= 150
    p = preset("chalasani")
    choice, label = DEMO_CASES[0]
    law = choice.build(p)
    dense = sweep(p, law, log_omegas(*DENSE_OMEGA), 0.01, label=label)
    coarse = sweep(p, law, log_omegas(1.0, 150.0, 12), 0.01, label=label)
    assert max(dense.T_acc) > 19.5 and max(coarse.T_acc) < 0.8 * max(dense.T_acc)
    out = plot_transmissibility([dense], tmp_path / "p.png", natural_frequencies_rad_s=p.natural_frequencies_rad_s(),
                                markers=[coarse])
    assert out.stat().st_size > 20_000
