"""``saq plot``: CSVs that SAQ writes overlaid in one figure (``saq_sweep.plots.csv_overlay``
computes the overlay, ``saq_sweep.plots.transmissibility.draw_overlay`` draws it).  The figure's data
are checked, not only that a file exists."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from saq_sweep.plots.csv_overlay import overlay, read_table, table_kind
from saq_sweep.plots.transmissibility import draw_overlay


def saq(*args: str, cwd: Path | None = None, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _figure(paths: list[Path], labels: list[str], **kw: object):
    import matplotlib.pyplot as plt

    data = overlay([read_table(p) for p in paths], labels, **kw)  # type: ignore[arg-type]
    fig = draw_overlay(data)
    return data, fig, plt


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Two ``saq sweep --engine ideal`` runs with different laws (passive, type 1)."""
    root = tmp_path_factory.mktemp("runs")
    for law in ("passive", "type1"):
        proc = saq("sweep", "--engine", "ideal", "--law", law, "--omega", "2:100:9", "--jobs", "1",
                   "--out", str(root / law), "--history", "8")
        assert proc.returncode == 0, proc.stderr
    return root / "passive" / "transmissibility.csv", root / "type1" / "transmissibility.csv"


def test_a_saq_plot_of_two_runs(two_runs: tuple[Path, Path], tmp_path: Path) -> None:
    """Two sweeps with different laws: one figure, three log-log panels (T_acc, T_susp,
    T_tire vs omega), each with two labelled lines whose data are the CSVs' numbers."""
    a, b = two_runs
    data, fig, plt = _figure([a, b], ["passive", "type 1"])
    try:
        assert data.kind == "transmissibility" and data.x == "omega_rad_s" and data.logx and data.logy
        assert [p.column for p in data.panels] == ["T_acc", "T_susp", "T_tire"]
        axes = fig.axes
        assert len(axes) == 3
        for ax, col in zip(axes, ("T_acc", "T_susp", "T_tire")):
            assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
            lines = [ln for ln in ax.get_lines()]
            assert [ln.get_label() for ln in lines] == ["passive", "type 1"]
            for ln, path in zip(lines, (a, b)):
                rows = _rows(path)
                np.testing.assert_array_equal(ln.get_xdata(), [float(r["omega_rad_s"]) for r in rows])
                np.testing.assert_array_equal(ln.get_ydata(), [float(r[col]) for r in rows])
            # different laws: different curves
            assert not np.allclose(lines[0].get_ydata(), lines[1].get_ydata())
        # the legend is under the bottom panel (a legend inside the top one hid its
        # resonances): the top panel's entries, below every panel once drawn
        legend = axes[-1].get_legend()
        assert legend is not None and axes[0].get_legend() is None
        assert [t.get_text() for t in legend.get_texts()] == ["passive", "type 1"]
        fig.canvas.draw()
        top_of_legend = legend.get_window_extent().y1
        assert top_of_legend < axes[-1].xaxis.get_tightbbox().y0  # below the tick labels and the x label
        assert all(top_of_legend < ax.get_window_extent().y0 for ax in axes)
    finally:
        plt.close(fig)

    # the command: same overlay, written atomically, nothing else left in the folder
    out = tmp_path / "two.png"
    proc = saq("plot", str(a), str(b), "--out", str(out), "--label", "passive", "--label", "type 1")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["two.png"]
    assert "2 CSV, 6 series" in proc.stdout
    # default labels: the runs' folder names; svg and pdf by suffix
    for name, magic in (("two.svg", b"<?xml"), ("two.pdf", b"%PDF")):
        proc = saq("plot", str(a), str(b), "--out", str(tmp_path / name), "--y", "T_acc")
        assert proc.returncode == 0, proc.stderr
        assert (tmp_path / name).read_bytes().startswith(magic)
    assert b"passive" in (tmp_path / "two.svg").read_bytes() and b"type1" in (tmp_path / "two.svg").read_bytes()


