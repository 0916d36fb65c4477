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
        assert csv[0] == "omega_rad_s,T_acc,T_susp,T_tire,status,periods" and len(csv) == 3
        assert (out / f"{stem}_ideal_transmissibility.csv").is_file()
        assert (out / "bags" / stem / "metadata.yaml").is_file()
    png = out / "comparison_fig_3_25_to_3_27.png"
    assert png.stat().st_size > 10_000
    assert str(out.resolve()) in proc.stdout
    assert proc.stdout.count("max |graph/ideal - 1|") == 4
