"""The main job (``saq demo``): the node graph on the Fig. 3.25 comparison."""

from __future__ import annotations

import os
import re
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
    _assert_graph_agrees_with_ideal(out, proc.stdout)


#: docs/engines-and-accuracy.md: the graph at 1 kHz (predicted switch timing) is within
#: 0.05 % of the ideal engine, passive and types 1-4 at 8.16 and 30 rad/s (the demo's
#: default options; this test's frequencies are 8 and 30 rad/s).  Observed worst 1.3e-4
#: (type 1, T_tire at 8 rad/s; type 3 1.3e-4, type 2* 9.3e-5, passive 3.6e-5).
GRAPH_VS_IDEAL = 5e-4
_LINE = re.compile(r"^saq demo: (?P<label>.+): (?P<ok>\d+)/(?P<n>\d+) frequencies converged; bag (?P<bag>\S+); "
                   r"max \|graph/ideal - 1\| = (?P<pct>\S+)% where both converged$", re.M)


def _assert_graph_agrees_with_ideal(out, stdout: str) -> None:
    """Each law's graph CSV against its ideal CSV: where the ideal engine converged the
    graph converged within GRAPH_VS_IDEAL (each of T_acc, T_susp, T_tire); where it did
    not the graph reports no number; at least one frequency compared per law; and the
    printed 'max |graph/ideal - 1|' is that largest difference (to its 0.01 %)."""
    import csv

    from saq_plant.model.params import preset
    from saq_plant.model.steady import steady_state
    from saq_sweep.runs.demo import DEMO_CASES

    printed = {m["label"]: m for m in _LINE.finditer(stdout)}
    assert list(printed) == [label for _, label in DEMO_CASES], stdout
    p = preset("chalasani")
    for choice, label in DEMO_CASES:
        with (out / f"{choice.name}_transmissibility.csv").open(newline="") as fh:
            graph = list(csv.DictReader(fh))
        with (out / f"{choice.name}_ideal_transmissibility.csv").open(newline="") as fh:
            ideal = list(csv.DictReader(fh))
        assert [g["omega_rad_s"] for g in graph] == [i["omega_rad_s"] for i in ideal]
        worst, compared = 0.0, 0
        for g, i in zip(graph, ideal):
            if i["status"] != "converged":
                assert g["status"] != "converged" and g["T_acc"] == "", (label, g)
                continue
            assert g["status"] == "converged", (label, g["omega_rad_s"], g["status"])
            compared += 1
            for k in ("T_acc", "T_susp", "T_tire"):
                worst = max(worst, abs(float(g[k]) / float(i[k]) - 1.0))
        assert compared >= 1, (label, "no frequency where the ideal engine converged")
        assert worst <= GRAPH_VS_IDEAL, (label, worst)
        line = printed[label]
        assert int(line["ok"]) == sum(g["status"] == "converged" for g in graph) and int(line["n"]) == len(graph)
        assert abs(float(line["pct"]) / 100.0 - worst) <= 0.5e-4 + 1e-12, (label, line["pct"], worst)
        assert line["bag"] == str(out / "bags" / choice.name)
        if choice.name == "passive":  # the ideal CSV is the ideal engine's own steady state
            law = choice.build(p)
            for i in ideal:
                r = steady_state(p, law, float(i["omega_rad_s"]), 0.01)
                assert float(i["T_acc"]) == r.T_acc and float(i["T_tire"]) == r.T_tire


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