def test_not_converged_rows_are_gaps(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    p.write_text("omega_rad_s,T_acc,T_susp,T_tire,status,periods\n"
                 "1.0,1.5,0.1,0.01,converged,3\n2.0,,,,not_converged,400\n3.0,2.5,0.2,0.02,converged,3\n")
    data, fig, plt = _figure([p], ["x"], y=["T_acc"])
    try:
        s = data.panels[0].series[0]
        assert s.gaps == 1 and math.isnan(s.y[1]) and s.y[0] == 1.5
        labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
        assert labels == ["x", "x: no steady state"]
    finally:
        plt.close(fig)


def test_history_and_road_time_history_default_to_acceleration_vs_time(two_runs: tuple[Path, Path]) -> None:
    hist = two_runs[0].parent / "history_omega_8.csv"
    table = read_table(hist)
    assert table_kind(table) == "time_history"
    data = overlay([table], ["8 rad/s"])
    assert (data.x, [p.column for p in data.panels], data.logx, data.logy, data.style) == \
        ("t_s", ["x1ddot_m_s2"], False, False, "line")
    np.testing.assert_array_equal(data.panels[0].series[0].y, [float(r["x1ddot_m_s2"]) for r in _rows(hist)])


def test_metrics_are_bars_and_compare_groups_by_label(tmp_path: Path) -> None:
    from saq_sweep.analysis.ride import METRICS_HEADER

    m = tmp_path / "metrics.csv"
    cols = METRICS_HEADER.split(",")
    rows = []
    for law, aw in (("passive", 1.2), ("type4", 1.4)):
        row = {c: "0.5" for c in cols}
        row.update(law=law, road="iso8608:C", rms_acc_wk_m_s2=repr(aw), status="")
        rows.append(",".join(row[c] for c in cols))
    m.write_text(METRICS_HEADER + "\n" + "\n".join(rows) + "\n")
    data, fig, plt = _figure([m], ["road"])
    try:
        assert data.kind == "metrics" and data.style == "bar"
        heights = [b.get_height() for b in fig.axes[0].patches]
        assert heights == [1.2, 1.4]
        assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["passive", "type4"]
    finally:
        plt.close(fig)

    c = tmp_path / "compare.csv"  # saq compare's layout: labels with commas are quoted
    c.write_text('case,law,label,omega_rad_s,T_acc,T_susp,T_tire,status\n'
                 'passive,passive,"passive, 0.25",1.0,1.0,0.1,0.01,converged\n'
                 'passive,passive,"passive, 0.25",2.0,2.0,0.2,0.02,converged\n'
                 'type1,type1,sky-hook,1.0,0.5,0.1,0.01,converged\n'
                 'type1,type1,sky-hook,2.0,0.7,0.2,0.02,converged\n')
    data = overlay([read_table(c)], ["cmp"])
    assert [s.label for s in data.panels[0].series] == ["passive, 0.25", "sky-hook"]
    np.testing.assert_array_equal(data.panels[0].series[1].y, [0.5, 0.7])


def test_a_design_table_is_a_cloud_by_default_and_columns_can_be_chosen(tmp_path: Path) -> None:
    """A design search's table (gains and objectives; not a kind SAQ names): the second
    numeric column against the first, as markers where x is not increasing."""
    p = tmp_path / "pareto.csv"
    p.write_text("design,zeta,alpha,comfort,road_holding\n0,0.3,1.0,1.1,0.30\n1,0.1,0.5,0.9,0.40\n"
                 "2,0.7,0.2,1.3,0.25\n")
    data = overlay([read_table(p)], ["p"])
    assert data.kind == "table" and (data.x, data.panels[0].column) == ("design", "zeta") and data.style == "line"
    data = overlay([read_table(p)], ["p"], x="comfort", y=["road_holding"])
    assert data.style == "scatter"
    np.testing.assert_array_equal(data.panels[0].series[0].x, [1.1, 0.9, 1.3])


@pytest.mark.parametrize("case, args, param", [
    ("unknown y column", ["{a}", "--y", "T_nope"], "--y: no column 'T_nope'"),
    ("unknown x column", ["{a}", "--x", "w"], "--x: no column 'w'"),
    ("text y column", ["{a}", "--y", "status"], "--y: column 'status'"),
    ("missing file", ["{d}/missing.csv"], "CSV: cannot read"),
    ("empty file", ["{d}/empty.csv"], "CSV: "),
    ("header only", ["{d}/header.csv"], "CSV: "),
    ("bad suffix", ["{a}", "--out", "{d}/fig.jpg"], "--out: "),
    ("existing out", ["{a}", "--out", "{d}/exists.png"], "--out: "),
    ("label count", ["{a}", "--label", "x", "--label", "y"], "--label: "),
    ("no files", [], "the following arguments are required: CSV"),
])
def test_bad_input_is_one_line_and_writes_nothing(two_runs: tuple[Path, Path], tmp_path: Path, case: str,
                                                  args: list[str], param: str) -> None:
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "header.csv").write_text("omega_rad_s,T_acc,T_susp,T_tire,status,periods\n")
    (tmp_path / "exists.png").write_bytes(b"keep")
    argv = [x.format(a=two_runs[0], d=tmp_path) for x in args]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "fig.png")]
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = saq("plot", *argv)
    assert proc.returncode == 2, (case, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith(f"saq plot: error: {param}"), lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "exists.png").read_bytes() == b"keep"


