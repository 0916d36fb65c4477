"""Figure registry, compute + plot for a few specs, and the ``saq figures`` command."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from saq_sweep.thesis import figures as FG
LISTED = (
    ["3.2a", "3.2b", "3.2c"]
    + [f"3.{n}" for n in range(3, 9)]
    + [f"3.{n}{c}" for n in (10, 11, 12) for c in "abc"]
    + [f"3.{n}" for n in range(13, 28)]
    + ["4.4", "4.5", "4.6"]
    + [f"4.{n}" for n in range(7, 22)]
    + ["4.23", "4.29", "4.35", "4.40", "4.41", "4.42", "A.7", "A.8", "A.9"]
)


def test_registry_contains_every_listed_figure() -> None:
    missing = [i for i in LISTED if i not in FG.FIGURES]
    assert not missing
    assert FG.figure_filename("3.2a") == "fig_3_2a.png"
    assert FG.figure_filename("A.7") == "fig_A_7.png"


def test_registry_parameters_follow_the_captions() -> None:
    f = FG.FIGURES
    assert f["3.6"].panel == "T_acc" and f["3.7"].panel == "T_tire" and f["3.8"].panel == "T_susp"
    assert {c.law for c in f["3.25"].curves} == {"passive", "type1", "type2star", "type3"}
    assert dict(f["3.10b"].curves[1].gains)["zeta0"] == 0.16
    assert all(f[i].preset == "rig" for i in ("4.4", "4.7", "4.12", "4.21"))
    assert f["4.23"].friction_N == 8.6 and f["4.40"].preset == "vehicle"
    assert f["4.12"].curves[0].capacity == 0.25
    assert {c.zero_finder for c in f["3.19"].curves} == {"exact", "secant", "none"}
    # one type-1 sweep shared by 3.6-3.8 and 3.25-3.27
    keys = {k for i in ("3.6", "3.7", "3.8", "3.25", "3.26", "3.27") for k in f[i].sweep_keys() if k.curve.law == "type1"}
    assert len(keys) == 1


def _small(spec: FG.FigureSpec, n: int = 8) -> FG.FigureSpec:
    start, stop, _ = spec.grid
    return dataclasses.replace(spec, grid=(start, stop, n))


@pytest.mark.parametrize("fid", ["3.2a", "4.7", "3.3"])
def test_compute_and_plot_write_nontrivial_png(tmp_path: Path, fid: str) -> None:
    spec = FG.FIGURES[fid]
    if spec.kind == "transmissibility":
        spec = _small(spec)
    data = FG.compute_figure(spec, {})
    out = FG.plot_figure(data, tmp_path / FG.figure_filename(fid))
    assert out.exists() and out.stat().st_size > 10_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_damper_figure(tmp_path: Path) -> None:
    out = FG.plot_figure(FG.compute_figure(FG.FIGURES["A.8"]), tmp_path / "fig_A_8.png")
    assert out.stat().st_size > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["fig_A_8.png"]


def test_cache_is_shared(tmp_path: Path) -> None:
    cache: dict = {}
    a = FG.compute_figure(_small(FG.FIGURES["3.6"]), cache)
    n = len(cache)
    b = FG.compute_figure(_small(FG.FIGURES["3.8"]), cache)
    assert len(cache) == n  # same two sweeps
    assert a.runs[1].T_acc.tolist() == b.runs[1].T_acc.tolist()


def test_cli_figures_only_and_no_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from saq_sweep.cli import main

    out = tmp_path / "figs"
    assert main(["figures", "--out", str(out), "--only", "3.2a,A.7", "--jobs", "1"]) == 0
    assert (out / "fig_3_2a.png").stat().st_size > 10_000
    assert (out / "fig_A_7.png").exists()
    assert main(["figures", "--out", str(out), "--only", "3.2a"]) == 2  # never overwrites
    assert "not empty" in capsys.readouterr().err
    assert main(["figures", "--out", str(tmp_path / "x"), "--only", "9.9"]) == 2
