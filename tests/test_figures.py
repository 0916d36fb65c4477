"""Figure registry, compute + plot for a few specs, and the ``saq figures`` command."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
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


# ----------------------------------------------------------------------------- what is drawn


def _capture(monkeypatch: pytest.MonkeyPatch, module: object, name: str, *, write: bool = False) -> list:
    """Wrap the save function ``module.name`` (figure, path, ...) to keep each figure for
    inspection; unless ``write``, nothing is written (the PNG tests above write files)."""
    import matplotlib.pyplot as plt

    figs: list = []
    original = getattr(module, name)

    def keep(fig, path, *args, **kwargs):
        figs.append(fig)
        if write:
            return original(fig, path, *args, **kwargs)
        plt.close(fig)
        return Path(path)

    monkeypatch.setattr(module, name, keep)
    return figs


def _passive_closed_form(p, zeta: float, omega: float) -> tuple[float, float, float]:
    """(T_acc, T_susp, T_tire) of the linear passive car of Fig. 3.1 from the 2x2
    receptance solve [K + i w C - w^2 M] X = [0, K2] (base amplitude 1; the engine is not
    used)."""
    m1, m2, k1, k2 = p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m
    c = 2.0 * zeta * math.sqrt(k1 / m1) * m1
    A = np.array([[k1 - omega**2 * m1 + 1j * omega * c, -k1 - 1j * omega * c],
                  [-k1 - 1j * omega * c, k1 + k2 - omega**2 * m2 + 1j * omega * c]])
    x1, x2 = np.linalg.solve(A, np.array([0.0, k2], dtype=complex))
    return omega * abs(x1), abs(x1 - x2) / omega, abs(x2 - 1.0) / omega


#: Figs. 3.2a-c drawn against the closed form, relative, 8 points of 0.1-150 rad/s; observed
#: worst (all at 0.1 rad/s, where the deflections are small differences of ~A):
#: T_acc 6.6e-12 (ζ = 0.25), T_susp 2.6e-10 (ζ = 1), T_tire 2.7e-11 (ζ = 0.25).
CLOSED_FORM_RTOL = {"T_acc": 5e-11, "T_susp": 2e-9, "T_tire": 2e-10}


def _lines(ax) -> dict[str, object]:
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def test_fig_3_2_draws_the_closed_form_passive_curves_it_names(tmp_path: Path, monkeypatch) -> None:
    """Fig. 3.2a-c: one panel each (T_acc [1/s], T_susp [s], T_tire [s] against ω in rad/s,
    log-log), one curve per passive ζ of the caption (1.0, 0.25, 0.05) in the legend, the
    curves the closed-form frequency response of the linear car, the coupled natural
    frequencies dotted."""
    from saq_plant.model.params import preset
    from saq_sweep.plots import transmissibility as TR

    figs = _capture(monkeypatch, TR, "save_and_close")
    p = preset("chalasani")
    cache: dict = {}
    for fid, (attr, unit) in zip(("3.2a", "3.2b", "3.2c"), (("T_acc", "[1/s]"), ("T_susp", "[s]"),
                                                         ("T_tire", "[s]"))):
        FG.plot_figure(FG.compute_figure(_small(FG.FIGURES[fid]), cache), tmp_path / FG.figure_filename(fid))
        (ax,) = figs[-1].axes
        assert ax.get_ylabel().endswith(unit) and ax.get_xlabel().endswith("[rad/s]")
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert figs[-1].get_suptitle().startswith(f"Fig. {fid}: ")
        lines = _lines(ax)
        labels = ["passive high ζ=1.0", "passive medium ζ=0.25", "passive low ζ=0.05"]
        assert list(lines) == labels
        assert [t.get_text() for t in ax.get_legend().get_texts()] == labels
        omegas = FG.grid(_small(FG.FIGURES[fid]).grid)
        for label, zeta in zip(labels, (1.0, 0.25, 0.05)):
            x, y = lines[label].get_data()
            assert np.array_equal(x, omegas)
            want = [_passive_closed_form(p, zeta, w)[("T_acc", "T_susp", "T_tire").index(attr)] for w in omegas]
            assert np.max(np.abs(np.asarray(y) / want - 1.0)) < CLOSED_FORM_RTOL[attr], (fid, label)
        dotted = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":")
        assert dotted == pytest.approx(sorted(p.natural_frequencies_rad_s()), rel=1e-12)


def test_fig_3_25_to_3_27_draw_each_laws_own_steady_state(tmp_path: Path, monkeypatch) -> None:
    """Figs. 3.25-3.27 (one panel each: T_acc, T_susp, T_tire): a legend entry per law of
    the caption -- passive ζ = 0.25, SA types 1, 2*, 3 at their default gains -- and each
    curve the engine's own steady state of that law (``steady_state`` at A = 10 mm)
    wherever it converged, a gap with a 'no steady state' mark where it did not (type 3
    at 3.87 rad/s on this 5-point grid)."""
    from saq_controller.laws import LawChoice, default_gains
    from saq_plant.model.params import preset
    from saq_plant.model.steady import steady_state
    from saq_sweep.plots import transmissibility as TR

    figs = _capture(monkeypatch, TR, "save_and_close")
    p = preset("chalasani")
    spec = _small(FG.FIGURES["3.25"], 5)
    omegas = FG.grid(spec.grid)
    assert [c.law for c in spec.curves] == ["passive", "type1", "type2star", "type3"]
    for c in spec.curves:
        assert dict(c.gains) == ({"zeta": 0.25} if c.law == "passive" else dict(default_gains(c.law)))
    checked = (1, 3)  # ~0.62 and ~24 rad/s
    ref = {c.label: {i: steady_state(p, LawChoice(c.law, c.gains).build(p), omegas[i], 0.01) for i in checked}
           for c in spec.curves}
    cache: dict = {}
    for fid, attr in (("3.25", "T_acc"), ("3.26", "T_susp"), ("3.27", "T_tire")):
        data = FG.compute_figure(_small(FG.FIGURES[fid], 5), cache)
        FG.plot_figure(data, tmp_path / FG.figure_filename(fid))
        (ax,) = figs[-1].axes
        assert ax.get_title(loc="left") == {"T_acc": "sprung mass acceleration", "T_susp": "suspension deflection",
                                            "T_tire": "tire deflection"}[attr]
        lines = _lines(ax)
        assert [k for k in lines if not k.endswith(": no steady state")] == [c.label for c in spec.curves]
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        for c, run in zip(spec.curves, data.runs):
            x, y = lines[c.label].get_data()
            assert np.array_equal(x, omegas)
            for i in checked:
                r = ref[c.label][i]
                assert r.converged and y[i] == getattr(r, attr), (fid, c.law, omegas[i])
            gaps = [s != "converged" for s in run.status]
            assert [math.isnan(v) for v in y] == gaps, (fid, c.law)
            assert (f"{c.label}: no steady state" in legend) == any(gaps)
        assert any(s != "converged" for s in data.runs[3].status)  # the gap branch is exercised


#: The history figure's peak acceleration against the steady state's T_acc: observed
#: 2e-16 (type 1 at ω/ω1 = 0.5).
HISTORY_PEAK_RTOL = 2e-15


def test_fig_3_3_draws_one_steady_period_of_its_frequency(tmp_path: Path, monkeypatch) -> None:
    """Fig. 3.3 (type 1 at ω/ω1 = 0.5): four panels with their units (x1'' [m/s²],
    v_r [m/s], Φ, forces [N]) against t/T over exactly one period; the acceleration
    drawn peaks at T_acc · A ω of the same steady state."""
    from saq_plant.model.params import preset
    from saq_sweep.plots import transmissibility as TR

    figs = _capture(monkeypatch, TR, "save_figure_atomic")
    spec = FG.FIGURES["3.3"]
    data = FG.compute_figure(spec, {})
    FG.plot_figure(data, tmp_path / "fig_3_3.png")
    axes = figs[-1].axes
    assert [ax.get_ylabel().split("[")[-1] for ax in axes] == ["m/s²]", "m/s]", "m²/s²]", "N]"]
    assert axes[-1].get_xlabel().startswith("time t / T")
    ss = data.histories[0]
    w = ss.history.omega_rad_s
    assert w == pytest.approx(0.5 * preset("chalasani").omega1_rad_s, rel=1e-12) and ss.converged
    (acc,) = _lines(axes[0]).values()
    t, y = acc.get_data()
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.0, rel=1e-12)
    assert np.max(np.abs(y)) / (spec.amplitude_m * w) == pytest.approx(ss.T_acc, rel=HISTORY_PEAK_RTOL)
    assert set(_lines(axes[3])) == {r"$F_d$", r"$F_d^*$ (active reference)", r"$R_f = m_1\ddot x_1 + K_1 z$"}


def test_fig_A_8_draws_table_A_2_in_the_third_quadrant_for_compression(tmp_path: Path, monkeypatch) -> None:
    """Fig. A.8 (normal mode): force [N] against piston velocity [m/s]; the measured
    points of Table A.2, extension positive and compression as negative velocity and
    force; the least-squares fits and Table A.4 drawn for both strokes."""
    from saq_sweep.thesis.damper_fit import load_measured
    from saq_sweep.thesis.damper_fit import output as OUT

    figs = _capture(monkeypatch, OUT, "_atomic_savefig", write=True)  # plot_figure moves the file
    FG.plot_figure(FG.compute_figure(FG.FIGURES["A.8"]), tmp_path / "fig_A_8.png")
    (ax,) = figs[-1].axes
    assert ax.get_xlabel() == "piston velocity v [m/s]" and ax.get_ylabel() == "damper force F [N]"
    md = load_measured()["normal"]
    lines = _lines(ax)
    for stroke, sign in (("extension", 1.0), ("compression", -1.0)):
        x, y = lines[f"measured {stroke} (Table A.2)"].get_data()
        assert np.array_equal(x, sign * np.asarray(md.v)) and np.array_equal(y, sign * np.asarray(md.force(stroke)))
        assert (sign * np.asarray(x) >= 0).all() and (sign * np.asarray(y) >= 0).all()
        assert sum(k.startswith(f"LS fit {stroke}") or k.startswith(f"LS fit + F0 {stroke}") for k in lines) == 2
        assert sum(k.startswith("Table A.4") and stroke in k for k in lines) == 2