@pytest.mark.parametrize("natural", [(1.3, 40.0), (7.78, 70.0)])
def test_natural_frequency_labels_never_meet_a_title(natural: tuple[float, float]) -> None:
    """``draw_transmissibility`` (the demo's, the reports' and validation's figure) labels
    the natural frequencies once, on the top panel's upper edge, where they and every
    panel title (left-aligned) and the figure title are separate boxes once drawn -- also
    for a frequency at the left edge, under the panel title (1.3 rad/s on 1..150).  The
    labels used to be text at each panel's top edge and ran into the titles at low omega."""
    import matplotlib.pyplot as plt
    from matplotlib.text import Text

    from saq_plant.model.steady import Transmissibility
    from saq_sweep.plots.transmissibility import draw_transmissibility

    w = np.geomspace(1.0, 150.0, 30)
    run = Transmissibility(omega_rad_s=w, T_acc=1.0 + 10.0 / (1.0 + (w - 8.0) ** 2), T_susp=1.0 / w,
                           T_tire=0.01 * np.ones_like(w), status=("converged",) * len(w),
                           periods=np.full(len(w), 10), label="a run")
    fig = draw_transmissibility([run], natural_frequencies_rad_s=natural, title="a figure title")
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        panels = [ax for ax in fig.axes if ax.get_title(loc="left")]
        assert len(panels) == 3
        labels = [t for ax in (*fig.axes, *(c for a in fig.axes for c in a.child_axes))
                  for t in ax.get_xticklabels(which="both") if t.get_text().startswith("ω") and t.get_visible()]
        assert [t.get_text() for t in labels] == [f"ω1 = {natural[0]:.3g}", f"ω2 = {natural[1]:.3g}"]
        titles = [c for ax in panels for c in ax.get_children()
                  if isinstance(c, Text) and c.get_text() == ax.get_title(loc="left")] + list(fig.texts)
        assert [t.get_text() for t in titles[3:]] == ["a figure title"] and len(titles) == 4
        for label in labels:
            box = label.get_window_extent(renderer)
            assert panels[0].get_window_extent(renderer).y1 <= box.y0 + 1.0  # on the top panel's upper edge
            for title in titles:
                assert not box.overlaps(title.get_window_extent(renderer)), (label.get_text(), title.get_text())
        for ax in panels:  # the dotted line of each frequency in every panel
            xs = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":")
            assert xs == sorted(natural)
    finally:
        plt.close(fig)
