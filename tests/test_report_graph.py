"""``saq report`` on a bag recorded by the graph engine reproduces that run's CSV."""

from __future__ import annotations

import numpy as np
import pytest

from saq_controller.laws import LawChoice
from saq_plant.model.params import preset


@pytest.mark.timeout(600)
def test_report_of_graph_bag_reproduces_the_run(tmp_path, ros_context) -> None:
    from saq_sweep.nodes.graph import run_graph
    from saq_sweep.analysis.report import analyze_bag
    from saq_plant.model.steady import Transmissibility

    p = preset("chalasani")
    law = LawChoice.of("type4", {"zeta_on": 0.707, "zeta_off": 0.05})
    bag = tmp_path / "bag"
    run = run_graph(p, law, [8.16, 30.0], 0.01, bag_dir=bag, context=ros_context)
    swept = Transmissibility.from_results(run.results)
    rep = analyze_bag(bag)
    got = rep.transmissibility
    assert got.status == swept.status
    for attr in ("T_acc", "T_susp", "T_tire"):
        a, b = np.asarray(getattr(got, attr)), np.asarray(getattr(swept, attr))
        assert np.all(np.abs(a / b - 1.0) < 1e-12), (attr, a, b)  # observed 0: the same peaks
    # Recorded once each, end markers included (the last one too): the bag is complete.
    assert all(q.peak_source == "period_peaks" for q in rep.segments)
    assert all(np.isfinite(q.reference_max_rel_diff) and q.reference_max_rel_diff < 1e-12 for q in rep.segments)
    # The 1 kHz samples alone give the deflections closely; x1'' jumps at switching
    # instants, whose one-sided limits the samples can miss (hence the peak-hold windows).
    for q in rep.segments:
        if np.all(np.isfinite(q.samples_T)):
            assert abs(q.samples_T[1] / q.T_susp - 1.0) < 5e-5  # observed <= 6.4e-6
