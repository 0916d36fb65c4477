"""Tests for saq_sweep.thesis.damper_fit (Rengarajan 1991, Appendix 1, Tables A.1-A.4).

Run from the repo root:  PYTHONPATH=src/saq_plant python -m pytest tests/test_damper_fit.py -q
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

_SRC = Path(__file__).resolve().parents[1] / "src" / "saq_plant"
if str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))

from saq_sweep.thesis import damper_fit as dfit  # noqa: E402


@pytest.fixture(scope="module")
def measured() -> dict[str, dfit.MeasuredDamper]:
    return dfit.load_measured()


@pytest.fixture(scope="module")
def table() -> dict[str, dfit.BilinearTable]:
    return dfit.load_table_a4()


@pytest.fixture(scope="module")
def result() -> dfit.ComparisonResult:
    return dfit.compare_with_table()


# --------------------------------------------------------------------------
# transcription of Tables A.1-A.3 and A.4
# --------------------------------------------------------------------------
FREQS = [0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 11.0, 15.0]
VELS = [0.008, 0.016, 0.023, 0.039, 0.079, 0.157, 0.235, 0.394, 0.544, 0.833, 1.017]


def test_eleven_rows_per_mode_monotone(measured):
    assert set(measured) == {"firm", "normal", "soft"}
    for mode, m in measured.items():
        assert m.v.shape == m.F_ext.shape == m.F_comp.shape == m.f_hz.shape == (11,), mode
        assert np.all(np.diff(m.v) > 0), mode
        assert np.all(np.diff(m.f_hz) > 0), mode
        np.testing.assert_array_equal(m.f_hz, FREQS)
        np.testing.assert_array_equal(m.v, VELS)
        assert np.all(m.F_ext > 0) and np.all(m.F_comp > 0)


def test_spot_values_from_tables(measured):
    # Table A.1 firm, 15 Hz; Table A.2 normal, 5 Hz (the only 3-digit-ending "908");
    # Table A.3 soft, 0.1 Hz.
    assert (measured["firm"].F_ext[-1], measured["firm"].F_comp[-1]) == (1825, 1575)
    assert (measured["normal"].F_ext[7], measured["normal"].F_comp[7]) == (908, 655)
    assert (measured["soft"].F_ext[0], measured["soft"].F_comp[0]) == (150, 75)
    # extension force >= compression force in every row (the damper is stiffer in rebound)
    for m in measured.values():
        assert np.all(m.F_ext >= m.F_comp)


def test_arrays_are_read_only(measured):
    with pytest.raises(ValueError):
        measured["firm"].v[0] = 1.0


def test_table_a4_as_printed(table):
    t = table
    assert (t["soft"].compression_section.v_break, t["soft"].compression_section.c1,
            t["soft"].compression_section.c2) == (0.235, 1250.0, 1578.0)
    assert (t["normal"].compression_section.v_break, t["normal"].compression_section.c1,
            t["normal"].compression_section.c2) == (0.160, 2400.0, 1818.0)
    assert (t["firm"].compression_section.v_break, t["firm"].compression_section.c1,
            t["firm"].compression_section.c2) == (0.20, 2500.0, 1107.0)
    assert (t["soft"].extension_section.v_break, t["soft"].extension_section.c1,
            t["soft"].extension_section.c2) == (0.15, 1666.0, 1666.0)
    assert (t["normal"].extension_section.v_break, t["normal"].extension_section.c1,
            t["normal"].extension_section.c2) == (0.180, 3000.0, 1428.0)
    assert (t["firm"].extension_section.v_break, t["firm"].extension_section.c1,
            t["firm"].extension_section.c2) == (0.16, 3000.0, 1428.0)
    for m in t.values():
        assert m.compression_label == "C_e" and m.extension_label == "C_c"
        assert m.law_for("compression", "as_printed") is m.compression_section
        assert m.law_for("compression", "swapped") is m.extension_section
        assert m.law_for("extension", "swapped") is m.compression_section


def test_plant_dampers_are_table_a4_as_printed(table):
    """One copy of Table A.4: the plant's Nissan 300ZX dampers (saq_plant.model.dampers) give,
    on each stroke, the force of the table's law under the "as_printed" reading."""
    from saq_plant.model.dampers import damper_model

    v = np.linspace(0.0, 1.2, 49)
    for mode, t in table.items():
        d = damper_model(mode)
        ext = np.array([d.force(x) for x in v])
        comp = np.array([-d.force(-x) for x in v])
        np.testing.assert_allclose(ext, t.law_for("extension", "as_printed").force(v), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(comp, t.law_for("compression", "as_printed").force(v), rtol=1e-12, atol=1e-9)


def test_velocity_column_vs_excitation(measured):
    """Check the printed v against the 12.7 mm p-p harmonic excitation.

    The peak velocity of a 12.7 mm p-p sine is v = 2 pi f * 6.35e-3 = pi f * 0.0127.
    FINDING: the printed v is about TWICE that in every row, i.e. it matches
    v = 2 pi f * 12.7 mm (12.7 mm used as the amplitude). Against that, only
    the 0.1 and 0.2 Hz rows agree to the printed 3 decimals; 0.3-7 Hz are
    1-4 % low (implied amplitude 12.2-12.7 mm, ~12.5 mm), 11 Hz is 5 % low and
    15 Hz is 15 % low (1.017 printed vs 1.197; implied amplitude 10.8 mm --
    shaker roll-off or a misprint).
    """
    m = measured["firm"]
    f, v = m.f_hz, m.v
    v_p2p = np.pi * f * 0.0127            # peak velocity for 12.7 mm p-p
    v_amp = 2 * np.pi * f * 0.0127        # peak velocity if 12.7 mm were the amplitude
    ratio = v / v_p2p
    # No row matches pi f 0.0127 within the table's rounding (half a unit in the 3rd decimal).
    assert not np.any(np.abs(v - v_p2p) <= 5e-4)
    # ... but all rows up to 11 Hz are ~2x it.
    assert np.all((ratio[f <= 11.0] > 1.89) & (ratio[f <= 11.0] < 2.01))
    # Rows agreeing with 2 pi f 12.7 mm to the printed precision:
    agree = f[np.abs(v - v_amp) <= 5e-4]
    np.testing.assert_array_equal(agree, [0.1, 0.2])
    # 0.3-7 Hz within 4 % (all low), 11 Hz ~5 % low, 15 Hz ~15 % low.
    rel = (v - v_amp) / v_amp
    mid = (f >= 0.3) & (f <= 7.0)
    assert np.all((rel[mid] < 0) & (rel[mid] > -0.04))
    assert -0.06 < rel[f == 11.0][0] < -0.04
    assert -0.16 < rel[f == 15.0][0] < -0.14
    # implied amplitude below 5 Hz ~ 12.5 mm
    amp = v / (2 * np.pi * f)
    assert 0.0123 < float(np.mean(amp[f <= 5.0])) < 0.0127


# --------------------------------------------------------------------------
# fit_bilinear
# --------------------------------------------------------------------------
def _bilinear(v, c1, c2, vb, F0=0.0):
    v = np.asarray(v, float)
    return np.where(v <= vb, F0 + c1 * v, F0 + c1 * vb + c2 * (v - vb))


@pytest.mark.parametrize("v", [np.array(VELS), np.linspace(0.005, 1.0, 37)])
def test_fit_recovers_noise_free(v):
    F = _bilinear(v, 3000.0, 1400.0, 0.16)
    fit = dfit.fit_bilinear(v, F)
    assert fit.F0 == 0.0 and fit.through_origin
    assert fit.c1 == pytest.approx(3000.0, rel=1e-6)
    assert fit.c2 == pytest.approx(1400.0, rel=1e-6)
    assert fit.v_break == pytest.approx(0.16, rel=1e-6)
    assert fit.rms < 1e-6 and fit.max_abs < 1e-6


def test_fit_recovers_noise_free_with_offset():
    v = np.linspace(0.005, 1.0, 41)
    F = _bilinear(v, 3000.0, 1400.0, 0.16, F0=150.0)
    fit = dfit.fit_bilinear(v, F, through_origin=False)
    assert fit.F0 == pytest.approx(150.0, rel=1e-6)
    assert fit.c1 == pytest.approx(3000.0, rel=1e-6)
    assert fit.c2 == pytest.approx(1400.0, rel=1e-6)
    assert fit.v_break == pytest.approx(0.16, rel=1e-6)
    # the through-origin model cannot represent the offset
    assert dfit.fit_bilinear(v, F).rms > 1.0


def test_fit_with_small_noise():
    rng = np.random.default_rng(12345)
    v = np.linspace(0.005, 1.0, 120)
    F = _bilinear(v, 3000.0, 1400.0, 0.16) + rng.normal(0.0, 5.0, v.size)
    fit = dfit.fit_bilinear(v, F)
    assert fit.c1 == pytest.approx(3000.0, rel=0.03)
    assert fit.c2 == pytest.approx(1400.0, rel=0.03)
    assert fit.v_break == pytest.approx(0.16, rel=0.03)
    assert 3.5 < fit.rms < 6.5  # ~ noise sigma
    off = dfit.fit_bilinear(v, F + 120.0, through_origin=False)
    assert off.F0 == pytest.approx(120.0, abs=10.0)
    assert off.c1 == pytest.approx(3000.0, rel=0.05)
    assert off.c2 == pytest.approx(1400.0, rel=0.03)


def test_fit_is_global_minimum_over_vb():
    """The returned fit beats (or ties) a brute-force profile scan over vb."""
    m = dfit.load_measured()["normal"]
    fit = dfit.fit_bilinear(m.v, m.F_comp)
    best = math.inf
    for vb in np.linspace(m.v[0], m.v[-2], 4001):
        A = np.column_stack([np.where(m.v <= vb, m.v, vb), np.where(m.v <= vb, 0.0, m.v - vb)])
        p, *_ = np.linalg.lstsq(A, m.F_comp, rcond=None)
        best = min(best, float(np.sqrt(np.mean((m.F_comp - A @ p) ** 2))))
    assert fit.rms <= best + 1e-9


def test_vb_bounds_respected(measured):
    m = measured["firm"]
    fit = dfit.fit_bilinear(m.v, m.F_ext, vb_bounds=(0.2, 0.3))
    assert 0.2 - 1e-12 <= fit.v_break <= 0.3 + 1e-12
    assert fit.rms >= dfit.fit_bilinear(m.v, m.F_ext).rms - 1e-9
    with pytest.raises(ValueError):
        dfit.fit_bilinear(m.v, m.F_ext, vb_bounds=(2.0, 3.0))


def test_fit_input_validation():
    with pytest.raises(ValueError):
        dfit.fit_bilinear([0.1, 0.2], [1.0])
    with pytest.raises(ValueError):
        dfit.fit_bilinear([-0.1, 0.2, 0.3], [1.0, 2.0, 3.0])


# --------------------------------------------------------------------------
# comparison with Table A.4
# --------------------------------------------------------------------------
def test_fit_rms_not_worse_than_table(result):
    for (mode, stroke), c in result.rows.items():
        for reading in dfit.READINGS:
            assert c.fit.rms <= c.table_rms[reading] + 1e-9, (mode, stroke, reading)
            # restricted-vb fit: Table A.4's breaks lie inside the bounds, so still <=
            assert c.fit_restricted.rms <= c.table_rms[reading] + 1e-9, (mode, stroke, reading)
        # nested models: adding F0 cannot increase the residual
        assert c.fit_offset.rms <= c.fit.rms + 1e-9
        assert c.fit.rms <= c.fit_restricted.rms + 1e-9
        lo, hi = result.vb_bounds
        assert lo - 1e-12 <= c.fit_restricted.v_break <= hi + 1e-12


def test_verdict_is_computed(measured, table, result):
    """Independently recompute both readings' pooled RMS and compare with the verdict."""
    sq = {"as_printed": [], "swapped": []}
    for mode, m in measured.items():
        t = table[mode]
        sec = {"COMPRESSION": t.compression_section, "EXTENSION": t.extension_section}
        for stroke, F in (("extension", m.F_ext), ("compression", m.F_comp)):
            own = sec[stroke.upper()]
            other = sec["EXTENSION" if stroke == "compression" else "COMPRESSION"]
            for reading, law in (("as_printed", own), ("swapped", other)):
                r = F - _bilinear(m.v, law.c1, law.c2, law.v_break)
                sq[reading].extend(r ** 2)
                assert result.rows[(mode, stroke)].table_rms[reading] == pytest.approx(
                    float(np.sqrt(np.mean(r ** 2))), rel=1e-12)
    tot = {k: float(np.sqrt(np.mean(v))) for k, v in sq.items()}
    expected = min(tot, key=tot.get)
    assert result.verdict == expected
    assert result.total_rms["as_printed"] == pytest.approx(tot["as_printed"], rel=1e-12)
    assert result.total_rms["swapped"] == pytest.approx(tot["swapped"], rel=1e-12)
    assert abs(tot["as_printed"] - tot["swapped"]) > 1.0  # a real difference, not a tie


def test_verdict_follows_the_data(measured, table):
    """Relabelling the tables' sections flips the verdict (so it is not hard-coded)."""
    base = dfit.compare_with_table(measured, table)
    flipped = {
        m: dfit.BilinearTable(m, compression_section=t.extension_section,
                              extension_section=t.compression_section)
        for m, t in table.items()
    }
    res = dfit.compare_with_table(measured, flipped)
    assert res.verdict != base.verdict
    assert res.total_rms["as_printed"] == pytest.approx(base.total_rms["swapped"])


def test_param_diffs(result, table):
    c = result.rows[("firm", "extension")]
    d = c.diffs["as_printed"]["c1"]
    assert d.table == table["firm"].extension_section.c1
    assert d.fitted == c.fit.c1
    assert d.abs_diff == pytest.approx(c.fit.c1 - 3000.0)
    assert d.pct_diff == pytest.approx(100.0 * (c.fit.c1 - 3000.0) / 3000.0)
    ds = c.diffs["swapped"]["v_break"]
    assert ds.table == table["firm"].compression_section.v_break


def test_report_contains_verdict_and_numbers(result):
    txt = dfit.format_fit_report(result)
    assert f"VERDICT: the data support the '{result.verdict}' reading" in txt
    assert f"{result.total_rms['as_printed']:.1f}" in txt
    assert f"{result.total_rms['swapped']:.1f}" in txt
    for mode in ("firm", "normal", "soft"):
        assert mode in txt
    csv_txt = dfit.format_fit_report(result, csv_format=True)
    lines = csv_txt.strip().splitlines()
    assert len(lines) == 1 + 6
    hdr = lines[0].split(",")
    assert {"fit_c1", "fit_c2", "fit_vb", "fit_rms", "tab_rms_as_printed", "tab_rms_swapped"} <= set(hdr)
    row = dict(zip(hdr, lines[1].split(",")))
    assert float(row["fit_c1"]) == pytest.approx(result.rows[(row["mode"], row["stroke"])].fit.c1, abs=0.06)


# --------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------
def test_plots_written(result, tmp_path):
    out = tmp_path / "figs"
    paths = dfit.plot_damper_characteristics(result, out)
    names = [p.name for p in paths]
    assert names == ["fig_A7_firm.png", "fig_A8_normal.png", "fig_A9_soft.png"]
    for p in paths:
        assert p.is_file()
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000
    # atomic write leaves no temporary files behind
    assert sorted(x.name for x in out.iterdir()) == sorted(names)
